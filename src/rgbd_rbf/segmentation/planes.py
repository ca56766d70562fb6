"""The support plane: RANSAC fit, stream refinement, and its removal before segmentation.

The floor or table joins every object standing on it into one depth-gap region, so its
points are excluded before `segment_points` (paper §III, "separates objects from each other
and from the background"). The plane is written ``normal · p + offset = 0`` with a unit
normal oriented so that the camera origin lies on its positive side (``offset ≥ 0``): points
between the camera and a table have a positive signed distance, points behind it a negative
one.

The fit itself runs on a subsample (`rgbd_rbf.segmentation._ransac`, which holds the one set of
defaults); the only full-frame work is one compiled pass (`rgbd_rbf.segmentation._masks`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError, NoPlaneFoundError
from rgbd_rbf.segmentation._masks import finite_into, plane_masks, signed_distance32
from rgbd_rbf.segmentation._ransac import DEFAULTS, RansacSettings, fit_params, refine_params

__all__ = [
    "PlaneFit",
    "fit_plane_ransac",
    "floor_mask",
    "plane_inliers",
    "refine_plane",
    "remove_support_plane",
]


@dataclass(frozen=True)
class PlaneFit:
    """A fitted plane ``normal · p + offset = 0`` and the points on it.

    Attributes
    ----------
    normal : (3,) float64
        Unit normal, oriented so that the origin (the camera) is on the positive side.
    offset : float
        Signed distance of the origin to the plane, metres (``≥ 0`` by the orientation rule).
    inliers : bool ndarray
        Points within the fit's distance of the plane; same leading shape as the points fitted.
    inlier_fraction : float
        Inliers over the finite points, in [0, 1].

    Examples
    --------
    >>> fit = PlaneFit(np.array([0.0, 0.0, -1.0]), 1.0, np.ones(3, bool), 1.0)
    >>> fit.signed_distance(np.array([[0.0, 0.0, 0.5]]))
    array([0.5])
    """

    normal: NDArray[np.float64]
    offset: float
    inliers: NDArray[np.bool_]
    inlier_fraction: float

    def signed_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Signed distance of ``(..., 3)`` points to the plane, metres (NaN stays NaN).

        Examples
        --------
        >>> table = PlaneFit(np.array([0.0, 0.0, -1.0]), 1.0, np.ones(1, bool), 1.0)
        >>> table.signed_distance([[0.0, 0.0, 0.9], [0.0, 0.0, 1.2]])  # camera side > 0
        array([ 0.1, -0.2])
        """
        pts = np.asarray(points, dtype=np.float64)
        return pts @ self.normal + self.offset


def fit_plane_ransac(
    points: ArrayLike,
    *,
    distance: float = DEFAULTS.distance,
    n_iter: int = DEFAULTS.n_iter,
    max_samples: int = DEFAULTS.max_samples,
    min_inlier_fraction: float = DEFAULTS.min_inlier_fraction,
    random_state: int | np.random.Generator | None = 0,
) -> PlaneFit:
    """Fit the dominant plane with RANSAC, then refit it by least squares.

    Candidates are planes through 3 random points, scored (preemptively) on one random
    subsample of at most ``max_samples`` finite points, never on every point at every
    iteration; the best one is refit by total least squares on its subsample inliers, then
    once more on all its inliers in the frame (one compiled pass of moments, which makes the
    plane independent of the seed); the inlier mask is the other full pass.

    Parameters
    ----------
    points : (..., 3) float, metres
        Organized ``(H, W, 3)`` or ``(N, 3)``; NaN points are ignored.
    distance : float, default 0.01
        Inlier band half-width, metres.
    n_iter : int, default 100
        Candidate planes tried.
    max_samples : int, default 4000
        Size of the scoring subsample.
    min_inlier_fraction : float, default 0.1
        Fewer inliers than this fraction of the finite points → `NoPlaneFoundError`: a scene
        without a dominant plane is reported, not forced.
    random_state : int, Generator or None, default 0
        Seed; the same seed gives the same plane.

    Returns
    -------
    PlaneFit
        ``inliers`` has the leading shape of ``points``.

    Raises
    ------
    NoPlaneFoundError
        Fewer than 3 finite points, or no plane holds ``min_inlier_fraction`` of them.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> table = np.c_[rng.uniform(-1, 1, (500, 2)), np.full(500, 1.0)]
    >>> fit = fit_plane_ransac(table)
    >>> np.round(fit.normal, 6) + 0.0, round(fit.offset, 6), bool(fit.inliers.all())
    (array([ 0.,  0., -1.]), 1.0, True)
    """
    pts = _check_points(points)
    settings = RansacSettings(distance, n_iter, max_samples, min_inlier_fraction)
    normal, offset = fit_params(pts, settings, np.random.default_rng(random_state))
    return _finish(pts, normal, offset, distance)


