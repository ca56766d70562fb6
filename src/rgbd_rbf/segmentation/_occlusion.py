"""Join the pieces of a surface that an object in front of it cuts in two.

A box lying across another, or standing in front of it, splits the far box's face into two
regions that no grid path connects, so neither a depth gap nor a crease test can join them.
The evidence that they are one surface lies along the rows and columns that cross the
occluder: a run of region A, then a run of region C whose points all lie in front of the
line from A's last point to B's first, then a run of region B, where A's and B's patches
next to the occluder face the same way and the step from one to the other runs along that
face (it continues the plane). Each such row or column is a *bridge*; two regions joined by
at least ``min_bridges`` bridges become one.

The bridges are found by a compiled scan (`_occlusion_kernels.line_bridges`) or, for the
numpy reference of `segment_convex`, by whole-array numpy (`_row_bridges`); the two are
tested equal.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._occlusion_kernels import line_bridges
from rgbd_rbf.segmentation._region_kernels import relabel

__all__ = ["join_occluded", "join_table", "occluded_pairs"]

#: A function listing the bridges' (A, B) labels, as `_numpy_bridges`.
Bridges = Callable[..., tuple[NDArray[np.int32], NDArray[np.int32]]]

#: the two patches' normals within this angle, and the step between them within this angle
#: of their plane, degrees (the default of `segment_convex`'s ``bridge_angle``)
BRIDGE_ANGLE = 10.0
#: every point of the occluder's run lies at least this far in front, metres (the default of
#: ``bridge_gap``)
IN_FRONT = 0.01


def join_occluded(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has_normal: NDArray[np.bool_],
    reach: int,
    min_bridges: int,
    reference: bool = False,
    angle: float = BRIDGE_ANGLE,
    in_front: float = IN_FRONT,
    count: int | None = None,
) -> NDArray[np.int32]:
    """Merge regions that continue one surface behind an occluder; raster order is kept.

    Parameters
    ----------
    labels : (H, W) int32
        Regions 1..R in raster order of their first pixel, 0 = none (as `segment_convex`).
    xyz : (H, W, 3) float32, metres
        All points of the frame (NaN = none), support pixels included.
    normals : (H * W, 3) float32
        Unit normals, read only where ``has_normal``.
    has_normal : (H, W) bool
        Pixels with a normal.
    reach : int
        A patch next to the occluder is the nearest pixel with a normal at most this many
        pixels into the region.
    min_bridges : int
        Rows plus columns needed to join two regions; 0 joins nothing.
    reference : bool, default False
        Find the bridges with whole-array numpy instead of the compiled scan.
    angle : float, default `BRIDGE_ANGLE`
        The patches' normals agree, and the step between them lies in their plane, within
        this angle, degrees.
    in_front : float, default `IN_FRONT`
        Every point of the occluder's run lies at least this far in front, metres.
    count : int, optional
        R, when the caller knows it (spares a pass over the labels).

    Returns
    -------
    labels : (H, W) int32
        The same regions with the joined ones under one label, renumbered 1..R' in raster
        order (a new array when anything was joined, else ``labels`` itself).
    """
    n = int(labels.max(initial=0)) if count is None else count
    h, w = labels.shape
    find = _numpy_bridges if reference else _compiled_bridges
    tests = (reach, min_bridges, _Tolerances(angle, in_front))
    joined = occluded_pairs(labels, xyz, normals.reshape(h, w, 3), has_normal, tests, n, find)
    if not joined:
        return labels
    return _merge(labels, joined, n)


def occluded_pairs(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has_normal: NDArray[np.bool_],
    tests: tuple[int, int, _Tolerances],
    count: int,
    find: Bridges,
) -> list[tuple[int, int]]:
    """Return the pairs `join_occluded` joins; ``tests``: ``(reach, min_bridges, limits)``.

    ``find`` (`_compiled_bridges` or `_numpy_bridges`, with its room bound by a stream)
    lists the bridges; ``normals`` (H, W, 3).
    """
    reach, min_bridges, tol = tests
    if min_bridges < 1 or count < 3:
        return []
    a, b = find(labels, xyz, normals, has_normal, reach, tol)
    counts: dict[tuple[int, int], int] = {}
    for pair in zip(np.minimum(a, b).tolist(), np.maximum(a, b).tolist(), strict=True):
        counts[pair] = counts.get(pair, 0) + 1
    return [pair for pair, n in counts.items() if n >= min_bridges]


class _Tolerances:
    """The bridge tests' limits: cosine and sine of the angle, the occluder's distance."""

    def __init__(self, angle: float = BRIDGE_ANGLE, in_front: float = IN_FRONT) -> None:
        self.cos = float(np.cos(np.radians(angle)))
        self.sin = float(np.sin(np.radians(angle)))
        self.in_front = float(in_front)


def _compiled_bridges(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has: NDArray[np.bool_],
    reach: int,
    tol: _Tolerances | None = None,
    room: tuple[NDArray[np.int32], NDArray[np.int32]] | None = None,
) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Return the (A, B) labels of every row and column bridge, by `line_bridges`.

    ``room``: two (≥ 2·H·W,) int32 arrays (a stream's, kept) that receive them, the rows'
    bridges then the columns' (at most one per run of a line); else new ones.
    """
    tol = tol or _Tolerances()
    h, w = labels.shape
    flat = (
        np.ascontiguousarray(labels).ravel(),
        np.ascontiguousarray(xyz).reshape(-1, 3),
        np.ascontiguousarray(normals).reshape(-1, 3),
        np.ascontiguousarray(has).ravel(),
    )
    out_a, out_b = room or (np.empty(2 * h * w, np.int32), np.empty(2 * h * w, np.int32))
    n = 0
    for lines, length, stride, step in ((h, w, w, 1), (w, h, 1, w)):
        n += line_bridges(*flat, lines, length, stride, step, reach, tol.cos, tol.sin,
                          tol.in_front, out_a[n:], out_b[n:])  # fmt: skip
    return out_a[:n], out_b[:n]


