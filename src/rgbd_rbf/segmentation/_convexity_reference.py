"""Plain numpy reference of the convexity segmentation, for testing the fast path.

Each stage is written with whole-array slices instead of loops over pixels, with the same
float32 arithmetic in the same order as `_convexity_kernels`, so the two agree pixel for
pixel. The seed components come from the depth-gap reference (`segment_points_reference`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rgbd_rbf.segmentation._containers import join_containers
from rgbd_rbf.segmentation._merge import join_convex_neighbours, widen_creases_reference
from rgbd_rbf.segmentation._occlusion import join_occluded
from rgbd_rbf.segmentation._parts import join_parts
from rgbd_rbf.segmentation._reference import segment_points_reference

__all__ = ["segment_convex_reference"]


def _shift(a: np.ndarray, dr: int, dc: int, fill: Any) -> np.ndarray:
    """``out[r, c] = a[r + dr, c + dc]``, ``fill`` outside the grid."""
    out = np.full_like(a, fill)
    h, w = a.shape[:2]
    out[max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)] = a[
        max(0, dr) : h - max(0, -dr), max(0, dc) : w - max(0, -dc)
    ]
    return out


def _sqdist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a - b
    squared: np.ndarray = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    return squared


def gap_prefix_reference(
    xyz: np.ndarray, ok: np.ndarray, gap2: np.float32
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(rows, cols)`` (H, W) int32 counts of broken links, as `gap_prefix`."""
    h, w = ok.shape
    d_row = _sqdist(xyz[:, 1:], xyz[:, :-1])
    with np.errstate(invalid="ignore"):
        broken_row = ~(ok[:, 1:] & ok[:, :-1] & (d_row < gap2))
        broken_col = ~(ok[1:] & ok[:-1] & (_sqdist(xyz[1:], xyz[:-1]) < gap2))
    rows = np.zeros((h, w), np.int32)
    rows[:, 1:] = np.cumsum(broken_row, axis=1)
    cols = np.zeros((h, w), np.int32)
    cols[1:] = np.cumsum(broken_col, axis=0)
    return rows, cols


def _unbroken(rows: np.ndarray, cols: np.ndarray, reach: int, axis: int) -> np.ndarray:
    """Return (H, W) bool: the stretch ``reach`` pixels either side along ``axis`` is whole."""
    h, w = rows.shape
    out = np.zeros((h, w), bool)
    if axis == 1 and w > 2 * reach:
        out[:, reach : w - reach] = rows[:, 2 * reach :] == rows[:, : w - 2 * reach]
    if axis == 0 and h > 2 * reach:
        out[reach : h - reach] = cols[2 * reach :] == cols[: h - 2 * reach]
    return out


