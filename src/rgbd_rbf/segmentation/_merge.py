"""Region stages of the convexity segmentation: wider creases, and joining convex neighbours.

*Wider creases* (``crease_width``): a crease line found by the patch test stops a pixel or
two short of an object's silhouette, where the pixels have no normal (a tin standing on a
can, a box lying on a tin), and the seeds of the two objects stay joined around its end.
Seeds within ``crease_width`` pixels of a crease pixel are dropped; growing gives them back.

*Convex neighbours* (``merge_share``): two touching regions are parted only by what seeded
them, and the seeds are also cut where no normal exists (a bowl's thin rim, noise on a
concave inner wall). As LCCP joins supervoxels over convex edges, two regions whose
boundary links mostly *join* (the patches either side meet convexly, or continue one smooth
surface) become one: a bowl's inside and its outside meet over the convex rim. A pair needs
`MIN_LINKS` evaluated links.

The compiled kernels (`_merge_kernels`) and the numpy references here agree exactly (tested).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._merge_kernels import (
    boundary_links,
    joined_pair_keys,
    widen_creases,
    widen_listed_creases,
)
from rgbd_rbf.segmentation._occlusion import _merge

#: A function listing the boundary links, (A, B, joins), as `boundary_links_reference`.
Links = Callable[..., tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.bool_]]]

__all__ = [
    "convex_pairs",
    "join_convex_neighbours",
    "joined_pairs",
    "joined_pairs_reference",
    "widen_creases_into",
    "widen_creases_reference",
    "widen_listed_into",
    "wider_creases",
]

#: Evaluated links two regions need before their boundary decides anything (fixed: one or
#: two links are noise).
MIN_LINKS = 3
#: Links the compiled scan first makes room for (a frame's boundaries between regions hold
#: a few thousand; more, and it runs again with room for all).
LINK_ROOM = 16384
#: Region pairs up to which `joined_pairs_reference` counts links in a table of every pair (one
#: bincount) rather than sorting the links' pairs.
DENSE_PAIRS = 1 << 18


def wider_creases(
    seeds: NDArray[np.bool_], has_normal: NDArray[np.bool_], width: int
) -> NDArray[np.bool_]:
    """Return (H, W) bool: ``seeds`` without the pixels within ``width`` of a crease pixel."""
    if width <= 0:
        return seeds
    out: NDArray[np.bool_] = np.array(seeds, dtype=np.bool_, order="C")
    widen_creases_into(out, has_normal, width, np.empty(seeds.shape, np.int32))
    return out


def widen_creases_into(
    seeds: NDArray[np.bool_],
    has_normal: NDArray[np.bool_],
    width: int,
    scratch: NDArray[np.int32],
) -> None:
    """`wider_creases` in place; ``scratch`` (H, W) int32 is overwritten (no allocation)."""
    if width > 0:
        widen_creases(seeds, has_normal, width, scratch)


def widen_listed_into(
    seeds: NDArray[np.bool_], creases: NDArray[np.int64], n: int, width: int
) -> None:
    """`wider_creases` in place, the crease pixels given: ``creases[:n]`` flat indices."""
    if width > 0:
        widen_listed_creases(seeds, creases, n, width)


def widen_creases_reference(
    seeds: NDArray[np.bool_], has_normal: NDArray[np.bool_], width: int
) -> NDArray[np.bool_]:
    """`wider_creases` by whole-array numpy (a maximum filter of the crease mask)."""
    crease = has_normal & ~seeds
    h, w = seeds.shape
    near = np.zeros((h + 2 * width, w + 2 * width), bool)
    for dr in range(2 * width + 1):
        for dc in range(2 * width + 1):
            near[dr : dr + h, dc : dc + w] |= crease
    out: NDArray[np.bool_] = seeds & ~near[width : width + h, width : width + w]
    return out


def join_convex_neighbours(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has_normal: NDArray[np.bool_],
    prefix: tuple[NDArray[np.int32], NDArray[np.int32]],
    options: tuple[int, float, float, float],
    reference: bool = False,
    count: int | None = None,
) -> NDArray[np.int32]:
    """Join touching regions whose boundary links mostly join (see the module docstring).

    Parameters
    ----------
    labels : (H, W) int32
        Regions ≥ 1 (any numbering), 0 = none.
    xyz : (H, W, 3) float32, metres
        The frame's points.
    normals : (H * W, 3) float32
        Unit normals, read only where ``has_normal``.
    has_normal : (H, W) bool
        Pixels with a normal.
    prefix : (rows, cols), each (H, W) int32
        Broken-link counts of `gap_prefix` (the stretches a patch test may use).
    options : (reach, max_gap, crease_angle, share)
        Patches at most ``reach`` pixels from the link; regions touch across links shorter
        than ``max_gap`` metres; the angle, degrees, of a bend and of a smooth step; the
        share of joining links a pair needs (0 joins nothing).
    reference : bool, default False
        Classify the links with whole-array numpy instead of the compiled kernel.
    count : int, optional
        The largest label, when the caller knows it (spares a pass over the labels).

    Returns
    -------
    labels : (H, W) int32
        The joined regions under their smallest label (``labels`` itself when none join).
    """
    n = int(labels.max(initial=0)) if count is None else count
    args = (labels, xyz, normals, has_normal, prefix, options)
    pairs = convex_pairs(*args, n, boundary_links_reference if reference else None)
    return _merge(labels, pairs, n) if pairs else labels


def convex_pairs(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has_normal: NDArray[np.bool_],
    prefix: tuple[NDArray[np.int32], NDArray[np.int32]],
    options: tuple[int, float, float, float],
    count: int,
    find: Links | None = None,
    keys: NDArray[np.int64] | None = None,
) -> list[tuple[int, int]]:
    """Return the region pairs `join_convex_neighbours` joins (labels 1..``count``).

    ``find`` lists the boundary links: the compiled scan by default; a stream passes it
    with its kept room for the links (`_compiled_links`' ``room``) and ``keys`` (≥ 2·H·W,)
    int64, the pairs' count's scratch. With `boundary_links_reference` the pairs are
    counted by numpy too (`joined_pairs_reference`).
    """
    reach, max_gap, angle, share = options
    if share <= 0 or count < 2:
        return []
    tol = (
        np.float32(max_gap) * np.float32(max_gap),
        np.float32(np.cos(np.radians(angle))),
        np.float32(np.sin(np.radians(angle))),
    )
    reference = find is boundary_links_reference
    find = find or _compiled_links
    a, b, joins = find(labels, xyz, normals.reshape(-1, 3), has_normal, prefix, reach, tol)
    if reference:
        return joined_pairs_reference(a, b, joins, count, share)
    return joined_pairs(a, b, joins, count, share, keys)


def joined_pairs(
    a: NDArray[np.int32],
    b: NDArray[np.int32],
    joins: NDArray[np.bool_],
    n: int,
    share: float,
    keys: NDArray[np.int64] | None = None,
) -> list[tuple[int, int]]:
    """`joined_pairs_reference` by the compiled count (`joined_pair_keys`), ascending.

    ``keys`` (≥ links,) int64 is its scratch (a stream's, kept); by default a new one.
    """
    scratch = np.empty(a.size, np.int64) if keys is None else keys
    found = joined_pair_keys(
        np.ascontiguousarray(a, np.int32), np.ascontiguousarray(b, np.int32),
        np.ascontiguousarray(joins, np.bool_), n, float(share), MIN_LINKS, scratch,
    )  # fmt: skip
    return [(int(k // (n + 1)), int(k % (n + 1))) for k in scratch[:found].tolist()]


def joined_pairs_reference(
    a: NDArray[np.int32], b: NDArray[np.int32], joins: NDArray[np.bool_], n: int, share: float
) -> list[tuple[int, int]]:
    """Return the region pairs with `MIN_LINKS` links or more, ``share`` of them joining."""
    lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
    key = lo * (n + 1) + hi
    if (n + 1) ** 2 <= max(DENSE_PAIRS, 4 * key.size):
        # a count per possible pair: no sort (a frame's few hundred regions)
        total = np.bincount(key, minlength=(n + 1) ** 2)
        joined = np.bincount(key, weights=joins, minlength=(n + 1) ** 2)
        good = np.flatnonzero((total >= MIN_LINKS) & (joined >= share * total))
    else:
        keys, inverse = np.unique(key, return_inverse=True)
        total = np.bincount(inverse, minlength=keys.size)
        joined = np.bincount(inverse, weights=joins, minlength=keys.size)
        good = keys[(total >= MIN_LINKS) & (joined >= share * total)]
    return [(int(k // (n + 1)), int(k % (n + 1))) for k in good]


def _compiled_links(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has: NDArray[np.bool_],
    prefix: tuple[NDArray[np.int32], NDArray[np.int32]],
    reach: int,
    tol: tuple[np.float32, np.float32, np.float32],
    room: tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.bool_]] | None = None,
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.bool_]]:
    """`boundary_links`' links, as views of ``room`` (A, B, joins) when it is given.

    Without ``room`` the scan first makes room for `LINK_ROOM` links (and runs again with
    room for all when there are more); a stream's kept room holds two links per pixel, all
    there can be.
    """
    flat = np.ascontiguousarray(labels).ravel()
    pts = np.ascontiguousarray(xyz).reshape(-1, 3)
    args = (flat, pts, np.ascontiguousarray(normals), np.ascontiguousarray(has).ravel(),
            *prefix, labels.shape[1], reach, *tol)  # fmt: skip
    size = LINK_ROOM
    while True:
        out_a, out_b, out_join = room or (
            np.empty(size, np.int32),
            np.empty(size, np.int32),
            np.empty(size, np.bool_),
        )
        n = boundary_links(*args, out_a, out_b, out_join)
        if n <= out_a.size:
            return out_a[:n], out_b[:n], out_join[:n]
        size, room = n, None


def boundary_links_reference(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has: NDArray[np.bool_],
    prefix: tuple[NDArray[np.int32], NDArray[np.int32]],
    reach: int,
    tol: tuple[np.float32, np.float32, np.float32],
) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.bool_]]:
    """`boundary_links` by whole-array numpy: the same links, in another order."""
    gap2, cos_max, sin_tol = tol
    h, w = labels.shape
    pts = xyz.reshape(-1, 3)
    flat, hf = labels.ravel(), has.ravel()
    found = []
    for axis, step in ((1, 1), (0, w)):
        r, c = np.nonzero(_links(labels, xyz, gap2, axis))
        i = r * w + c
        back, ahead = (c, w - 2 - c) if axis == 1 else (r, h - 2 - r)
        pa, pb = (
            _farthest(flat, hf, i, -step, back, reach),
            _farthest(flat, hf, i + step, step, ahead, reach),
        )
        ok = (pa >= 0) & (pb >= 0)
        line = prefix[0] if axis == 1 else prefix[1]
        qa, qb = np.where(ok, pa, 0), np.where(ok, pb, 0)
        ok &= line.ravel()[qa] == line.ravel()[qb]
        i, qa, qb = i[ok], qa[ok], qb[ok]
        joins = _joins(pts[qa], pts[qb], normals[qa], normals[qb], cos_max, sin_tol)
        found.append((flat[i], flat[i + step], joins))
    return (
        np.concatenate([f[0] for f in found]),
        np.concatenate([f[1] for f in found]),
        np.concatenate([f[2] for f in found]),
    )


def _links(labels: np.ndarray, xyz: np.ndarray, gap2: np.float32, axis: int) -> np.ndarray:
    """(H, W) bool: pixel and its right (axis 1) or lower (axis 0) neighbour, two regions."""
    here = labels[:, :-1] if axis == 1 else labels[:-1]
    there = labels[:, 1:] if axis == 1 else labels[1:]
    d = (xyz[:, 1:] - xyz[:, :-1]) if axis == 1 else (xyz[1:] - xyz[:-1])
    with np.errstate(invalid="ignore"):
        near = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2] < gap2
    out = np.zeros(labels.shape, bool)
    view = out[:, :-1] if axis == 1 else out[:-1]
    view[...] = (here != 0) & (there != 0) & (here != there) & near
    return out


def _farthest(
    flat: np.ndarray, has: np.ndarray, start: np.ndarray, step: int, left: np.ndarray, reach: int
) -> np.ndarray:
    """Per start: the farthest pixel (< ``reach`` steps) of its region with a normal, or −1."""
    found = np.full(start.size, -1, np.int64)
    lab = flat[start]
    for k in range(reach - 1, -1, -1):
        p = start + k * step
        inside = k <= left
        q = np.where(inside, p, start)
        hit = (found < 0) & inside & (flat[q] == lab) & has[q]
        found[hit] = p[hit]
    return found


def _joins(
    xa: np.ndarray,
    xb: np.ndarray,
    na: np.ndarray,
    nb: np.ndarray,
    cos_max: np.float32,
    sin_tol: np.float32,
) -> np.ndarray:
    """Per link: convex bend, or a step within ``sin_tol`` of both planes (as `_joins`)."""
    d = xb - xa
    cos = na[:, 0] * nb[:, 0] + na[:, 1] * nb[:, 1] + na[:, 2] * nb[:, 2]
    dn = na - nb
    conv = dn[:, 0] * -d[:, 0] + dn[:, 1] * -d[:, 1] + dn[:, 2] * -d[:, 2]
    dist = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    off_a = np.abs(na[:, 0] * d[:, 0] + na[:, 1] * d[:, 1] + na[:, 2] * d[:, 2])
    off_b = np.abs(nb[:, 0] * d[:, 0] + nb[:, 1] * d[:, 1] + nb[:, 2] * d[:, 2])
    smooth = (off_a <= sin_tol * dist) & (off_b <= sin_tol * dist)
    joins: np.ndarray = np.where(cos < cos_max, conv > 0, smooth)
    return joins
