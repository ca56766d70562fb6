"""Support-plane removal and the whole-frame segmentation defaults.

The floor or table joins every object standing on it into one depth-gap region, so its
points are excluded before `segment_points` (paper §III, "separates objects from each other
and from the background").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError, NoPlaneFoundError
from rgbd_rbf.geometry import PlaneFit, fit_plane_ransac, refine_plane, signed_distance32
from rgbd_rbf.segmentation.regions import segment_points

__all__ = ["FrameSegmentation", "remove_support_plane", "segment_frame"]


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
    points = np.ascontiguousarray(xyz, dtype=np.float32)
    kwargs = dict(
        distance=distance,
        n_iter=n_iter,
        max_samples=max_samples,
        min_inlier_fraction=min_inlier_fraction,
        random_state=random_state,
    )
    try:
        if previous_plane is not None:
            plane = refine_plane(points, previous_plane, **kwargs)
        else:
            plane = fit_plane_ransac(points, **kwargs)
    except NoPlaneFoundError:
        if require_plane:
            raise
        return np.isfinite(points).all(axis=-1), None
    signed = signed_distance32(points, plane.normal, plane.offset)  # NaN compares False
    keep = signed > distance  # on the camera side, off the plane
    if not remove_below:
        keep |= signed < -distance
    return keep, plane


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
    points = np.asarray(xyz, dtype=np.float32)
    if points.ndim != 3 or points.shape[2] != 3:
        raise InputError(f"xyz must be an organized (H, W, 3) cloud; got shape {points.shape}")
    plane = None
    valid = np.isfinite(points).all(axis=2)
    if remove_plane:
        valid, plane = remove_support_plane(
            points,
            distance=plane_distance,
            previous_plane=previous_plane,
            random_state=random_state,
        )
    labels = segment_points(
        points,
        max_gap=max_gap,
        connectivity=connectivity,
        min_size=min_size,
        max_size=max_size,
        mode=mode,
        valid=valid,
    )
    return FrameSegmentation(labels, plane, valid)
