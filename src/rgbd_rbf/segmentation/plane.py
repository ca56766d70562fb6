"""Support-plane removal and the whole-frame segmentation defaults.

The floor or table joins every object standing on it into one depth-gap region, so its
points are excluded before `segment_points` (paper §III, "separates objects from each other
and from the background").
"""

from __future__ import annotations

from dataclasses import dataclass
from time import perf_counter

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError, NoPlaneFoundError
from rgbd_rbf.geometry import (
    PlaneFit,
    _check_points,
    _check_ransac_params,
    plane_masks,
    ransac_plane_params,
    refined_plane_params,
)
from rgbd_rbf.segmentation.components import label_components, label_components_ordered
from rgbd_rbf.segmentation.regions import _check_cloud, _check_options

__all__ = ["FrameBuffers", "FrameSegmentation", "remove_support_plane", "segment_frame"]


def remove_support_plane(
    xyz: ArrayLike,
    *,
    distance: float = 0.01,
    remove_below: bool = True,
    previous_plane: PlaneFit | None = None,
    require_plane: bool = False,
    n_iter: int = 100,
    max_samples: int = 4000,
    min_inlier_fraction: float = 0.1,
    random_state: int | np.random.Generator | None = 0,
) -> tuple[NDArray[np.bool_], PlaneFit | None]:
    """Find the dominant plane (RANSAC) and the pixels that remain once it is removed.

    Parameters
    ----------
    xyz : (H, W, 3) or (N, 3) float, metres, camera frame
        NaN = no point.
    distance : float, default 0.01
        Points within this distance of the plane are the plane, metres.
    remove_below : bool, default True
        Also remove points on the far side of the plane from the camera (under a table,
        below a floor): no object stands there.
    previous_plane : PlaneFit, optional
        Plane of the previous frame of a stream; reused when it still fits (`refine_plane`).
    require_plane : bool, default False
        Raise `NoPlaneFoundError` when there is no dominant plane, instead of returning None.
    n_iter, max_samples, min_inlier_fraction, random_state
        As in `rgbd_rbf.geometry.fit_plane_ransac`.

    Returns
    -------
    valid : bool ndarray, leading shape of ``xyz``
        Finite points not on (or below) the plane; pass it as ``valid`` to `segment_points`.
    plane : PlaneFit or None
        None when no dominant plane was found (then ``valid`` is every finite point).

    Raises
    ------
    NoPlaneFoundError
        Only with ``require_plane=True``.

    Examples
    --------
    >>> xyz = np.zeros((20, 20, 3), np.float32)
    >>> xyz[..., 0], xyz[..., 1] = np.meshgrid(np.linspace(-0.5, 0.5, 20), np.linspace(0, 1, 20))
    >>> xyz[..., 2] = 1.0  # a wall 1 m away ...
    >>> xyz[0, 0] = [0.0, 0.0, 0.8]  # ... and one point 0.2 m in front of it
    >>> valid, plane = remove_support_plane(xyz)
    >>> int(valid.sum()), np.round(plane.normal, 6) + 0.0
    (1, array([ 0.,  0., -1.]))
    """
    points = _check_points(xyz)
    _check_ransac_params(distance, n_iter, max_samples, min_inlier_fraction)
    keep = np.empty(points.shape[:-1], dtype=np.bool_)
    inliers = np.empty(points.shape[:-1], dtype=np.bool_)
    plane, _ = _remove_plane_into(
        points,
        keep,
        inliers,
        distance=distance,
        remove_below=remove_below,
        previous_plane=previous_plane,
        require_plane=require_plane,
        ransac=(n_iter, max_samples, min_inlier_fraction),
        rng=np.random.default_rng(random_state),
    )
    return keep, plane


