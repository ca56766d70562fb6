"""Segmentation quality against per-pixel ground truth (arrays only).

Definitions (all on pixels of the organized grid):

- A *true object* is a positive ground-truth label; truth 0 is "no object" (table, background,
  no point). Truth-0 pixels inside a predicted region still count against its IoU, so a region
  that swallows part of the table scores lower.
- ``IoU(object, region) = |O ∩ R| / |O ∪ R|``; each object's *best IoU* is its maximum over
  all regions (0 when no region touches it). An object is *matched* at a threshold when its
  best IoU reaches it.
- *Over-segmented* object: at least two regions each cover ≥ ``part_fraction`` (default 10 %)
  of the object's pixels.
- *Under-segmented* region: it covers ≥ ``part_fraction`` of the pixels of each of at least
  two true objects. The objects involved are counted too.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError

__all__ = [
    "PlaneAgreement",
    "SegmentationQuality",
    "plane_agreement",
    "segmentation_quality",
    "summarize_quality",
]


@dataclass(frozen=True)
class SegmentationQuality:
    """Segmentation quality of one frame (see the module docstring for the definitions).

    Attributes
    ----------
    object_ids : (T,) int64
        The true object labels, ascending.
    object_sizes : (T,) int64
        Pixels per true object.
    best_iou : (T,) float64
        Best IoU of each object with any region.
    best_region : (T,) int64
        The predicted label reaching it (0 when none touches the object).
    n_parts : (T,) int64
        Regions covering ≥ ``part_fraction`` of the object.
    n_regions : int
        Predicted regions (labels ≥ 1 present).
    under_segmented_regions : int
        Regions covering ≥ ``part_fraction`` of two or more objects.
    under_segmented_objects : int
        Objects that are part of such a region.

    Examples
    --------
    >>> q = segmentation_quality(np.array([[1, 2, 2, 0]]), np.array([[1, 1, 1, 0]]))
    >>> q.object_ids.tolist(), q.n_parts.tolist(), q.over_segmented, q.n_regions
    ([1], [2], 1, 2)
    """

    object_ids: np.ndarray
    object_sizes: np.ndarray
    best_iou: np.ndarray
    best_region: np.ndarray
    n_parts: np.ndarray
    n_regions: int
    under_segmented_regions: int
    under_segmented_objects: int

    @property
    def n_objects(self) -> int:
        """Number of true objects."""
        return int(self.object_ids.size)

    def matched(self, threshold: float) -> int:
        """Objects whose best IoU is ≥ ``threshold``.

        Examples
        --------
        >>> q = segmentation_quality(np.array([[1, 2, 2, 0]]), np.array([[1, 1, 2, 2]]))
        >>> q.best_iou.tolist(), q.matched(0.3), q.matched(0.5)
        ([0.5, 0.3333333333333333], 2, 1)
        """
        return int(np.sum(self.best_iou >= threshold))

    @property
    def over_segmented(self) -> int:
        """Objects split into two or more substantial regions."""
        return int(np.sum(self.n_parts >= 2))


def segmentation_quality(
    labels: ArrayLike, truth: ArrayLike, *, part_fraction: float = 0.1
) -> SegmentationQuality:
    """Compare predicted regions with ground-truth objects on one frame.

    Parameters
    ----------
    labels : (H, W) int
        Predicted regions, 0 = none (e.g. from `rgbd_rbf.segmentation.segment_frame`).
    truth : (H, W) int
        True objects ≥ 1, 0 = no object.
    part_fraction : float, default 0.1
        Share of an object's pixels that makes a region a substantial part of it.

    Returns
    -------
    SegmentationQuality

    Examples
    --------
    >>> truth = np.array([[1, 1, 2, 2, 0]])
    >>> pred = np.array([[1, 1, 1, 1, 0]])  # one region over both objects
    >>> q = segmentation_quality(pred, truth)
    >>> q.best_iou.tolist(), q.matched(0.5), q.under_segmented_regions
    ([0.5, 0.5], 2, 1)
    """
    pred, true = _check_pair(labels, truth)
    if not 0 < part_fraction <= 1:
        raise InputError(f"part_fraction must be in (0, 1]; got {part_fraction}")
    object_ids, true_idx = np.unique(true, return_inverse=True)
    has_background = object_ids.size > 0 and object_ids[0] == 0
    if not has_background:  # keep column 0 for "no object"
        object_ids, true_idx = np.r_[0, object_ids], true_idx + 1
    region_ids, pred_idx = np.unique(pred, return_inverse=True)
    if region_ids.size == 0 or region_ids[0] != 0:
        region_ids, pred_idx = np.r_[0, region_ids], pred_idx + 1
    n_t, n_r = object_ids.size, region_ids.size
    table = np.bincount(pred_idx * n_t + true_idx, minlength=n_r * n_t).reshape(n_r, n_t)
    return _from_contingency(table, object_ids, region_ids, part_fraction)


def _check_pair(labels: ArrayLike, truth: ArrayLike) -> tuple[NDArray[Any], NDArray[Any]]:
    pred, true = np.asarray(labels), np.asarray(truth)
    for name, arr in (("labels", pred), ("truth", true)):
        if arr.ndim != 2 or not np.issubdtype(arr.dtype, np.integer):
            raise InputError(f"{name} must be a (H, W) integer array; got {arr.dtype} {arr.shape}")
        if arr.size and arr.min() < 0:
            raise InputError(f"{name} must be ≥ 0 (0 = none); got minimum {arr.min()}")
    if pred.shape != true.shape:
        raise InputError(f"labels {pred.shape} and truth {true.shape} must have the same shape")
    return pred.ravel().astype(np.int64), true.ravel().astype(np.int64)


def _from_contingency(
    table: NDArray[Any], object_ids: NDArray[Any], region_ids: NDArray[Any], part_fraction: float
) -> SegmentationQuality:
    """Row = region (row 0: none), column = object (column 0: no object)."""
    inter = table[1:, 1:].astype(np.float64)  # regions × objects
    obj_size = table[:, 1:].sum(axis=0)
    reg_size = table[1:, :].sum(axis=1)
    union = obj_size[None, :] + reg_size[:, None] - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    best = iou.argmax(axis=0) if iou.shape[0] else np.zeros(obj_size.size, np.int64)
    best_iou = iou.max(axis=0) if iou.shape[0] else np.zeros(obj_size.size)
    best_region = np.where(best_iou > 0, region_ids[1:][best] if iou.shape[0] else 0, 0)
    parts = inter >= part_fraction * np.maximum(obj_size, 1)[None, :]
    parts &= inter > 0
    merged = parts.sum(axis=1) >= 2
    return SegmentationQuality(
        object_ids=object_ids[1:].astype(np.int64),
        object_sizes=obj_size.astype(np.int64),
        best_iou=best_iou,
        best_region=best_region.astype(np.int64),
        n_parts=parts.sum(axis=0).astype(np.int64),
        n_regions=int(region_ids.size - 1),
        under_segmented_regions=int(merged.sum()),
        under_segmented_objects=int(parts[merged].any(axis=0).sum()),
    )


def summarize_quality(qualities: Iterable[SegmentationQuality]) -> dict[str, float]:
    """Pool per-frame results into overall figures.

    Returns
    -------
    dict
        ``frames``, ``objects``, ``matched_50``, ``matched_80`` (counts), ``rate_50``,
        ``rate_80`` (fractions of objects), ``mean_best_iou``, ``over_segmented`` (objects),
        ``under_segmented_regions``, ``under_segmented_objects``.

    Examples
    --------
    >>> q = segmentation_quality(np.array([[1, 1, 0]]), np.array([[1, 1, 0]]))
    >>> summarize_quality([q, q])["rate_80"]
    1.0
    """
    qs = list(qualities)
    ious = np.concatenate([q.best_iou for q in qs]) if qs else np.zeros(0)
    n = int(ious.size)
    return {
        "frames": len(qs),
        "objects": n,
        "matched_50": int(np.sum(ious >= 0.5)),
        "matched_80": int(np.sum(ious >= 0.8)),
        "rate_50": float(np.mean(ious >= 0.5)) if n else 0.0,
        "rate_80": float(np.mean(ious >= 0.8)) if n else 0.0,
        "mean_best_iou": float(ious.mean()) if n else 0.0,
        "over_segmented": sum(q.over_segmented for q in qs),
        "under_segmented_regions": sum(q.under_segmented_regions for q in qs),
        "under_segmented_objects": sum(q.under_segmented_objects for q in qs),
    }


@dataclass(frozen=True)
class PlaneAgreement:
    """How well a removed-plane mask matches the true support pixels.

    Attributes
    ----------
    precision : float
        Removed pixels that are truly support.
    recall : float
        Support pixels that were removed.
    object_pixels_removed : float
        Share of true object pixels wrongly removed with the plane.

    Examples
    --------
    >>> support = np.array([[True, True, False, False]])
    >>> a = plane_agreement(support, support, ~support)
    >>> a.precision, a.recall, a.object_pixels_removed
    (1.0, 1.0, 0.0)
    """

    precision: float
    recall: float
    object_pixels_removed: float


def plane_agreement(removed: ArrayLike, support: ArrayLike, objects: ArrayLike) -> PlaneAgreement:
    """Agreement of a plane-removal mask with ground-truth support and object pixels.

    Parameters
    ----------
    removed : (H, W) bool
        Pixels removed as plane (finite and not kept).
    support : (H, W) bool
        True support (table/floor) pixels.
    objects : (H, W) bool
        True object pixels.

    Returns
    -------
    PlaneAgreement

    Examples
    --------
    >>> removed = np.array([True, True, False, False])
    >>> plane_agreement(removed, np.array([True, False, False, False]),
    ...                 np.array([False, True, True, False]))
    PlaneAgreement(precision=0.5, recall=1.0, object_pixels_removed=0.5)
    """
    rem, sup, obj = (np.asarray(a, dtype=bool) for a in (removed, support, objects))
    if not rem.shape == sup.shape == obj.shape:
        raise InputError(
            f"removed {rem.shape}, support {sup.shape} and objects {obj.shape} must match"
        )
    return PlaneAgreement(
        precision=float((rem & sup).sum() / max(rem.sum(), 1)),
        recall=float((rem & sup).sum() / max(sup.sum(), 1)),
        object_pixels_removed=float((rem & obj).sum() / max(obj.sum(), 1)),
    )
