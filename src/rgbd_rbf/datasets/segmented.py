"""mOSD objects from segmented regions instead of ground-truth masks.

By default the benchmark's mOSD objects are the points of each ground-truth label mask, so
segmentation does not enter recognition. With ``regions="segmented"``
(:func:`~rgbd_rbf.datasets.layout_rows`, ``rgbd-rbf manifest --regions segmented``) each frame
is segmented by :func:`rgbd_rbf.segment` (default mode, default parameters) and every region
becomes one object:

- a region whose IoU with a ground-truth object reaches :data:`MATCH_IOU` (0.5) *is* that
  object: the class the dataset gives it (box, cylinder) and the ground-truth row's object id
  ``<file>#<k>``;
- a region matching no object is a *background region*, labelled :data:`BACKGROUND_LABEL`: a
  class no model is trained on, which an honest system must answer with the empty set. Its
  split is the frame's when that is ``test``, else none (so ``train`` never learns it);
- a ground-truth object that no region matches is *missed*: it has no points, no signature and
  no manifest row; :func:`~rgbd_rbf.datasets.missed_objects` returns their ground-truth rows, so
  that a benchmark counts them as an error of every method.

IoU is counted on the pixels of the organized grid as in `rgbd_rbf.evaluation.segmentation`
and the clutter benchmark: object *k* is the pixels whose label is in ``10k … 10k + 9``
(*k* ≥ 2; 0–9 are no point and the table); pixels of no object inside a region count against
its IoU. At IoU ≥ 0.5 a region matches at most one object and an object at most one region
(each holds at least half of their union); the one tie this allows (an object cut into two
exact halves, or a region made of two objects of exactly half its size each) goes to the lower
region, then the lower object.

A region's manifest cell is ``segment:<region>,<pixels>``; a reader that finds another size
there (the segmentation changed since the manifest was written) refuses the row, and the
signature cache keys these rows by the frame's whole segmentation, so no stale signature is
ever served.
"""

from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from rgbd_rbf.errors import InputError

from .manifest import ManifestRow
from .region_cells import SegmentRegion

__all__ = [
    "BACKGROUND_LABEL",
    "MATCH_IOU",
    "REGION_SOURCES",
    "RegionMatch",
    "frame_segmentation",
    "match_frame",
    "match_regions",
    "segmented_frame_rows",
]

REGION_SOURCES = ("ground-truth", "segmented")
"""Where a layout's mOSD objects come from (``regions=`` of ``layout_rows``)."""

MATCH_IOU = 0.5
"""IoU at which a segmented region is the ground-truth object it overlaps."""

BACKGROUND_LABEL = "background"
"""Label of a segmented region that matches no ground-truth object (an unknown)."""


@dataclass(frozen=True, eq=False)
class RegionMatch:
    """How the regions of one segmented frame meet its ground-truth objects.

    Attributes
    ----------
    regions : (R,) int64
        The region labels present (≥ 1), ascending.
    region_pixels : (R,) int64
        Pixels per region.
    matched : (R,) int64
        The ground-truth object each region is (0 = background region).
    iou : (R,) float64
        IoU of each region with its object (for a background region: its best IoU with any).
    objects : (T,) int64
        The ground-truth objects (≥ 1), ascending.
    missed : (M,) int64
        The objects no region matches.

    Examples
    --------
    >>> m = match_regions(np.array([[1, 1, 2, 0]]), np.array([[5, 5, 0, 7]]))
    >>> m.matched.tolist(), m.missed.tolist(), m.n_background
    ([5, 0], [7], 1)
    """

    regions: np.ndarray
    region_pixels: np.ndarray
    matched: np.ndarray
    iou: np.ndarray
    objects: np.ndarray
    missed: np.ndarray

    @property
    def n_background(self) -> int:
        """Regions that match no object."""
        return int(np.sum(self.matched == 0))