def normals_reference(
    xyz: np.ndarray, rows: np.ndarray, cols: np.ndarray, step: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(normals (H, W, 3) float32, has_normal (H, W) bool)`` as `point_normals`."""
    nan = np.float32(np.nan)
    left, right = _shift(xyz, 0, -step, nan), _shift(xyz, 0, step, nan)
    up, down = _shift(xyz, -step, 0, nan), _shift(xyz, step, 0, nan)
    has = _unbroken(rows, cols, step, 1) & _unbroken(rows, cols, step, 0)
    u, v = right - left, down - up
    n = np.stack(
        [
            v[..., 1] * u[..., 2] - v[..., 2] * u[..., 1],
            v[..., 2] * u[..., 0] - v[..., 0] * u[..., 2],
            v[..., 0] * u[..., 1] - v[..., 1] * u[..., 0],
        ],
        axis=-1,
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        norm = np.sqrt(n[..., 0] * n[..., 0] + n[..., 1] * n[..., 1] + n[..., 2] * n[..., 2])
        has &= norm > 0
        unit = n / norm[..., None]
    normals: np.ndarray = np.where(has[..., None], unit, np.float32(0))
    return normals, has


def crease_reference(
    xyz: np.ndarray,
    normals: np.ndarray,
    has_normal: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    reach: int,
    cos_max: np.float32,
) -> np.ndarray:
    """Return the (H, W) bool crease mask (`seed_mask` marks the pixels with a normal off it)."""
    crease = np.zeros(has_normal.shape, bool)
    for axis, (dr, dc) in ((1, (0, reach)), (0, (reach, 0))):
        na, nb = _shift(normals, -dr, -dc, 0), _shift(normals, dr, dc, 0)
        xa, xb = _shift(xyz, -dr, -dc, 0), _shift(xyz, dr, dc, 0)
        both = _shift(has_normal, -dr, -dc, False) & _shift(has_normal, dr, dc, False)
        cos = na[..., 0] * nb[..., 0] + na[..., 1] * nb[..., 1] + na[..., 2] * nb[..., 2]
        dn, dx = na - nb, xa - xb
        with np.errstate(invalid="ignore"):
            conv = dn[..., 0] * dx[..., 0] + dn[..., 1] * dx[..., 1] + dn[..., 2] * dx[..., 2]
            bent = (cos < cos_max) & (conv < 0)
        crease |= _unbroken(rows, cols, reach, axis) & both & bent
    return crease


def grow_reference(
    labels: np.ndarray, xyz: np.ndarray, ok: np.ndarray, lim2: np.float32, iterations: int
) -> np.ndarray:
    """Grow synchronously into unlabelled usable pixels, as `grow_regions`."""
    lab: np.ndarray = labels.copy()
    nan = np.float32(np.nan)
    offsets = ((0, -1), (-1, 0), (0, 1), (1, 0))  # left, up, right, down: first one wins
    near = [_sqdist(xyz, _shift(xyz, dr, dc, nan)) < lim2 for dr, dc in offsets]
    for _ in range(iterations):
        new = lab.copy()
        todo = (lab == 0) & ok
        for (dr, dc), close in zip(offsets, near, strict=True):
            other = _shift(lab, dr, dc, 0)
            take = todo & close & (other != 0)
            new[take] = other[take]
            todo &= ~take
        if np.array_equal(new, lab):
            break
        lab = new
    return lab


def finish_reference(labels: np.ndarray, min_size: int) -> np.ndarray:
    """Size filter and raster-order renumbering, as `finish_regions`."""
    flat = labels.ravel()
    ids, first, inverse, counts = np.unique(
        flat, return_index=True, return_inverse=True, return_counts=True
    )
    keep = (ids != 0) & (counts >= min_size)
    number = np.zeros(ids.size, dtype=np.int32)
    order = np.argsort(first[keep], kind="stable")
    number[np.flatnonzero(keep)[order]] = np.arange(1, keep.sum() + 1, dtype=np.int32)
    renumbered: np.ndarray = number[inverse.ravel()].reshape(labels.shape)
    return renumbered


def segment_convex_reference(
    xyz: np.ndarray,
    ok: np.ndarray,
    *,
    max_gap: float,
    normal_step: int,
    crease_reach: int,
    crease_angle: float,
    crease_gap: float,
    min_seed: int,
    grow_iterations: int,
    min_size: int,
    min_bridges: int = 0,
    bridge_angle: float = 10.0,
    bridge_gap: float = 0.01,
    crease_width: int = 0,
    merge_share: float = 0.0,
    container_depth: float = 0.0,
    container_width: float = 1.25,
    container_share: float = 0.9,
    container_rim: float = 0.01,
    container_above: float = 0.0,
    container_min_step: float = 0.0,
    container_bend: float = 0.0,
    part_share: float = 0.0,
    part_lift: float = 0.02,
    part_rise: float = 0.005,
    plane: np.ndarray | None = None,
) -> np.ndarray:
    """(H, W) int32 regions of checked inputs, as `segment_convex` gives them.

    ``plane`` (4,) float32: the support's normal and offset (`segment_convex`'s ``support``).
    """
    pts = np.asarray(xyz, dtype=np.float32)
    gap2 = np.float32(max_gap) * np.float32(max_gap)
    link = np.float32(crease_gap)
    rows, cols = gap_prefix_reference(pts, ok, link * link)
    normals, has = normals_reference(pts, rows, cols, normal_step)
    cos_max = np.float32(np.cos(np.radians(crease_angle)))
    crease = crease_reference(pts, normals, has, rows, cols, crease_reach, cos_max)
    seeds_ok = widen_creases_reference(ok & has & ~crease, has, crease_width)
    seeds = segment_points_reference(pts, seeds_ok, max_gap, min_size=1)
    counts = np.bincount(seeds.ravel())
    seeds[counts[seeds] < min_seed] = 0
    grown = grow_reference(seeds, pts, ok, gap2, grow_iterations)
    left = segment_points_reference(pts, ok & (grown == 0), max_gap, min_size=1)
    grown = np.where(left > 0, left + seeds.max(initial=0), grown)  # renumbered next
    stage = (crease_reach, max_gap, crease_angle, merge_share)
    grown = join_convex_neighbours(
        grown.astype(np.int32), pts, normals, has, (rows, cols), stage, reference=True
    )
    finished = finish_reference(grown, min_size)
    bridged = join_occluded(
        finished, pts, normals, has, crease_reach, min_bridges, reference=True,
        angle=bridge_angle, in_front=bridge_gap,
    )  # fmt: skip
    containers = (
        container_depth, container_width, container_share, container_rim, container_above,
        container_min_step, container_bend,
    )  # fmt: skip
    joined = join_containers(bridged, pts, max_gap, containers, plane, reference=True)
    parts = (part_share, part_lift, part_rise)
    return join_parts(joined, pts, max_gap, parts, plane, reference=True)