def _remove_plane_into(
    points: NDArray[np.float32],
    keep: NDArray[np.bool_],
    inliers: NDArray[np.bool_],
    *,
    distance: float,
    remove_below: bool,
    previous_plane: PlaneFit | None,
    require_plane: bool,
    ransac: tuple[int, int, float],
    rng: np.random.Generator,
) -> tuple[PlaneFit | None, bool]:
    """`remove_support_plane` into caller's buffers: ``(plane or None, previous plane reused)``.

    The only full-frame work is one compiled pass (`plane_masks`) writing both masks; the fit
    itself runs on a subsample of at most ``max_samples`` points. ``plane.inliers`` is the
    ``inliers`` buffer itself.
    """
    n_iter, max_samples, min_fraction = ransac
    try:
        if previous_plane is not None:
            normal, offset, reused = refined_plane_params(
                points, previous_plane, distance, n_iter, max_samples, min_fraction, 0.8, rng
            )
        else:
            normal, offset = ransac_plane_params(
                points, distance, n_iter, max_samples, min_fraction, rng
            )
            reused = False
    except NoPlaneFoundError:
        if require_plane:
            raise
        _finite_into(points, keep, inliers)  # no plane: every finite point stays
        return None, False
    n_finite, n_in = plane_masks(points, normal, offset, distance, remove_below, inliers, keep)
    fraction = n_in / max(n_finite, 1)
    return PlaneFit(np.asarray(normal, np.float64), float(offset), inliers, fraction), reused


@dataclass(frozen=True)
class FrameSegmentation:
    """What `segment_frame` found.

    Attributes
    ----------
    labels : (H, W) int32
        0 = no region (no point, plane, or region outside the size limits); regions 1..R in
        raster order of their first pixel.
    plane : PlaneFit or None
        The support plane removed, or None (not asked, or none found).
    valid : (H, W) bool
        The pixels that were segmented (finite and off the plane).
    """

    labels: np.ndarray
    plane: PlaneFit | None
    valid: np.ndarray


def segment_frame(
    xyz: ArrayLike,
    *,
    max_gap: float = 0.01,
    remove_plane: bool = True,
    plane_distance: float = 0.01,
    min_size: int = 200,
    max_size: int | None = None,
    connectivity: int = 4,
    mode: str = "euclidean",
    previous_plane: PlaneFit | None = None,
    random_state: int | np.random.Generator | None = 0,
) -> FrameSegmentation:
    """Segment a whole organized frame into candidate objects with sensible defaults.

    Support-plane removal (`remove_support_plane`, points on or below the plane), then
    `segment_points` on what is left. The defaults were chosen on the 29 mOSD *learn* frames
    (Kinect-class, objects 0.5–1.5 m away; max_gap 0.005–0.02 m, plane distance
    0.0075–0.02 m tried): max_gap 0.01–0.015 m matched the most objects (63 of 76 at
    IoU ≥ 0.8); the figures on the *test* frames are in `tests/evaluation`.

    Parameters
    ----------
    xyz : (H, W, 3) float, metres, camera frame
        Organized cloud; NaN = no point.
    max_gap : float, default 0.01
        Largest 3-D gap between grid neighbours inside one region, metres.
    remove_plane : bool, default True
        Remove the dominant plane first; when no dominant plane exists, nothing is removed.
    plane_distance : float, default 0.01
        Half-width of the plane's inlier band, metres. On the mOSD learn frames 0.0075 m
        matched the same objects (mean best IoU 0.901 vs 0.893: fewer object-bottom pixels
        lost) but left more table remnants; 0.01 m keeps a margin for noisier depth at range.
    min_size : int, default 200
        Regions with fewer pixels are dropped (flying pixels, plane remnants, edges); the
        smallest mOSD object has 879 points.
    max_size : int, optional
        Regions with more pixels are dropped (walls).
    connectivity, mode
        As in `segment_points`.
    previous_plane : PlaneFit, optional
        The previous frame's plane on a stream, reused while it still fits.
    random_state : int, Generator or None, default 0
        Seed of the RANSAC.

    Returns
    -------
    FrameSegmentation

    Examples
    --------
    >>> xyz = np.zeros((40, 40, 3), np.float32)
    >>> xyz[..., 0], xyz[..., 1] = np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40))
    >>> xyz[..., 2] = 1.0  # a wall-like plane ...
    >>> xyz[5:20, 5:20, 2] = 0.8  # ... and a box in front of it
    >>> xyz[5:20, 5:20, :2] *= 0.8 / 1.0  # (same rays, closer)
    >>> result = segment_frame(xyz, max_gap=0.05, min_size=10)
    >>> int(result.labels.max()), int((result.labels == 1).sum())
    (1, 225)
    """
    points, _ = _check_cloud(xyz, None)
    buffers = FrameBuffers(points.shape[:2])
    _, plane, _ = buffers.segment(
        points,
        max_gap=max_gap,
        remove_plane=remove_plane,
        plane_distance=plane_distance,
        min_size=min_size,
        max_size=max_size,
        connectivity=connectivity,
        mode=mode,
        previous_plane=previous_plane,
        random_state=random_state,
    )
    return FrameSegmentation(buffers.labels, plane, buffers.valid)