def match_regions(
    labels: ArrayLike, truth: ArrayLike, *, min_iou: float = MATCH_IOU
) -> RegionMatch:
    """Match segmented regions with ground-truth objects by IoU (see the module docstring).

    Parameters
    ----------
    labels : (H, W) int
        Regions, 0 = none (``rgbd_rbf.segment(frame).labels``).
    truth : (H, W) int
        Ground-truth objects ≥ 1, 0 = no object.
    min_iou : float, default 0.5
        IoU from which a region is the object; must be ≥ 0.5 so that matches are one-to-one.

    Returns
    -------
    RegionMatch

    Raises
    ------
    InputError
        Arrays that are not (H, W) integers of one shape, negative values, or ``min_iou``
        outside [0.5, 1].

    Examples
    --------
    >>> truth = np.array([[2, 2, 2, 3, 3, 3]])
    >>> merged = np.array([[1, 1, 1, 1, 1, 1]])  # one region over both objects
    >>> m = match_regions(merged, truth)
    >>> m.matched.tolist(), m.iou.tolist(), m.missed.tolist()
    ([2], [0.5], [3])
    """
    pred, true = _check_pair(labels, truth)
    if not 0.5 <= min_iou <= 1.0:
        raise InputError(f"min_iou must be in [0.5, 1] (one-to-one matches); got {min_iou}")
    regions, pred_idx = np.unique(pred, return_inverse=True)
    objects, true_idx = np.unique(true, return_inverse=True)
    table = np.bincount(
        pred_idx * objects.size + true_idx, minlength=regions.size * objects.size
    ).reshape(regions.size, objects.size)
    keep_r, keep_o = regions > 0, objects > 0
    inter = table[np.ix_(keep_r, keep_o)].astype(np.float64)
    region_pixels = table[keep_r].sum(axis=1)
    object_pixels = table[:, keep_o].sum(axis=0)
    union = region_pixels[:, None] + object_pixels[None, :] - inter
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    ids = objects[keep_o]
    column = np.full(iou.shape[0], -1)  # each region's object column, -1 = background
    taken = np.zeros(iou.shape[1], dtype=bool)
    # Greedy by IoU (descending), ties to the lower region then object: one-to-one.
    r_idx, o_idx = np.nonzero(iou >= min_iou)
    for k in np.lexsort((o_idx, r_idx, -iou[r_idx, o_idx])):
        r, o = int(r_idx[k]), int(o_idx[k])
        if column[r] < 0 and not taken[o]:
            column[r], taken[o] = o, True
    best = iou.max(axis=1) if iou.shape[1] else np.zeros(iou.shape[0])
    rows = np.arange(iou.shape[0])
    matched_iou = iou[rows, np.maximum(column, 0)] if iou.shape[1] else best
    matched = np.where(column >= 0, ids[np.maximum(column, 0)] if ids.size else 0, 0)
    return RegionMatch(
        regions=regions[keep_r].astype(np.int64),
        region_pixels=region_pixels.astype(np.int64),
        matched=matched.astype(np.int64),
        iou=np.where(column >= 0, matched_iou, best),
        objects=ids.astype(np.int64),
        missed=ids[~taken].astype(np.int64),
    )


