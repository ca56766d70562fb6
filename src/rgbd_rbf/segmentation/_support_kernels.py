"""Compiled kernels of `supports` (private): grid cell areas and the supports' patches.

`largest_patch` and `band_touching` find one connected component by a breadth-first walk
from given pixels, so they cost the pixels they reach, not the frame. They give the same
pixels as `label_components` over the whole frame followed by the choice `supports` made
with ``np.bincount``/``np.argmax`` (the components' neighbour test is the same
`_components._close`, symmetric, so a walk reaches exactly a union-find's component; ties go
to the component whose first pixel in raster order comes first, as ``np.argmax`` over raster
numbered labels).
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.segmentation._components import _close
from rgbd_rbf.segmentation._convexity_kernels import _near, _normal_of

__all__ = [
    "band_touching",
    "cell_areas",
    "every_nth",
    "facing_normals",
    "gather_centred",
    "gather_rows64",
    "height_area",
    "height_window",
    "keep_listed",
    "largest_patch",
    "set_between",
    "without_tried",
]


@kernel("f4[:, ::1], i8[::1], i8, i8, f8[::1]")
def cell_areas(xyz: np.ndarray, idx: np.ndarray, width: int, height: int, out: np.ndarray) -> None:
    """``out[k]`` ← area, m², of the grid cell at flat pixel ``idx[k]`` (NaN at the border).

    The cell spans the pixel, its right and its lower neighbour: ``|(p→ − p) × (p↓ − p)|``.
    """
    size, w32 = width * height, np.uint32(width)
    for k in range(idx.size):
        i = idx[k]
        # the column by 32-bit unsigned division (a frame has under 2³² pixels), the last
        # row by a comparison: cheaper than int64 floor division per pixel
        c = np.int64(np.uint32(i) % w32)
        if c + 1 >= width or i + width >= size:
            out[k] = np.nan
            continue
        # unsigned reads (see `_convexity_kernels`' note)
        p, right, below = np.uint64(i), np.uint64(i + 1), np.uint64(i + width)
        ax = xyz[right, 0] - xyz[p, 0]
        ay = xyz[right, 1] - xyz[p, 1]
        az = xyz[right, 2] - xyz[p, 2]
        bx = xyz[below, 0] - xyz[p, 0]
        by = xyz[below, 1] - xyz[p, 1]
        bz = xyz[below, 2] - xyz[p, 2]
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        cz = ax * by - ay * bx
        out[k] = np.sqrt(cx * cx + cy * cy + cz * cz)  # NaN when a neighbour is missing


@kernel("b1[::1], i8, i8[::1]")
def every_nth(mask: np.ndarray, step: int, out: np.ndarray) -> None:
    """``out`` ← the flat indices of every ``step``-th set pixel of ``mask`` (N,), from the first.

    As ``np.flatnonzero(mask)[::step]``; ``out`` holds exactly that many. Eight pixels at a
    time: a block whose set pixels all fall before the next one taken is counted, not walked
    (3× faster on a support's mask). The scan stops once ``out`` is full: past the last
    pixel taken nothing can be.
    """
    left = 0  # set pixels to skip before the next one taken (no modulo per pixel)
    j = 0
    size = mask.size
    i = 0
    while i + 8 <= size and j < out.size:
        s = np.int64(mask[i]) + np.int64(mask[i + 1]) + np.int64(mask[i + 2])
        s += np.int64(mask[i + 3]) + np.int64(mask[i + 4]) + np.int64(mask[i + 5])
        s += np.int64(mask[i + 6]) + np.int64(mask[i + 7])
        if left >= s:  # each arrives with left > 0: none is taken
            left -= s
        else:
            j, left = _take_every(mask, i, i + 8, step, out, j, left)
        i += 8
    if j < out.size:
        _take_every(mask, i, size, step, out, j, left)


@kernel()
def _take_every(
    mask: np.ndarray, lo: int, hi: int, step: int, out: np.ndarray, j: int, left: int
) -> tuple[int, int]:
    """`every_nth` over pixels ``lo..hi − 1``, one at a time: return ``(j, left)`` after them."""
    for i in range(lo, hi):
        if mask[i]:
            if left == 0:
                out[j] = i
                j += 1
                left = step
            left -= 1
    return j, left


@kernel()
def _walk(
    xyz: np.ndarray,
    open_: np.ndarray,
    start: int,
    width: int,
    gap: np.float32,
    queue: np.ndarray,
    top: int,
) -> int:
    """Append the 4-connected component of ``start`` within ``open_`` to ``queue[top:]``.

    ``xyz`` (3·N,) float32 flat points; ``open_`` (N,) bool, the pixels still to reach (each
    reached pixel is cleared). A neighbour joins when it is open and `_close` (the depth gap
    of `label_components`). Returns the new end of the queue.
    """
    size, w32 = open_.size, np.uint32(width)
    open_[start] = False
    queue[top] = start
    head, top = top, top + 1
    while head < top:
        i = queue[head]
        head += 1
        x, y, z = xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]
        c = np.int64(np.uint32(i) % w32)  # as in `cell_areas`
        for j, inside in ((i - 1, c > 0), (i - width, i >= width), (i + 1, c + 1 < width),
                          (i + width, i + width < size)):  # fmt: skip
            if inside and open_[j] and _close(x, y, z, xyz, j, gap, False):
                open_[j] = False
                queue[top] = j
                top += 1
    return top


@kernel("f4[::1], b1[::1], i8[::1], i8, f4, i8[::1]")
def largest_patch(
    xyz: np.ndarray,
    members: np.ndarray,
    idx: np.ndarray,
    width: int,
    gap: np.float32,
    queue: np.ndarray,
) -> tuple[int, int]:
    """Find the largest 4-connected depth-gap component of the pixels ``idx``: (start, size).

    ``idx`` (M,) int64 ascending flat pixels, all finite, also set in ``members`` (N,) bool
    (cleared as they are reached). Its pixels are ``queue[start:start + size]`` (walk
    order). Ties go to the component met first, whose first pixel comes first in raster
    order (``idx`` ascends). ``size`` is 0 when ``idx`` is empty.
    """
    best_start, best_size, top = 0, 0, 0
    for k in range(idx.size):
        if not members[idx[k]]:
            continue
        start = top
        top = _walk(xyz, members, idx[k], width, gap, queue, top)
        if top - start > best_size:
            best_start, best_size = start, top - start
    return best_start, best_size


@kernel("f4[::1], b1[::1], f8[::1], f8, f8, b1[::1], i8[::1], i8, f4, i8[::1], b1[::1]")
def band_touching(
    xyz: np.ndarray,
    valid: np.ndarray,
    normal: np.ndarray,
    offset: float,
    distance: float,
    patch: np.ndarray,
    patch_idx: np.ndarray,
    width: int,
    gap: np.float32,
    queue: np.ndarray,
    seen: np.ndarray,
) -> tuple[int, int]:
    """Find the component of a plane's band holding the most ``patch`` pixels: (start, size).

    The band: the ``valid`` (N,) pixels within ``distance`` of the plane
    ``normal · p + offset`` (`_in_band`); its components are `label_components`'
    (depth gap ``gap``, 4-connected). ``patch`` (N,) bool with ``patch_idx`` (M,) its pixels
    ascending. The chosen component's pixels are ``queue[start:start + size]``; ties go to
    the component whose first pixel in raster order comes first; ``size`` is 0 when no patch
    pixel is in the band. ``xyz`` (3·N,) float32 flat points; ``seen`` (N,) bool scratch,
    all False on entry and again on return (a stream keeps it; only the walked pixels are
    set and cleared, not the frame).
    """
    size, w32 = valid.size, np.uint32(width)
    best_start, best_size, best_overlap, best_first = 0, 0, 0, valid.size
    top = 0
    for k in range(patch_idx.size):
        s = patch_idx[k]
        if seen[s] or not _in_band(xyz, valid, normal, offset, distance, s):
            continue
        start = top
        seen[s] = True
        queue[top] = s
        head, top = top, top + 1
        overlap, first = 0, s
        while head < top:
            i = queue[head]
            head += 1
            overlap += patch[i]
            first = min(first, i)
            x, y, z = xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]
            c = np.int64(np.uint32(i) % w32)  # as in `cell_areas`
            for j, inside in ((i - 1, c > 0), (i - width, i >= width), (i + 1, c + 1 < width),
                              (i + width, i + width < size)):  # fmt: skip
                if (
                    inside
                    and not seen[j]
                    and _in_band(xyz, valid, normal, offset, distance, j)
                    and _close(x, y, z, xyz, j, gap, False)
                ):
                    seen[j] = True
                    queue[top] = j
                    top += 1
        if overlap > best_overlap or (overlap == best_overlap and first < best_first):
            best_start, best_size, best_overlap, best_first = start, top - start, overlap, first
    for k in range(top):  # every walked pixel is in the queue once
        seen[queue[k]] = False
    return best_start, best_size


@kernel()
def _in_band(
    xyz: np.ndarray, valid: np.ndarray, normal: np.ndarray, offset: float, distance: float, i: int
) -> bool:
    """Whether pixel i is valid and within ``distance`` of the plane (float64 arithmetic)."""
    if not valid[i]:
        return False
    s = normal[0] * xyz[3 * i] + normal[1] * xyz[3 * i + 1] + normal[2] * xyz[3 * i + 2] + offset
    inside: bool = abs(s) <= distance
    return inside


#: How far below ``cos_min`` the unnormalised test of `_may_face` still passes a normal: the
#: float32 unit normal's direction differs from its cross product's by ~1e-7.
UNNORMALISED_SLACK = 1e-5


@kernel()
def _may_face(
    xyz: np.ndarray, i: int, across: int, down: int, up: np.ndarray, cos_min: float
) -> bool:
    """Whether the normal at flat pixel i may lie within ``cos_min`` of ``up``.

    The cross product of `_normal_of` (its points ``across`` and ``down`` flat steps away),
    tested unnormalised in float64, with no square root nor division: ``n · up ≥ (cos_min −
    UNNORMALISED_SLACK) |n|``. Every normal that passes the normalised test passes this one
    (True whenever the limit is not positive).
    """
    left, right = i - across, i + across
    above, below = i - down, i + down
    ux = xyz[right, 0] - xyz[left, 0]
    uy = xyz[right, 1] - xyz[left, 1]
    uz = xyz[right, 2] - xyz[left, 2]
    vx = xyz[below, 0] - xyz[above, 0]
    vy = xyz[below, 1] - xyz[above, 1]
    vz = xyz[below, 2] - xyz[above, 2]
    nx = np.float64(vy * uz - vz * uy)
    ny = np.float64(vz * ux - vx * uz)
    nz = np.float64(vx * uy - vy * ux)
    dot = nx * up[0] + ny * up[1] + nz * up[2]
    limit = cos_min - UNNORMALISED_SLACK
    if limit <= 0.0:
        return True
    return bool(dot > 0.0 and dot * dot >= limit * limit * (nx * nx + ny * ny + nz * nz))


@kernel("f4[:, ::1], b1[::1], i8, i8, i8, i8, i8, f4, i8, f8[::1], f8, i8[::1], f4[:, ::1]")
def facing_normals(
    xyz: np.ndarray,
    valid: np.ndarray,
    width: int,
    r0: int,
    r1: int,
    c0: int,
    c1: int,
    gap2: np.float32,
    step: int,
    up: np.ndarray,
    cos_min: float,
    index: np.ndarray,
    normals: np.ndarray,
) -> int:
    """List the pixels with a normal that may face ``up``, in raster order; return the count.

    A pixel has a normal when the stretches ``step`` pixels left to right and up to down
    hold (every link valid and shorter than ``sqrt(gap2)``, as `point_normals` on the
    broken-link counts of `gap_prefix`), its value that of `point_normals`. Only pixels
    whose normal, in float64, lies within ``cos_min`` of ``up`` are listed, and their
    stretches are tested only then: most pixels of a frame face elsewhere. The links are
    tested lazily, each at most once: along the row, and per column (the rows go down, so
    each column's window only moves on), the last broken link seen is kept. ``xyz`` (H·W,
    3) float32 and ``valid`` (H·W,) bool are the frame's, rows ``r0 ≤ r < r1`` and columns
    ``c0 ≤ c < c1`` a box holding every valid pixel; ``index`` (M,) int64 ← flat pixels,
    ``normals`` (M, 3) float32 ← their normals, M at least the valid pixels.
    """
    n = 0
    # unsigned flat steps for the per-pixel reads (see `_convexity_kernels`' note)
    across, down = np.uint64(step), np.uint64(step * width)
    one, w = np.uint64(1), np.uint64(width)
    # per column: links (k, k + 1) down it are tested for k ≤ col_done; the last broken one
    col_done = np.full(width, r0 - 1, dtype=np.int64)
    col_break = np.full(width, r0 - 2 * step - 2, dtype=np.int64)
    for r in range(r0 + step, r1 - step):
        row_done = c0 - 1
        row_break = c0 - 2 * step - 2
        base = np.uint64(r * width)
        for c in range(c0 + step, c1 - step):
            i = r * width + c
            u = np.uint64(i)
            # the stretches' ends and middle must be valid before anything is computed
            if not (
                valid[u]
                and valid[u - across]
                and valid[u + across]
                and valid[u - down]
                and valid[u + down]
            ):
                continue
            if not _may_face(xyz, u, across, down, up, cos_min):
                continue
            if not _normal_of(xyz, u, across, down, normals, n):
                continue
            dot = (
                np.float64(normals[n, 0]) * up[0]
                + np.float64(normals[n, 1]) * up[1]
                + np.float64(normals[n, 2]) * up[2]
            )
            if dot < cos_min:
                continue
            # the row's links j, c − step ≤ j < c + step (earlier ones do not matter)
            row_done = max(row_done, c - step - 1)
            while row_done < c + step - 1:
                row_done += 1
                a = base + np.uint64(row_done)
                # each link as `gap_prefix` counts it, written out (with the column's state
                # in locals below: a call per link and a store per broken one made this pass
                # twice as slow on a frame of many box tops)
                if not (valid[a] and valid[a + one] and _near(xyz, a, a + one, gap2)):
                    row_break = row_done
            if row_break >= c - step:
                continue
            cu = np.uint64(c)
            done = max(col_done[cu], r - step - 1)
            broken = col_break[cu]
            while done < r + step - 1:
                done += 1
                a = np.uint64(done) * w + cu
                if not (valid[a] and valid[a + w] and _near(xyz, a, a + w, gap2)):
                    broken = done
            col_done[cu], col_break[cu] = done, broken
            if broken >= r - step:
                continue
            index[n] = i
            n += 1
    return n


@kernel("f4[:, ::1], i8[::1], f8[:, ::1]")
def gather_rows64(xyz: np.ndarray, idx: np.ndarray, out: np.ndarray) -> None:
    """``out[k] = xyz[idx[k]]`` in float64 (exact: every float32 is a float64)."""
    for k in range(idx.size):
        i = idx[k]
        out[k, 0] = xyz[i, 0]
        out[k, 1] = xyz[i, 1]
        out[k, 2] = xyz[i, 2]


@kernel("f4[:, ::1], i8[::1], f8[:, ::1], f8[::1]")
def gather_centred(xyz: np.ndarray, idx: np.ndarray, out: np.ndarray, centroid: np.ndarray) -> None:
    """``out[k] = xyz[idx[k]] − centroid`` in float64, ``centroid`` ← the rows' mean (M ≥ 1).

    `gather_rows64`, then ``out.mean(axis=0)`` and ``out -= centroid`` as numpy computes
    them, in two passes instead of four: numpy sums an (M, 3) C-contiguous array down its
    rows one row after another from 0.0 (tested bit for bit), then divides by the count.
    """
    s0 = s1 = s2 = 0.0
    for k in range(idx.size):
        i = idx[k]
        x, y, z = np.float64(xyz[i, 0]), np.float64(xyz[i, 1]), np.float64(xyz[i, 2])
        out[k, 0], out[k, 1], out[k, 2] = x, y, z
        s0 += x
        s1 += y
        s2 += z
    count = np.float64(idx.size)
    c0, c1, c2 = s0 / count, s1 / count, s2 / count
    centroid[0], centroid[1], centroid[2] = c0, c1, c2
    for k in range(idx.size):
        out[k, 0] -= c0
        out[k, 1] -= c1
        out[k, 2] -= c2


@kernel("b1[::1], i8[::1]")
def keep_listed(keep: np.ndarray, index: np.ndarray) -> int:
    """Compact ``index`` (M,) int64 in place to its entries where ``keep`` (M,) bool; return K.

    ``index[:K]`` becomes ``index[keep]`` (the order kept), with no new array.
    """
    k = 0
    for i in range(keep.size):
        if keep[i]:
            index[k] = index[i]
            k += 1
    return k


@kernel("f8[::1], f8[::1], f8, f8, f8[::1]")
def height_area(
    heights: np.ndarray, cells: np.ndarray, lo: float, distance: float, area: np.ndarray
) -> None:
    """``area[b] +=`` the ``cells`` (M,) of the ``heights`` (M,) in bin b (``distance`` wide).

    As ``np.bincount(np.floor((heights - lo) / distance).astype(np.int64), weights=cells)``:
    the same float64 operations, the weights added in the same order. ``area`` (B,) float64,
    zero on entry, B the largest bin + 1; every height is at least ``lo``.
    """
    for k in range(heights.size):
        area[np.int64(np.floor((heights[k] - lo) / distance))] += cells[k]


@kernel("i8[::1], f8[::1], f8, f8, b1[::1], i8[::1]")
def height_window(
    cand: np.ndarray,
    heights: np.ndarray,
    lo: float,
    hi: float,
    inside: np.ndarray,
    near: np.ndarray,
) -> int:
    """``inside`` (M,) ← ``lo ≤ heights < hi``; ``near[:K]`` ← ``cand[inside]``; return K."""
    k = 0
    for i in range(cand.size):
        hit = heights[i] >= lo and heights[i] < hi
        inside[i] = hit
        if hit:
            near[k] = cand[i]
            k += 1
    return k


@kernel("i8[::1], f8[::1], f8[::1], b1[::1], b1[::1]")
def without_tried(
    cand: np.ndarray, heights: np.ndarray, cells: np.ndarray, taken: np.ndarray, inside: np.ndarray
) -> int:
    """Compact ``cand``, ``heights``, ``cells`` (M,) in place to the untried ones; return K.

    A candidate is tried when it was ``inside`` (M,) bool the window or its pixel is set in
    ``taken`` (H·W,) bool: ``keep = ~(taken[cand] | inside)``, the order kept.
    """
    k = 0
    for i in range(cand.size):
        if not (taken[cand[i]] or inside[i]):
            cand[k] = cand[i]
            heights[k] = heights[i]
            cells[k] = cells[i]
            k += 1
    return k


@kernel("b1[::1], i8, i8, i8[::1]")
def set_between(mask: np.ndarray, lo: int, hi: int, out: np.ndarray) -> int:
    """``out[:K]`` ← the set pixels of ``mask`` (N,) bool in ``lo ≤ i < hi``, ascending; return K.

    ``np.flatnonzero(mask)`` when every set pixel lies in that span (a patch's walk gives
    it), scanning the span only.
    """
    k = 0
    for i in range(lo, hi):
        if mask[i]:
            out[k] = i
            k += 1
    return k