def refine_plane(
    points: ArrayLike,
    previous_plane: PlaneFit,
    *,
    distance: float = DEFAULTS.distance,
    min_inlier_fraction: float = DEFAULTS.min_inlier_fraction,
    keep_fraction: float = DEFAULTS.keep_fraction,
    max_samples: int = DEFAULTS.max_samples,
    n_iter: int = DEFAULTS.n_iter,
    random_state: int | np.random.Generator | None = 0,
) -> PlaneFit:
    """Reuse the previous frame's plane on a stream when it still fits, else refit.

    The previous plane is kept (only its inlier mask recomputed) when, on a random subsample,
    it holds at least ``max(min_inlier_fraction, keep_fraction × previous inlier fraction)``
    of the finite points; otherwise `fit_plane_ransac` runs afresh.

    Parameters
    ----------
    points : (..., 3) float, metres
        The new frame.
    previous_plane : PlaneFit
        The plane of an earlier frame.
    distance, min_inlier_fraction, max_samples, n_iter, random_state
        As in `fit_plane_ransac`.
    keep_fraction : float, default 0.8
        How much of its previous support the old plane may lose and still be kept.

    Returns
    -------
    PlaneFit

    Raises
    ------
    NoPlaneFoundError
        When the old plane no longer fits and no new dominant plane is found.

    Examples
    --------
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> first = fit_plane_ransac(table)
    >>> refine_plane(table + [0.0, 0.0, 0.002], first).normal is first.normal
    True
    """
    pts = _check_points(points)
    settings = RansacSettings(distance, n_iter, max_samples, min_inlier_fraction, keep_fraction)
    rng = np.random.default_rng(random_state)
    normal, offset, _ = refine_params(pts, previous_plane, settings, rng)
    return _finish(pts, normal, offset, distance)


def plane_inliers(points: ArrayLike, plane: PlaneFit, distance: float) -> NDArray[np.bool_]:
    """Points within ``distance`` of ``plane`` (False at NaN points).

    Examples
    --------
    >>> plane = PlaneFit(np.array([0.0, 0.0, -1.0]), 1.0, np.ones(1, bool), 1.0)
    >>> plane_inliers(np.array([[0.0, 0.0, 1.004], [0.0, 0.0, 0.9]]), plane, 0.01)
    array([ True, False])
    """
    return np.abs(signed_distance32(np.asarray(points), plane.normal, plane.offset)) <= distance


def floor_mask(
    points_robot: ArrayLike, floor_height: float, tolerance: float = 0.01, *, up_axis: int = 2
) -> NDArray[np.bool_]:
    """Points on (or under) a floor of known height in the robot frame.

    The alternative to RANSAC when the robot knows where its floor is: a point is floor when
    its height along ``up_axis`` is at most ``floor_height + tolerance``. Points below the floor
    are sensor noise or reflections and are dropped with it.

    Parameters
    ----------
    points_robot : (..., 3) float, metres
        Points in the robot frame (after ``transform_points``).
    floor_height : float
        Height of the floor along ``up_axis``, metres.
    tolerance : float, default 0.01
        Band above the floor still counted as floor, metres (≥ 0).
    up_axis : {0, 1, 2}, default 2
        Which robot-frame axis points up.

    Returns
    -------
    mask : (...) bool
        True on the floor; False above it and at NaN points.

    Examples
    --------
    >>> floor_mask(np.array([[0.0, 0.0, 0.005], [0.0, 0.0, 0.3]]), 0.0)
    array([ True, False])
    """
    pts = np.asarray(points_robot, dtype=np.float64)
    if pts.shape[-1:] != (3,):
        raise InputError(f"points_robot must be an (..., 3) array; got shape {pts.shape}")
    if up_axis not in (0, 1, 2):
        raise InputError(f"up_axis must be 0, 1 or 2; got {up_axis!r}")
    if not np.isfinite(tolerance) or tolerance < 0:
        raise InputError(f"tolerance must be a non-negative distance in metres; got {tolerance}")
    return pts[..., up_axis] <= floor_height + tolerance