def _numpy_bridges(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has: NDArray[np.bool_],
    reach: int,
    tol: _Tolerances | None = None,
) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Return the (A, B) labels of every row and column bridge, by whole-array numpy."""
    tol = tol or _Tolerances()
    c = np.ascontiguousarray
    along_columns = (labels.T, xyz.transpose(1, 0, 2), normals.transpose(1, 0, 2), has.T)
    found = [
        _row_bridges(c(lab), c(pts), c(nrm), c(ok), reach, tol)
        for lab, pts, nrm, ok in ((labels, xyz, normals, has), along_columns)
    ]
    return np.concatenate([f[0] for f in found]), np.concatenate([f[1] for f in found])


def _row_bridges(
    lab: NDArray[np.int32],
    xyz: NDArray[np.float32],
    normals: NDArray[np.float32],
    has: NDArray[np.bool_],
    reach: int,
    tol: _Tolerances,
) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Return the (A, B) labels of every row bridge (see the module docstring)."""
    h, w = lab.shape
    flat = lab.ravel()
    prev = np.zeros_like(lab)
    prev[:, 1:] = lab[:, :-1]
    nxt = np.zeros_like(lab)
    nxt[:, :-1] = lab[:, 1:]
    starts = np.flatnonzero((lab != 0) & (lab != prev))
    ends = np.flatnonzero((lab != 0) & (lab != nxt))  # one end per start, in the same order
    empty = np.zeros(0, np.int32)
    if starts.size < 3:
        return empty, empty
    row, run = starts // w, flat[starts]
    i = np.arange(starts.size - 2)
    a_lab, c_lab, b_lab = run[i], run[i + 1], run[i + 2]
    cand = (row[i] == row[i + 2]) & (a_lab != b_lab) & (a_lab != c_lab) & (b_lab != c_lab)
    i = i[cand]
    if i.size == 0:
        return empty, empty
    a_start, a_end, b_start, b_end = starts[i], ends[i], starts[i + 2], ends[i + 2]
    a_lab, c_lab, b_lab = a_lab[cand], c_lab[cand], b_lab[cand]
    # the nearest pixel with a normal inside each run, at most `reach` pixels from the occluder
    col = np.broadcast_to(np.arange(w), (h, w))
    last = np.maximum.accumulate(np.where(has, col, -1), axis=1).ravel()
    first = np.minimum.accumulate(np.where(has, col, w)[:, ::-1], axis=1)[:, ::-1].ravel()
    base = row[i] * w
    pa, pb = base + last[a_end], base + first[b_start]
    ok = (pa >= np.maximum(a_start, a_end - reach)) & (pb <= np.minimum(b_end, b_start + reach))
    pts = xyz.reshape(-1, 3)
    nrm = normals.reshape(-1, 3)
    pa, pb = np.where(ok, pa, a_end), np.where(ok, pb, b_start)
    # where ok is already False the normals may be unset memory: zero them before arithmetic
    na = np.where(ok[:, None], nrm[pa], 0).astype(np.float64)
    nb = np.where(ok[:, None], nrm[pb], 0).astype(np.float64)
    step = pts[pb].astype(np.float64) - pts[pa].astype(np.float64)
    dist = np.sqrt((step * step).sum(axis=1))
    ok &= (na * nb).sum(axis=1) >= tol.cos
    ok &= np.abs((na * step).sum(axis=1)) <= tol.sin * dist
    ok &= np.abs((nb * step).sum(axis=1)) <= tol.sin * dist
    ok &= _occluder_in_front(flat, pts, a_end, b_start, c_lab, tol.in_front)
    return a_lab[ok], b_lab[ok]