def _check_pair(labels: ArrayLike, truth: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    pred, true = np.asarray(labels), np.asarray(truth)
    for name, arr in (("labels", pred), ("truth", true)):
        if arr.ndim != 2 or not np.issubdtype(arr.dtype, np.integer):
            raise InputError(f"{name} must be a (H, W) integer array; got {arr.dtype} {arr.shape}")
        if arr.size and arr.min() < 0:
            raise InputError(f"{name} must be >= 0 (0 = none); got minimum {arr.min()}")
    if pred.shape != true.shape:
        raise InputError(f"labels {pred.shape} and truth {true.shape} must have the same shape")
    return pred.ravel().astype(np.int64), true.ravel().astype(np.int64)


def _stamp(path: Path) -> tuple[int, int]:
    stat = path.stat()
    return (stat.st_mtime_ns, stat.st_size)


def frame_segmentation(path: Path) -> np.ndarray:
    """Segment an organized PCD frame as ``rgbd_rbf.segment`` does by default.

    Parameters
    ----------
    path : Path
        An organized PCD (e.g. an mOSD frame).

    Returns
    -------
    (H, W) int32
        Region labels, 0 = no region (a read-only array, shared by later calls on the same,
        unchanged file).

    Raises
    ------
    InputError
        The cloud is not organized.
    FileFormatError
        The file cannot be read.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud, write_pcd
    >>> import tempfile
    >>> v, u = np.mgrid[0:40, 0:40]
    >>> z = np.where((abs(u - 20) < 10) & (abs(v - 20) < 10), 1.0, 2.0)  # a patch, a wall
    >>> xyz = np.stack([(u - 20) * z / 500, (v - 20) * z / 500, z], -1).astype(np.float32)
    >>> label = np.where(z < 2, 20, 0).astype(np.uint32)  # the patch is object 2
    >>> path = Path(tempfile.mkdtemp()) / "one.pcd"
    >>> _ = write_pcd(path, PointCloud(xyz=xyz, fields={"label": label}))
    >>> labels = frame_segmentation(path)  # the wall is removed as the dominant plane
    >>> labels.shape, np.unique(labels).tolist(), int(np.sum(labels == 1))
    ((40, 40), [0, 1], 361)
    """
    return _segmentation_memo(Path(path), _stamp(Path(path)))


@functools.lru_cache(maxsize=2)  # one frame's rows are read one after the other
def _segmentation_memo(path: Path, _stamp: tuple[int, int]) -> np.ndarray:
    from rgbd_rbf.io import read_pcd
    from rgbd_rbf.recognition.pipeline import (
        segment,  # here: the pipeline loads the compiled kernels
    )

    cloud = read_pcd(path)
    if not cloud.is_organized:
        raise InputError(f"{path.name}: segmented regions need an organized cloud")
    labels = np.asarray(segment(cloud).labels, dtype=np.int32)
    labels.setflags(write=False)
    return labels


def segmentation_digest(path: Path) -> str:
    """SHA-256 of a frame's default segmentation (the signature cache's key for its regions)."""
    return hashlib.sha256(frame_segmentation(path).tobytes()).hexdigest()


def frame_truth(path: Path) -> np.ndarray:
    """``(H, W)`` int64: the ground-truth object of every pixel of an mOSD frame (0 = none)."""
    from rgbd_rbf.io import read_pcd

    cloud = read_pcd(path)
    if "label" not in cloud.fields or not cloud.is_organized:
        raise InputError(f"{path.name}: ground truth needs an organized cloud with 'label'")
    label = np.asarray(cloud.fields["label"]).astype(np.int64).reshape(cloud.xyz.shape[:2])
    return np.where(label >= 20, label // 10, 0)


def match_frame(path: Path) -> RegionMatch:
    """Segment an mOSD frame by default and match its regions with its ground truth.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud, write_pcd
    >>> import tempfile
    >>> v, u = np.mgrid[0:40, 0:40]
    >>> z = np.where((abs(u - 20) < 10) & (abs(v - 20) < 10), 1.0, 2.0)  # a patch, a wall
    >>> xyz = np.stack([(u - 20) * z / 500, (v - 20) * z / 500, z], -1).astype(np.float32)
    >>> label = np.where(z < 2, 20, 0).astype(np.uint32)  # the patch is object 2
    >>> path = Path(tempfile.mkdtemp()) / "one.pcd"
    >>> _ = write_pcd(path, PointCloud(xyz=xyz, fields={"label": label}))
    >>> m = match_frame(path)
    >>> m.matched.tolist(), m.iou.tolist(), m.missed.tolist()
    ([2], [1.0], [])
    """
    return _match_memo(Path(path), _stamp(Path(path)))


@functools.lru_cache(maxsize=256)  # small; the layout and missed_objects both read it
def _match_memo(path: Path, _stamp: tuple[int, int]) -> RegionMatch:
    return match_regions(frame_segmentation(path), frame_truth(path))


def segmented_frame_rows(path: Path, label: str, split: str) -> list[ManifestRow]:
    """Manifest rows of one mOSD frame's segmented regions (see the module docstring).

    Parameters
    ----------
    path : Path
        The labelled organized PCD frame.
    label : str
        The class the dataset gives every object of the frame (mOSD scenes are of one kind).
    split : str
        The frame's split; background regions keep it only when it is ``test``.

    Returns
    -------
    list of ManifestRow
        One per region, in region order: matched regions as ``label`` with the ground-truth
        object id ``<file>#<k>``, the others as :data:`BACKGROUND_LABEL` with object id
        ``<file>#r<region>``; ``region`` = ``segment:<region>,<pixels>``.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud, write_pcd
    >>> import tempfile
    >>> v, u = np.mgrid[0:40, 0:40]
    >>> z = np.where((abs(u - 20) < 10) & (abs(v - 20) < 10), 1.0, 2.0)  # a patch, a wall
    >>> xyz = np.stack([(u - 20) * z / 500, (v - 20) * z / 500, z], -1).astype(np.float32)
    >>> label = np.where(z < 2, 20, 0).astype(np.uint32)  # the patch is object 2
    >>> path = Path(tempfile.mkdtemp()) / "one.pcd"
    >>> _ = write_pcd(path, PointCloud(xyz=xyz, fields={"label": label}))
    >>> [(r.label, r.object, r.region) for r in segmented_frame_rows(path, "box", "train")]
    [('box', 'one.pcd#2', 'segment:1,361')]
    """
    match = match_frame(path)
    rows = []
    for region, pixels, obj in zip(match.regions, match.region_pixels, match.matched, strict=True):
        cell = str(SegmentRegion(int(region), int(pixels)))
        if obj:
            rows.append(
                ManifestRow(
                    path, label, object=f"{path.name}#{obj}", view=path.stem, split=split,
                    region=cell,
                )
            )  # fmt: skip
        else:
            rows.append(
                ManifestRow(
                    path, BACKGROUND_LABEL, object=f"{path.name}#r{region}", view=path.stem,
                    split=split if split == "test" else "", region=cell,
                )
            )  # fmt: skip
    return rows
