"""Public segmentation of an organized cloud into depth-gap regions (paper §III).

"Those points connected to each other without a gap make a region which is possibly an
object": neighbouring pixels on the organized grid belong to one region when both are valid
and their 3-D distance (or depth difference) is below ``max_gap``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation import _components

__all__ = [
    "RegionStats",
    "region_indices",
    "region_order",
    "region_order_into",
    "region_stats",
    "segment_points",
]


def segment_points(
    xyz: ArrayLike,
    *,
    max_gap: float,
    connectivity: int = 4,
    min_size: int = 1,
    max_size: int | None = None,
    mode: str = "euclidean",
    valid: ArrayLike | None = None,
) -> NDArray[np.int32]:
    """Label the depth-gap regions of an organized cloud.

    Pixel-identical to PCL's ``OrganizedConnectedComponentSegmentation`` with
    ``EuclideanClusterComparator`` (labels shifted by one, 0 = none): two neighbours are joined
    when both are valid and ``sqrtf(dx² + dy² + dz²) < max_gap``, computed in float32. Two
    documented differences: pixels excluded by ``valid`` get label 0 (PCL's comparator would
    leave each one a singleton region), and regions outside the size limits are dropped here
    rather than by a later filter. No plane removal happens here; pass ``valid`` (e.g. from
    `remove_support_plane`) to exclude plane pixels.

    Parameters
    ----------
    xyz : (H, W, 3) float, metres
        Organized points; NaN in any coordinate = no point. Distances are computed in float32.
    max_gap : float
        Largest gap, metres, still joining two neighbours (strictly less than joins).
    connectivity : {4, 8}, default 4
        Neighbourhood on the grid.
    min_size, max_size : int, default 1 and None
        Regions with fewer than ``min_size`` or more than ``max_size`` pixels get label 0.
    mode : {"euclidean", "depth"}, default "euclidean"
        Joined by 3-D distance, or by ``|Δz|`` only.
    valid : (H, W) bool, optional
        Pixels allowed in regions (combined with finiteness).

    Returns
    -------
    labels : (H, W) int32
        0 = no region; the kept regions are numbered 1..R consecutively, in raster order of
        each region's first pixel.

    Examples
    --------
    >>> xyz = np.zeros((1, 4, 3), np.float32)
    >>> xyz[0, :, 2] = [1.0, 1.005, 1.5, np.nan]
    >>> segment_points(xyz, max_gap=0.01)
    array([[1, 1, 2, 0]], dtype=int32)
    """
    points, mask = _check_cloud(xyz, valid)
    gap, depth_only, eight, lo, hi = _check_options(max_gap, connectivity, min_size, max_size, mode)
    labels = np.empty(points.shape[:2], dtype=np.int32)
    parent = np.empty(labels.size + 1, dtype=np.int32)
    use_mask = mask is not None
    mask_arr = mask if mask is not None else np.ones((1, 1), dtype=np.bool_)
    _components.label_components(
        points, mask_arr, use_mask, gap, depth_only, eight, lo, hi, labels, parent
    )
    return labels


def _check_cloud(
    xyz: ArrayLike, valid: ArrayLike | None
) -> tuple[NDArray[np.float32], NDArray[np.bool_] | None]:
    points = np.asarray(xyz)
    if points.ndim != 3 or points.shape[2] != 3 or not np.issubdtype(points.dtype, np.number):
        raise InputError(
            f"xyz must be an organized (H, W, 3) cloud of metres; got shape {points.shape}. "
            "Unorganized (N, 3) clouds have no grid neighbours to segment on"
        )
    points = np.ascontiguousarray(points, dtype=np.float32)
    if valid is None:
        return points, None
    mask = np.asarray(valid)
    if mask.shape != points.shape[:2] or mask.dtype != np.bool_:
        raise InputError(
            f"valid must be a bool mask of shape {points.shape[:2]}; "
            f"got shape {mask.shape} dtype {mask.dtype}"
        )
    return points, np.ascontiguousarray(mask)


def _check_options(
    max_gap: float, connectivity: int, min_size: int, max_size: int | None, mode: str
) -> tuple[np.float32, bool, bool, int, int]:
    if not np.isfinite(max_gap) or max_gap <= 0:
        raise InputError(f"max_gap must be a positive distance in metres; got {max_gap!r}")
    if connectivity not in (4, 8):
        raise InputError(f"connectivity must be 4 or 8; got {connectivity!r}")
    if mode not in ("euclidean", "depth"):
        raise InputError(f"mode must be 'euclidean' or 'depth'; got {mode!r}")
    if int(min_size) != min_size or min_size < 1:
        raise InputError(f"min_size must be an integer ≥ 1; got {min_size!r}")
    if max_size is not None and (int(max_size) != max_size or max_size < min_size):
        raise InputError(f"max_size must be None or an integer ≥ min_size; got {max_size!r}")
    hi = -1 if max_size is None else int(max_size)
    return np.float32(max_gap), mode == "depth", connectivity == 8, int(min_size), hi


def region_indices(labels: ArrayLike) -> list[NDArray[np.int64]]:
    """Flat pixel indices of each region 1..R, in one counting sort over the image.

    Parameters
    ----------
    labels : (H, W) int
        From `segment_points`; 0 = no region, regions 1..R.

    Returns
    -------
    list of R int64 arrays
        Entry ``k`` holds the ascending flat indices (``row * W + col``) of region ``k + 1``;
        use ``np.unravel_index`` or ``xyz.reshape(-1, 3)[idx]``.

    Examples
    --------
    >>> region_indices(np.array([[1, 0], [2, 1]]))
    [array([0, 3]), array([2])]
    """
    order, starts = region_order(labels)
    return [order[starts[k] : starts[k + 1]] for k in range(len(starts) - 1)]


def region_order(labels: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Flat pixel indices of every region, sorted by region in one counting sort (O(H·W)).

    The array form of `region_indices`, for code that reads the regions' pixels in one pass.

    Parameters
    ----------
    labels : (H, W) int
        From `segment_points`; 0 = no region, regions 1..R.

    Returns
    -------
    order : (M,) int64
        The M labelled pixels' flat indices (``row * W + col``), region by region, ascending
        within a region.
    starts : (R + 1,) int64
        Region ``k`` (1-based) is ``order[starts[k - 1] : starts[k]]``; ``starts[R] == M``.

    Examples
    --------
    >>> order, starts = region_order(np.array([[1, 0], [2, 1]]))
    >>> order.tolist(), starts.tolist()
    ([0, 3, 2], [0, 2, 3])
    """
    flat = _check_labels(labels)
    return _components.region_order(flat, int(flat.max(initial=0)))