def _occluder_in_front(
    flat: NDArray[np.int32],
    pts: NDArray[np.float32],
    a_end: NDArray[np.int64],
    b_start: NDArray[np.int64],
    c_lab: NDArray[np.int32],
    in_front: float,
) -> NDArray[np.bool_]:
    """Return per candidate whether the occluder fills half the stretch, all in front.

    Its pixels must fill at least half the stretch between A and B, and each lie
    ``in_front`` metres before the surface from A's last point to B's first.

    A plane's inverse depth is linear along an image row, so the surface's depth at a
    stretch pixel is interpolated in 1 / z.
    """
    length = b_start - a_end - 1
    k = np.repeat(np.arange(length.size), length)
    offset = np.arange(k.size) - np.repeat(np.cumsum(length) - length, length)
    pos = a_end[k] + 1 + offset
    t = (offset + 1) / (length[k] + 1)
    za, zb = pts[a_end, 2].astype(np.float64), pts[b_start, 2].astype(np.float64)
    behind = 1.0 / ((1 - t) / za[k] + t / zb[k])
    occluder = flat[pos] == c_lab[k]
    with np.errstate(invalid="ignore"):
        front = pts[pos, 2] < behind - in_front
    bad = np.bincount(k, weights=occluder & ~front, minlength=length.size)
    filled = np.bincount(k, weights=occluder, minlength=length.size)
    ok: NDArray[np.bool_] = (bad == 0) & (2 * filled >= length) & (za > 0) & (zb > 0)
    return ok


def _merge(
    labels: NDArray[np.int32],
    pairs: list[tuple[int, int]],
    count: int | None = None,
    out: NDArray[np.int32] | None = None,
) -> NDArray[np.int32]:
    """Join the label pairs; each set takes its smallest label, so raster order survives.

    ``count``: the largest label, when the caller knows it. ``out`` (H, W) int32 receives
    the joined labels (it may be ``labels`` itself); by default a new array.
    """
    n = int(labels.max()) if count is None else count
    table = join_table(pairs, n)
    merged = np.empty(labels.shape, dtype=np.int32) if out is None else out
    relabel(np.ascontiguousarray(labels).ravel(), table, merged.reshape(-1))
    return merged


def join_table(pairs: list[tuple[int, int]], n: int) -> NDArray[np.int32]:
    """(n + 1,) int32: each label 0..n's number after joining ``pairs`` (as `_merge` gives).

    Each set of joined labels takes the number of its smallest label among the sets' least
    labels, counted from 1 in ascending order (0 stays 0).
    """
    root = np.arange(n + 1)

    def find(x: int) -> int:
        while root[x] != x:
            x = int(root[x])
        return x

    for a, b in sorted(pairs):
        ra, rb = find(a), find(b)
        root[max(ra, rb)] = min(ra, rb)
    final = _roots(root)
    keep = final == np.arange(n + 1)
    number = np.cumsum(keep) - 1  # label 0 stays 0: it is its own root
    table: NDArray[np.int32] = number[final].astype(np.int32)
    return table


def _roots(parent: NDArray[np.int64]) -> NDArray[np.int64]:
    """Every label's root in a forest of ``parent`` links (each ≤ its label, roots their own).

    Pointer jumping, a whole-array step at a time, instead of a walk per label: the trees
    are shallow, so a few steps reach every root.
    """
    final = parent
    while True:
        jumped = final[final]
        if np.array_equal(jumped, final):
            return final
        final = jumped
