"""A small part of an object (a mug's handle, a piece of its inside) joined to it (private).

A handle meets its mug's wall across a concave crease, and is seen apart from it over the
hole it makes; a piece of a container's inside, cut at a concave bend, may lie beside the
join of `_containers`. Each stays its own region, and the classifier gets a face of an
object instead of the object. A region A joins the region B when

1. A touches B in 3-D and nothing else: at least `MIN_CONTACTS` pixel pairs, one in each,
   at most `REACH` rows and columns apart on the grid, lie within ``max_gap`` of each
   other, and A has that many with no other region (a handle is attached to its mug at
   its two ends; across the hole, the pixels beyond are far behind);
2. A is small beside B: at most ``share`` of B's pixels;
3. A floats: its lowest point lies at least ``lift`` metres above the support and at least
   ``rise`` above B's lowest point. An object standing on the support, or a box standing
   beside another, reaches down as far as its neighbour; a handle or an inside does not;
4. A lies within B's height: its highest point at most `TOP_SLACK` above B's. A box lying
   on top of another rises above it.

The decisions read the regions as they are before any of them joins (each A at most one
B), so the result does not depend on their order; a part of a part joins the whole. Without
a support plane there are no heights, and nothing joins.

The compiled passes (`_part_kernels.part_stats`, `_part_kernels.part_contacts`) and the
numpy references here (`part_stats_reference`, `part_contacts_reference`) give the same
heights and the same counts, bit for bit, but for a candidate the compiled search leaves
once it touches two regions (its counts so far), hence the same labels.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._occlusion import _merge
from rgbd_rbf.segmentation._part_kernels import part_contacts, part_stats

__all__ = [
    "MIN_CONTACTS",
    "REACH",
    "TOP_SLACK",
    "join_parts",
    "part_contacts_reference",
    "part_pairs",
    "part_stats_reference",
]

#: rows and columns either side of a part's pixel searched for its contacts. Fixed, not
#: tuned: a handle's end meets the wall a pixel or two from where the crease parts them
REACH = 3
#: pixel pairs that make a contact between two regions. Fixed, not tuned: a few pixels of
#: a handle's end, each seen from several of the wall's
MIN_CONTACTS = 10
#: metres a part may rise above the highest point of the region it joins (a handle's top
#: at the rim, seen a little above it). Fixed, not tuned
TOP_SLACK = 0.01

#: (count, low, high) per region 0..R: pixels, lowest and highest height (float32 metres)
Stats = tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]


def join_parts(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    max_gap: float,
    options: tuple[float, float, float],
    plane: NDArray[np.float32] | None,
    reference: bool = False,
) -> NDArray[np.int32]:
    """Join each small floating part to the one region it touches (module docstring).

    Parameters
    ----------
    labels : (H, W) int32
        Regions 1..R in raster order of their first pixel, 0 = none.
    xyz : (H, W, 3) float32, metres
        The frame's points (NaN = none).
    max_gap : float
        Points closer than this, metres, touch.
    options : (share, lift, rise)
        The largest size of a part as a share of the region it joins (0 joins nothing); the
        least height of its lowest point above the support, and above that region's lowest
        point, metres.
    plane : (4,) float32 or None
        The support: unit normal facing the camera and offset (height = n · p + offset);
        None joins nothing.
    reference : bool, default False
        Count with whole-array numpy instead of the compiled passes.

    Returns
    -------
    labels : (H, W) int32
        The joined regions under their smallest label, raster order kept (``labels`` itself
        when none join).
    """
    pairs = part_pairs(labels, xyz, max_gap, options, plane, reference)
    return _merge(labels, pairs) if pairs else labels


def part_pairs(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    max_gap: float,
    options: tuple[float, float, float],
    plane: NDArray[np.float32] | None,
    reference: bool = False,
    count: int | None = None,
) -> list[tuple[int, int]]:
    """Return the (A, B) pairs `join_parts` joins, for a caller merging in place.

    The parameters are `join_parts`'; ``count``: the largest label, when known.
    """
    share, lift, rise = options
    if share <= 0 or plane is None:  # off: no pass over the labels
        return []
    n = int(labels.max(initial=0)) if count is None else count
    if n < 2:
        return []
    flat = np.ascontiguousarray(labels).reshape(-1)
    pts = np.ascontiguousarray(xyz, dtype=np.float32).reshape(-1, 3)
    stats = part_stats_reference(flat, pts, plane, n) if reference else _stats(flat, pts, plane, n)
    sizes, low, _ = stats
    # the tests of A alone, first: only these candidates' contacts are counted
    floats = low.astype(np.float64) >= lift
    candidates = np.flatnonzero((sizes <= share * sizes.max()) & floats & (sizes > 0))
    candidates = candidates[candidates > 0]
    if candidates.size == 0:
        return []
    row = np.full(n + 1, -1, np.int32)
    row[candidates] = np.arange(candidates.size, dtype=np.int32)
    gap2 = np.float32(max_gap) * np.float32(max_gap)
    width = labels.shape[1]
    if reference:
        contacts = part_contacts_reference(flat, pts, width, gap2, row, candidates.size)
    else:
        contacts = np.empty((candidates.size, n + 1), np.int32)
        part_contacts(flat, pts, width, REACH, gap2, row, MIN_CONTACTS, contacts)
    return _decide(candidates, contacts, stats, share, rise)


def _decide(
    candidates: NDArray[np.intp],
    contacts: NDArray[np.int32],
    stats: Stats,
    share: float,
    rise: float,
) -> list[tuple[int, int]]:
    """Return the pairs of the candidates touching one region only and passing the tests."""
    sizes, low, high = stats
    touching = contacts >= MIN_CONTACTS
    one = touching.sum(axis=1) == 1
    a, b = candidates[one], np.argmax(touching[one], axis=1)
    low64, high64 = low.astype(np.float64), high.astype(np.float64)
    good = (
        (sizes[a] <= share * sizes[b])
        & (low64[a] >= low64[b] + rise)
        & (high64[a] <= high64[b] + TOP_SLACK)
    )
    return [(int(x), int(y)) for x, y in zip(a[good], b[good], strict=True)]


def _stats(
    flat: NDArray[np.int32], pts: NDArray[np.float32], plane: NDArray[np.float32], n: int
) -> Stats:
    count = np.empty(n + 1, np.int64)
    low, high = np.empty(n + 1, np.float32), np.empty(n + 1, np.float32)
    part_stats(flat, pts, np.ascontiguousarray(plane, dtype=np.float32), count, low, high)
    return count, low, high


def part_stats_reference(
    flat: NDArray[np.int32], pts: NDArray[np.float32], plane: NDArray[np.float32], n: int
) -> Stats:
    """`part_stats` by whole-array numpy: ``(count, low, high)`` of regions 0..n.

    ``flat`` (N,) int32 labels, ``pts`` (N, 3) float32, ``plane`` (4,) float32.
    """
    count = np.bincount(flat, minlength=n + 1).astype(np.int64)
    count[0] = 0
    with np.errstate(invalid="ignore"):  # float32, in the kernel's order
        height = (plane[0] * pts[:, 0] + plane[1] * pts[:, 1] + plane[2] * pts[:, 2]) + plane[3]
    low = np.full(n + 1, np.inf, np.float32)
    high = np.full(n + 1, -np.inf, np.float32)
    seen = (flat > 0) & np.isfinite(height)
    np.minimum.at(low, flat[seen], height[seen])
    np.maximum.at(high, flat[seen], height[seen])
    return count, low, high


def part_contacts_reference(
    flat: NDArray[np.int32],
    pts: NDArray[np.float32],
    width: int,
    gap2: np.float32,
    row: NDArray[np.int32],
    n_candidates: int,
) -> NDArray[np.int32]:
    """`part_contacts` by whole-array numpy, one grid offset at a time: (n_candidates, R + 1)."""
    labels = flat.reshape(-1, width)
    grid = pts.reshape(*labels.shape, 3)
    h, w = labels.shape
    out = np.zeros((n_candidates, row.size), np.int32)
    for dr in range(-REACH, REACH + 1):
        for dc in range(-REACH, REACH + 1):
            # p at (r, c), q at (r + dr, c + dc): both on the grid
            r0, r1 = max(0, -dr), min(h, h - dr)
            c0, c1 = max(0, -dc), min(w, w - dc)
            if r0 >= r1 or c0 >= c1:
                continue
            a = labels[r0:r1, c0:c1]
            b = labels[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
            keep = (a > 0) & (b > 0) & (a != b)
            keep[keep] = row[a[keep]] >= 0
            if not keep.any():
                continue
            p = grid[r0:r1, c0:c1][keep]
            q = grid[r0 + dr : r1 + dr, c0 + dc : c1 + dc][keep]
            d = q - p
            with np.errstate(invalid="ignore"):
                near = (d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]) < gap2
            np.add.at(out, (row[a[keep][near]], b[keep][near]), 1)
    return out