def remove_support_plane(
    xyz: ArrayLike,
    *,
    distance: float = DEFAULTS.distance,
    remove_below: bool = True,
    previous_plane: PlaneFit | None = None,
    require_plane: bool = False,
    n_iter: int = DEFAULTS.n_iter,
    max_samples: int = DEFAULTS.max_samples,
    min_inlier_fraction: float = DEFAULTS.min_inlier_fraction,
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
        As in `fit_plane_ransac`.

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
    settings = RansacSettings(distance, n_iter, max_samples, min_inlier_fraction)
    keep = np.empty(points.shape[:-1], dtype=np.bool_)
    inliers = np.empty(points.shape[:-1], dtype=np.bool_)
    plane, _ = _remove_plane_into(
        points,
        keep,
        inliers,
        settings=settings,
        remove_below=remove_below,
        previous_plane=previous_plane,
        require_plane=require_plane,
        rng=np.random.default_rng(random_state),
    )
    return keep, plane


def _remove_plane_into(
    points: NDArray[np.float32],
    keep: NDArray[np.bool_],
    inliers: NDArray[np.bool_],
    *,
    settings: RansacSettings,
    remove_below: bool,
    previous_plane: PlaneFit | None,
    require_plane: bool,
    rng: np.random.Generator,
    removed: NDArray[np.bool_] | None = None,
) -> tuple[PlaneFit | None, bool]:
    """`remove_support_plane` into caller's buffers: ``(plane or None, previous plane reused)``.

    The only full-frame work is one compiled pass (`plane_masks`) writing both masks (and
    ``removed``, the finite points not kept, when given and a plane is found); the fit itself
    runs on a subsample of at most ``settings.max_samples`` points. ``plane.inliers`` is the
    ``inliers`` buffer itself.
    """
    try:
        if previous_plane is not None:
            normal, offset, reused = refine_params(points, previous_plane, settings, rng)
        else:
            normal, offset = fit_params(points, settings, rng)
            reused = False
    except NoPlaneFoundError:
        if require_plane:
            raise
        finite_into(points, keep, inliers)  # no plane: every finite point stays
        return None, False
    n_finite, n_in = plane_masks(
        points, normal, offset, settings.distance, remove_below, inliers, keep, removed
    )
    fraction = n_in / max(n_finite, 1)
    return PlaneFit(np.asarray(normal, np.float64), float(offset), inliers, fraction), reused


def _check_points(points: ArrayLike) -> NDArray[np.float32]:
    pts = np.asarray(points)
    if pts.ndim < 2 or pts.shape[-1] != 3 or not np.issubdtype(pts.dtype, np.number):
        raise InputError(
            f"points must be an (N, 3) or (H, W, 3) array of metres; got shape {pts.shape}"
        )
    return np.ascontiguousarray(pts, dtype=np.float32)


def _finish(
    pts: NDArray[np.float32], normal: NDArray[np.float64], offset: float, distance: float
) -> PlaneFit:
    inliers = np.empty(pts.shape[:-1], dtype=np.bool_)
    keep = np.empty(pts.shape[:-1], dtype=np.bool_)
    n_finite, n_in = plane_masks(pts, normal, offset, distance, True, inliers, keep)
    return PlaneFit(np.asarray(normal, np.float64), float(offset), inliers, n_in / max(n_finite, 1))