def _finite_into(points: NDArray[np.float32], finite: np.ndarray, scratch: np.ndarray) -> None:
    """``finite`` ← points with three finite coordinates (``scratch`` is overwritten)."""
    # the plane 0·p + 1 = 0 is at infinity: every finite point is off it, on the camera side
    plane_masks(points, np.zeros(3), 1.0, 0.0, True, scratch, finite)


class FrameBuffers:
    """Preallocated per-pixel arrays for segmenting frames of one size, reused frame after frame.

    A stream makes one and calls `segment` on every frame: no allocation proportional to the
    pixels happens after construction. The arrays are overwritten by each call: copy what must
    outlive the next frame.

    Parameters
    ----------
    shape : (int, int)
        ``(H, W)`` of the frames.

    Attributes
    ----------
    labels : (H, W) int32
        The last frame's regions (as `segment_frame`).
    valid : (H, W) bool
        Pixels that were segmented (finite, off the plane).
    inliers : (H, W) bool
        The last plane's inlier pixels (``PlaneFit.inliers`` is this array).
    timings : dict of str to float
        Seconds of the last call's stages ``"plane"`` and ``"segmentation"``.

    Examples
    --------
    >>> xyz = np.zeros((4, 4, 3), np.float32); xyz[..., 2] = 1.0
    >>> buffers = FrameBuffers((4, 4))
    >>> buffers.segment(xyz, remove_plane=False, min_size=1)[0]
    1
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.labels = np.empty(self.shape, dtype=np.int32)
        self.valid = np.empty(self.shape, dtype=np.bool_)
        self.inliers = np.empty(self.shape, dtype=np.bool_)
        self.parent = np.empty(self.shape[0] * self.shape[1] + 1, dtype=np.int32)
        self.starts = np.zeros(1, dtype=np.int64)
        self.timings: dict[str, float] = {}

    def segment(
        self,
        points: NDArray[np.float32],
        *,
        max_gap: float = 0.01,
        remove_plane: bool = True,
        plane_distance: float = 0.01,
        min_size: int = 200,
        max_size: int | None = None,
        connectivity: int = 4,
        mode: str = "euclidean",
        previous_plane: PlaneFit | None = None,
        random_state: int | np.random.Generator | None = 0,
        order: np.ndarray | None = None,
    ) -> tuple[int, PlaneFit | None, bool]:
        """Segment checked ``(H, W, 3)`` float32 C-contiguous points into the buffers.

        Options as in `segment_frame`. Returns ``(R, plane or None, previous plane reused)``.
        With ``order`` (an int64 buffer of H·W slots) the labelled pixels are also sorted by
        region into it, in the same pass, and ``self.starts`` (R + 1,) delimits the regions.
        """
        if points.shape[:2] != self.shape:
            raise InputError(f"frame is {points.shape[:2]} but the buffers are for {self.shape}")
        gap, depth_only, eight, lo, hi = _check_options(
            max_gap, connectivity, min_size, max_size, mode
        )
        t0 = perf_counter()
        plane, reused = None, False
        if remove_plane:
            _check_ransac_params(plane_distance, 100, 4000, 0.1)
            plane, reused = _remove_plane_into(
                points,
                self.valid,
                self.inliers,
                distance=plane_distance,
                remove_below=True,
                previous_plane=previous_plane,
                require_plane=False,
                ransac=(100, 4000, 0.1),
                rng=np.random.default_rng(random_state),
            )
        else:
            _finite_into(points, self.valid, self.inliers)
        t1 = perf_counter()
        args = (points, self.valid, True, gap, depth_only, eight, lo, hi, self.labels, self.parent)
        if order is None:
            n = label_components(*args)
        else:
            self.starts = label_components_ordered(*args, order)
            n = len(self.starts) - 1
        self.timings = {"plane": t1 - t0, "segmentation": perf_counter() - t1}
        return int(n), plane, reused