def region_order_into(
    flat_labels: NDArray[np.int32], n_regions: int, order: NDArray[np.int64]
) -> NDArray[np.int64]:
    """`region_order` of trusted labels into a kept buffer: a stream's per-frame sort.

    No check and no copy (the caller's labels come from a segmentation, 0..R): the regions'
    pixels are counting-sorted straight into ``order``, so the cost per frame does not grow
    with a frame-sized allocation.

    Parameters
    ----------
    flat_labels : (H·W,) int32, C-contiguous
        Raveled labels, 0 = no region, regions 1..``n_regions``.
    n_regions : int
        R, the largest label.
    order : (≥ H·W,) int64
        Written: ``order[:M]`` are the M labelled pixels' flat indices, region by region.

    Returns
    -------
    starts : (R + 1,) int64
        As in `region_order`.

    Examples
    --------
    >>> order = np.empty(4, np.int64)
    >>> starts = region_order_into(np.array([1, 0, 2, 1], np.int32), 2, order)
    >>> order[: starts[-1]].tolist(), starts.tolist()
    ([0, 3, 2], [0, 2, 3])
    """
    starts: NDArray[np.int64] = _components.region_order_into(flat_labels, n_regions, order)
    return starts


def _check_labels(labels: ArrayLike) -> NDArray[np.int64]:
    lab = np.asarray(labels)
    if lab.ndim != 2 or not np.issubdtype(lab.dtype, np.integer):
        raise InputError(f"labels must be a (H, W) integer array; got {lab.dtype} {lab.shape}")
    if lab.size and lab.min() < 0:
        raise InputError(f"labels must be ≥ 0 (0 = no region); got minimum {lab.min()}")
    return np.ascontiguousarray(lab.ravel(), dtype=np.int64)


@dataclass(frozen=True)
class RegionStats:
    """Per-region summary, row ``k`` for region ``k + 1``.

    Attributes
    ----------
    size : (R,) int64
        Pixels per region.
    centroid : (R, 3) float64, metres
        Mean point.
    bbox : (R, 4) int64
        ``(row_min, col_min, row_max, col_max)`` inclusive, on the grid.

    Examples
    --------
    >>> stats = region_stats(np.array([[1, 1, 0], [0, 2, 2]]), np.ones((2, 3, 3)))
    >>> stats.size.tolist(), stats.bbox.tolist()
    ([2, 2], [[0, 0, 0, 1], [1, 1, 1, 2]])
    """

    size: np.ndarray
    centroid: np.ndarray
    bbox: np.ndarray


def region_stats(labels: ArrayLike, xyz: ArrayLike) -> RegionStats:
    """Sizes, centroids and grid bounding boxes of all regions, vectorised (bincount).

    Parameters
    ----------
    labels : (H, W) int
        From `segment_points`.
    xyz : (H, W, 3) float, metres
        The cloud that was segmented.

    Returns
    -------
    RegionStats

    Examples
    --------
    >>> xyz = np.ones((1, 3, 3))
    >>> region_stats(np.array([[1, 1, 0]]), xyz).size
    array([2])
    """
    flat = _check_labels(labels)
    pts = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)
    if pts.shape[0] != flat.size:
        raise InputError(f"xyz has {pts.shape[0]} points but labels has {flat.size} pixels")
    n = int(flat.max(initial=0))
    sel = flat > 0
    lab = flat[sel] - 1
    size = np.bincount(lab, minlength=n)
    sums = np.stack([np.bincount(lab, pts[sel, i], minlength=n) for i in range(3)], axis=1)
    centroid = sums / np.maximum(size, 1)[:, None]
    rows, cols = np.divmod(np.flatnonzero(sel), np.asarray(labels).shape[1])
    bbox = np.zeros((n, 4), dtype=np.int64)
    bbox[:, :2] = np.iinfo(np.int64).max
    np.minimum.at(bbox[:, 0], lab, rows)
    np.minimum.at(bbox[:, 1], lab, cols)
    np.maximum.at(bbox[:, 2], lab, rows)
    np.maximum.at(bbox[:, 3], lab, cols)
    return RegionStats(size.astype(np.int64), centroid, bbox)
