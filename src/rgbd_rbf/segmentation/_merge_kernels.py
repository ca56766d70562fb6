"""Compiled kernels of the convexity segmentation's region stages (private; see `_merge`).

`widen_creases` widens the crease lines before the seeds are labelled; `boundary_links`
classifies every grid link between two touching regions as joining or not. Both compute in
float32 in the same order as their numpy references (`_merge.widen_creases_reference`,
`_merge.boundary_links_reference`). `joined_pair_keys` counts the links per region pair as
`_merge.joined_pairs_reference` does, in integers. No ``fastmath``.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["boundary_links", "joined_pair_keys", "widen_creases", "widen_listed_creases"]


@kernel("b1[:, ::1], b1[:, ::1], i8, i4[:, ::1]")
def widen_creases(
    seeds: np.ndarray, has_normal: np.ndarray, width: int, scratch: np.ndarray
) -> int:
    """Drop, in place, the ``seeds`` (H, W) within ``width`` pixels of a crease pixel.

    A crease pixel has a normal and is no seed (`seed_mask`). Chebyshev distance: the
    ``(2 width + 1)²`` window around each crease pixel. ``scratch`` (H, W) int32 first marks
    the crease pixels (so that a seed dropped here is not taken for one). Returns the crease
    pixels.
    """
    height, w = seeds.shape
    n = 0
    for r in range(height):
        for c in range(w):
            crease = has_normal[r, c] and not seeds[r, c]
            scratch[r, c] = 1 if crease else 0
            n += crease
    for r in range(height):
        for c in range(w):
            if scratch[r, c] == 0:
                continue
            for rr in range(max(r - width, 0), min(r + width + 1, height)):
                for cc in range(max(c - width, 0), min(c + width + 1, w)):
                    seeds[rr, cc] = False
    return n


@kernel("b1[:, ::1], i8[::1], i8, i8")
def widen_listed_creases(seeds: np.ndarray, creases: np.ndarray, n: int, width: int) -> None:
    """`widen_creases` given the crease pixels: ``creases[:n]`` flat indices (as `seed_mask`).

    Drops, in place, the ``seeds`` (H, W) within ``width`` pixels (Chebyshev) of each; the
    pixels are given, so the frame is not scanned for them.
    """
    height, w = seeds.shape
    sf, w32 = seeds.ravel(), np.uint32(w)
    for k in range(n):
        # the row by 32-bit unsigned division (a frame has under 2³² pixels; the int64
        # division cost more than the writes), the writes by unsigned flat index
        r = np.int64(np.uint32(creases[k]) // w32)
        c = creases[k] - r * w
        for rr in range(max(r - width, 0), min(r + width + 1, height)):
            row = rr * w
            for cc in range(max(c - width, 0), min(c + width + 1, w)):
                sf[np.uint64(row + cc)] = False


@kernel()
def _linked(labels: np.ndarray, xyz: np.ndarray, i: int, j: int, gap2: np.float32) -> bool:
    """Pixels i and j in two different regions, their points closer than ``sqrt(gap2)``."""
    a, b = labels[i], labels[j]
    if a == 0 or b == 0 or a == b:
        return False
    dx = xyz[i, 0] - xyz[j, 0]
    dy = xyz[i, 1] - xyz[j, 1]
    dz = xyz[i, 2] - xyz[j, 2]
    near: bool = dx * dx + dy * dy + dz * dz < gap2
    return near


@kernel()
def _patch_steps(
    labels: np.ndarray, has: np.ndarray, start: int, step: int, steps_left: int, reach: int
) -> int:
    """Return the steps from ``start`` to its region's farthest pixel with a normal, < ``reach``.

    −1 when there is none. ``steps_left``: how many steps the grid allows in that direction
    (so every pixel read lies on the grid, and its unsigned index is exact).
    """
    lab = labels[np.uint64(start)]
    for k in range(min(reach - 1, steps_left), -1, -1):
        p = np.uint64(start + k * step)
        if labels[p] == lab and has[p]:
            return k
    return -1


@kernel()
def _joins(
    xyz: np.ndarray, normals: np.ndarray, a: int, b: int, cos_max: np.float32, sin_tol: np.float32
) -> bool:
    """Whether patches a and b meet convexly, or continue one smooth surface."""
    na0, na1, na2 = normals[a, 0], normals[a, 1], normals[a, 2]
    nb0, nb1, nb2 = normals[b, 0], normals[b, 1], normals[b, 2]
    dx, dy, dz = xyz[b, 0] - xyz[a, 0], xyz[b, 1] - xyz[a, 1], xyz[b, 2] - xyz[a, 2]
    cos = na0 * nb0 + na1 * nb1 + na2 * nb2
    if cos < cos_max:  # a bend: LCCP's convexity test (Stein et al. 2014, eq. 3)
        conv = (na0 - nb0) * -dx + (na1 - nb1) * -dy + (na2 - nb2) * -dz
        convex: bool = conv > np.float32(0)
        return convex
    dist = np.float32(np.sqrt(dx * dx + dy * dy + dz * dz))
    off_a = abs(na0 * dx + na1 * dy + na2 * dz)
    off_b = abs(nb0 * dx + nb1 * dy + nb2 * dz)
    smooth: bool = off_a <= sin_tol * dist and off_b <= sin_tol * dist
    return smooth


@kernel(
    "i4[::1], f4[:, ::1], f4[:, ::1], b1[::1], i4[:, ::1], i4[:, ::1], i8, i8, f4, f4, f4, "
    "i4[::1], i4[::1], b1[::1]"
)
def boundary_links(
    labels: np.ndarray,
    xyz: np.ndarray,
    normals: np.ndarray,
    has: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    width: int,
    reach: int,
    gap2: np.float32,
    cos_max: np.float32,
    sin_tol: np.float32,
    out_a: np.ndarray,
    out_b: np.ndarray,
    out_join: np.ndarray,
) -> int:
    """Write (A, B, joins) of every evaluated link between two regions; return how many.

    A link joins pixel i to its right or lower neighbour j of another region, their points
    closer than ``sqrt(gap2)``. It is evaluated when both regions hold a pixel with a normal
    within ``reach`` steps of the link along its line (the farthest one is taken) and the
    stretch between them is unbroken (``rows``/``cols`` of `gap_prefix`). The link *joins*
    when the two patches meet convexly at more than the crease angle, or, bent less, when
    the step between them lies within the angle of both their planes (``cos_max``,
    ``sin_tol``). Returns how many links were evaluated; only the first ``out_a.size`` are
    written (call again with more room when the count is larger).
    """
    n = 0
    height = labels.size // width
    # unsigned flat indices (see `_convexity_kernels`' note); a patch is given by its steps
    # from the link, so that neither its row nor its column needs a division
    one, w = np.uint64(1), np.uint64(width)
    rf, cf = rows.ravel(), cols.ravel()
    room = out_a.size
    for r in range(height):
        last = r + 1 >= height
        c = 0
        while c < width:
            i = r * width + c
            u = np.uint64(i)
            if labels[u] == 0:
                c += 1
                continue
            # inside a region, eight pixels whose right and lower neighbours hold their own
            # label make no link (most labelled pixels of a frame): skipped at once
            if c + 9 <= width and _uniform_eight(labels, u, w, last):
                c += 8
                continue
            if c + 1 < width and _linked(labels, xyz, u, u + one, gap2):
                ka = _patch_steps(labels, has, i, -1, c, reach)
                kb = _patch_steps(labels, has, i + 1, 1, width - 2 - c, reach)
                a, b = u - np.uint64(ka), u + np.uint64(1 + kb)
                if ka >= 0 and kb >= 0 and rf[a] == rf[b]:
                    if n < room:  # only the first ``room`` are written
                        out_a[n], out_b[n] = labels[u], labels[u + one]
                        out_join[n] = _joins(xyz, normals, a, b, cos_max, sin_tol)
                    n += 1
            if r + 1 < height and _linked(labels, xyz, u, u + w, gap2):
                ka = _patch_steps(labels, has, i, -width, r, reach)
                kb = _patch_steps(labels, has, i + width, width, height - 2 - r, reach)
                a, b = u - np.uint64(ka) * w, u + np.uint64(1 + kb) * w
                if ka >= 0 and kb >= 0 and cf[a] == cf[b]:
                    if n < room:
                        out_a[n], out_b[n] = labels[u], labels[u + w]
                        out_join[n] = _joins(xyz, normals, a, b, cos_max, sin_tol)
                    n += 1
            c += 1
    return n


@kernel()
def _uniform_eight(labels: np.ndarray, u: np.uint64, w: np.uint64, last: bool) -> bool:
    """Whether pixels ``u..u + 8`` (and ``u + w..u + w + 7`` unless ``last``) share one label."""
    a = labels[u]
    d = labels[u + np.uint64(8)] ^ a
    for k in range(8):
        d |= labels[u + np.uint64(k)] ^ a
        if not last:
            d |= labels[u + w + np.uint64(k)] ^ a
    same: bool = d == 0
    return same


@kernel("i4[::1], i4[::1], b1[::1], i8, f8, i8, i8[::1]")
def joined_pair_keys(
    a: np.ndarray,
    b: np.ndarray,
    joins: np.ndarray,
    n: int,
    share: float,
    min_links: int,
    keys: np.ndarray,
) -> int:
    """Write the keys ``lo * (n + 1) + hi`` of the joined region pairs; return how many.

    A pair (lo < hi of the labels 0..n of links ``a``, ``b``) is joined when it has at least
    ``min_links`` links and at least ``share`` of them join (``joins``), the float64 test of
    `_merge.joined_pairs_reference`. ``keys`` (≥ links,) int64 is the scratch: each link's
    key and verdict are sorted there (so a pair's links lie side by side, without a table
    of every possible pair), and the joined keys, ascending, end in its first slots.
    """
    m = a.size
    for k in range(m):
        lo, hi = min(a[k], b[k]), max(a[k], b[k])
        keys[k] = (np.int64(lo) * (n + 1) + hi) * 2 + (1 if joins[k] else 0)
    keys[:m].sort()
    found = 0
    k = 0
    while k < m:
        key = keys[k] >> 1
        total = hits = 0
        while k < m and keys[k] >> 1 == key:
            total += 1
            hits += keys[k] & 1
            k += 1
        # the slot written lies before every key still to read (one per pair, pairs ≤ k)
        if total >= min_links and np.float64(hits) >= share * np.float64(total):
            keys[found] = key
            found += 1
    return found
