"""Geometry: back-projection, rigid frames, and the support plane.

Everything here works on plain arrays in metres. Organized clouds are ``(H, W, 3)`` float32
with NaN where there is no point; unorganized ones ``(N, 3)``. Frames are named in variable
names (``points_cam``, ``points_robot``, ``cam2robot``) as the paper calibrates the Kinect in
the robot's frame (§II).

The plane is written ``normal · p + offset = 0`` with a unit normal oriented so that the
camera origin lies on its positive side (``offset ≥ 0``): points between the camera and a
table have a positive signed distance, points behind it a negative one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numba import njit

from rgbd_rbf.errors import InputError, NoPlaneFoundError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PlaneFit",
    "backproject",
    "backproject_reference",
    "fit_plane_ransac",
    "floor_mask",
    "plane_inliers",
    "plane_masks",
    "ransac_plane_params",
    "refine_plane",
    "refined_plane_params",
    "transform_points",
]


class _Intrinsics(Protocol):
    """What ``backproject`` needs of a ``rgbd_rbf.io.CameraIntrinsics`` (read-only)."""

    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...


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

    normal: np.ndarray
    offset: float
    inliers: np.ndarray
    inlier_fraction: float

    def signed_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """Signed distance of ``(..., 3)`` points to the plane, metres (NaN stays NaN)."""
        pts = np.asarray(points, dtype=np.float64)
        return pts @ self.normal + self.offset


# ------------------------------------------------------------------------------------------
# back-projection and frames


def backproject(
    depth: ArrayLike, intrinsics: _Intrinsics, *, out: np.ndarray | None = None
) -> NDArray[np.float32]:
    """Back-project a depth image to organized camera-frame points.

    Pinhole model with 0-based pixel centres: ``x = (col − cx)·z/fx``, ``y = (row − cy)·z/fy``
    (x right, y down, z forward).

    Parameters
    ----------
    depth : (H, W) float, metres
        NaN (or ``≤ 0``) = no reading.
    intrinsics : CameraIntrinsics
        Anything with ``fx, fy, cx, cy`` in pixels; if it has ``width``/``height`` that are not
        None they must match the depth image.
    out : (H, W, 3) float32 C-contiguous, optional
        Written in place and returned (a stream reuses one buffer across frames).

    Returns
    -------
    points_cam : (H, W, 3) float32, metres
        NaN in all three coordinates where there is no reading.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> k = SimpleNamespace(fx=500.0, fy=500.0, cx=0.0, cy=0.0)
    >>> backproject(np.array([[1.0, np.nan]]), k)[0]
    array([[ 0.,  0.,  1.],
           [nan, nan, nan]], dtype=float32)
    """
    z = _check_depth(depth, intrinsics)
    points_cam = _check_out(out, (*z.shape, 3))
    rows, cols = _pixel_rays(z.shape, intrinsics)
    _backproject_kernel(z, rows, cols, points_cam)
    return points_cam


def _pixel_rays(
    shape: tuple[int, ...], intrinsics: _Intrinsics
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``(row − cy)/fy`` and ``(col − cx)/fx`` in float32: the ray slopes of every pixel."""
    rows = (np.arange(shape[0], dtype=np.float32) - np.float32(intrinsics.cy)) / np.float32(
        intrinsics.fy
    )
    cols = (np.arange(shape[1], dtype=np.float32) - np.float32(intrinsics.cx)) / np.float32(
        intrinsics.fx
    )
    return rows, cols


def _check_out(out: np.ndarray | None, shape: tuple[int, ...]) -> NDArray[np.float32]:
    if out is None:
        return np.empty(shape, dtype=np.float32)
    if out.shape != shape or out.dtype != np.float32 or not out.flags.c_contiguous:
        raise InputError(
            f"out must be a C-contiguous float32 array of shape {shape}; "
            f"got {out.dtype} {out.shape}"
        )
    return out


@njit(cache=True, nogil=True)
def _backproject_kernel(z, rows, cols, out):  # pragma: no cover - compiled
    """One pass: float32 pinhole products; NaN, 0 and negative depth → NaN in x, y, z."""
    nan = np.float32(np.nan)
    for r in range(z.shape[0]):
        for c in range(z.shape[1]):
            d = np.float32(z[r, c])
            if d > 0:  # False for NaN
                out[r, c, 0] = d * cols[c]
                out[r, c, 1] = d * rows[r]
                out[r, c, 2] = d
            else:
                out[r, c, 0] = nan
                out[r, c, 1] = nan
                out[r, c, 2] = nan


def backproject_reference(depth: ArrayLike, intrinsics: _Intrinsics) -> NDArray[np.float32]:
    """Plain numpy `backproject` (the reference the compiled kernel is tested against).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> k = SimpleNamespace(fx=500.0, fy=500.0, cx=0.0, cy=0.0)
    >>> backproject_reference(np.array([[1.0, 0.0]]), k)[0, 1]
    array([nan, nan, nan], dtype=float32)
    """
    z = np.asarray(depth, dtype=np.float32).copy()
    _check_depth(z, intrinsics)
    z[~(z > 0)] = np.nan
    rows, cols = _pixel_rays(z.shape, intrinsics)
    points_cam = np.empty((*z.shape, 3), dtype=np.float32)
    np.multiply(z, cols[None, :], out=points_cam[..., 0])
    np.multiply(z, rows[:, None], out=points_cam[..., 1])
    points_cam[..., 2] = z
    return points_cam


def _check_depth(depth: ArrayLike, intrinsics: _Intrinsics) -> NDArray[np.number]:
    z = np.asarray(depth)
    if z.ndim != 2 or not np.issubdtype(z.dtype, np.number):
        raise InputError(
            f"depth must be a (H, W) array of metres; got shape {z.shape} dtype {z.dtype}"
        )
    for name in ("fx", "fy"):
        f = float(getattr(intrinsics, name))
        if not np.isfinite(f) or f <= 0:
            raise InputError(f"intrinsics.{name} must be a positive focal length; got {f}")
    width, height = getattr(intrinsics, "width", None), getattr(intrinsics, "height", None)
    if (width is not None and width != z.shape[1]) or (height is not None and height != z.shape[0]):
        raise InputError(
            f"depth is {z.shape[1]}×{z.shape[0]} but the intrinsics are for {width}×{height}; "
            "pass intrinsics of the depth camera's resolution"
        )
    # NaN, 0 and negative readings are "no reading": the kernel makes them NaN
    return np.ascontiguousarray(z)


def transform_points(points: ArrayLike, cam2robot: ArrayLike) -> NDArray[np.floating]:
    """Apply a 4×4 rigid transform to ``(..., 3)`` points.

    Parameters
    ----------
    points : (..., 3) float, metres
        Points in the source frame (e.g. ``points_cam``); NaN stays NaN.
    cam2robot : (4, 4) float
        Homogeneous rigid transform source → target: a rotation (orthonormal, det +1) and a
        translation in metres, last row ``[0, 0, 0, 1]``.

    Returns
    -------
    points_robot : (..., 3)
        Same dtype as ``points`` when floating (float32 stays float32), else float64.

    Examples
    --------
    >>> cam2robot = np.eye(4)
    >>> cam2robot[:3, 3] = [0.0, 0.0, 1.0]
    >>> transform_points(np.array([[1.0, 2.0, 3.0]]), cam2robot)
    array([[1., 2., 4.]])
    """
    pts = np.asarray(points)
    if pts.shape[-1:] != (3,) or not np.issubdtype(pts.dtype, np.number):
        raise InputError(f"points must be an (..., 3) array; got shape {pts.shape}")
    matrix = _check_rigid(cam2robot)
    dtype = pts.dtype if np.issubdtype(pts.dtype, np.floating) else np.float64
    rotation, translation = matrix[:3, :3].astype(dtype), matrix[:3, 3].astype(dtype)
    return (pts.astype(dtype, copy=False) @ rotation.T + translation).astype(dtype, copy=False)


def _check_rigid(transform: ArrayLike, atol: float = 1e-5) -> NDArray[np.float64]:
    matrix = np.asarray(transform, dtype=np.float64)
    if matrix.shape != (4, 4) or not np.all(np.isfinite(matrix)):
        raise InputError(
            f"cam2robot must be a finite 4×4 homogeneous transform; got shape {matrix.shape}"
        )
    if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0], atol=atol):
        raise InputError(f"cam2robot's last row must be [0, 0, 0, 1]; got {matrix[3].tolist()}")
    rotation = matrix[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=atol) or np.linalg.det(rotation) < 0:
        raise InputError(
            "cam2robot's upper-left 3×3 must be a rotation (orthonormal, det +1); "
            f"got det {np.linalg.det(rotation):.6g}. Scale or reflection is not a rigid transform"
        )
    return matrix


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


# ------------------------------------------------------------------------------------------
# RANSAC plane


def fit_plane_ransac(
    points: ArrayLike,
    *,
    distance: float = 0.01,
    n_iter: int = 100,
    max_samples: int = 4000,
    min_inlier_fraction: float = 0.1,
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
    _check_ransac_params(distance, n_iter, max_samples, min_inlier_fraction)
    rng = np.random.default_rng(random_state)
    normal, offset = ransac_plane_params(
        pts, distance, n_iter, max_samples, min_inlier_fraction, rng
    )
    return _finish(pts, normal, offset, distance)


def ransac_plane_params(
    pts: NDArray[np.float32],
    distance: float,
    n_iter: int,
    max_samples: int,
    min_inlier_fraction: float,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], float]:
    """RANSAC on a subsample, least-squares refit: ``(normal (3,), offset)``, oriented.

    The part of `fit_plane_ransac` whose cost does not grow with the cloud (no full pass);
    ``pts`` are checked float32 ``(..., 3)`` points.

    Examples
    --------
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> n, d = ransac_plane_params(table.astype(np.float32), 0.01, 100, 4000, 0.1,
    ...                            np.random.default_rng(0))
    >>> np.round(n, 6) + 0.0, round(d, 6)
    (array([ 0.,  0., -1.]), 1.0)
    """
    sample = _subsample(pts, max_samples, rng)
    normal, offset = _best_candidate(sample, distance, n_iter, rng)
    if normal is None:
        raise NoPlaneFoundError(f"no plane found: the {len(sample)} sampled points are degenerate")
    near = np.abs(sample @ normal + offset) <= distance
    if near.mean() < min_inlier_fraction:
        raise NoPlaneFoundError(
            f"no dominant plane: the best plane holds {near.mean():.1%} of the sampled points, "
            f"below min_inlier_fraction={min_inlier_fraction}"
        )
    normal, offset = _lstsq_plane(sample[near])
    return _oriented(*_refit_on_frame(pts, normal, offset, distance, sample[near].mean(axis=0)))


def _refit_on_frame(
    pts: NDArray[np.float32],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    centre: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane of every inlier of the frame (one compiled pass of moments).

    The subsample's refit moves with the seed (on the mOSD frames the mean best IoU of the
    segmentation varied by ±1e-4 with it); the refit on all inliers does not. A large
    organized cloud is read on every 4th row and column (a fixed lattice of 1/16 of the
    pixels, not a random draw: still seed-independent; ~19,000 points of a VGA frame).
    Moments are taken about ``centre`` (a point near the plane) so that one pass keeps its
    precision.
    """
    grid = pts.reshape(-1, pts.shape[-2], 3)  # (rows, cols, 3); an (N, 3) cloud is one row
    rows, cols = (4, 4) if grid.shape[0] > 1 else (1, 16)  # a sixteenth of the points ...
    if grid.shape[0] * grid.shape[1] <= _REFIT_ALL:  # ... of a large cloud only
        rows, cols = 1, 1
    count, shifted_sum, scatter = _inlier_moments(
        grid, normal, offset, distance, centre, rows, cols
    )
    if count < 3:
        return normal, offset
    mean = shifted_sum / count
    cov = scatter / count - np.outer(mean, mean)
    refit = np.linalg.eigh(cov)[1][:, 0]
    return refit, float(-refit @ (centre + mean))


@njit(cache=True, nogil=True)
def _inlier_moments(grid, normal, offset, distance, centre, rows, cols):  # pragma: no cover
    """Count, sum, scatter of ``p − centre`` over the lattice points within ``distance``."""
    a, b, c = normal[0], normal[1], normal[2]
    cx, cy, cz = centre[0], centre[1], centre[2]
    n = 0
    sx = sy = sz = 0.0
    xx = xy = xz = yy = yz = zz = 0.0
    for r in range(0, grid.shape[0], rows):
        for k in range(0, grid.shape[1], cols):
            x = np.float64(grid[r, k, 0])
            y = np.float64(grid[r, k, 1])
            z = np.float64(grid[r, k, 2])
            if abs(a * x + b * y + c * z + offset) <= distance:  # False for NaN
                n += 1
                x, y, z = x - cx, y - cy, z - cz
                sx += x
                sy += y
                sz += z
                xx += x * x
                xy += x * y
                xz += x * z
                yy += y * y
                yz += y * z
                zz += z * z
    scatter = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return n, np.array([sx, sy, sz]), scatter


def _oriented(normal: NDArray[np.float64], offset: float) -> tuple[NDArray[np.float64], float]:
    """Flip the plane so that the camera (origin) is on its positive side."""
    if offset < 0:
        return -normal, -offset
    return normal, offset


def refine_plane(
    points: ArrayLike,
    previous_plane: PlaneFit,
    *,
    distance: float = 0.01,
    min_inlier_fraction: float = 0.1,
    keep_fraction: float = 0.8,
    max_samples: int = 4000,
    n_iter: int = 100,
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
    _check_ransac_params(distance, n_iter, max_samples, min_inlier_fraction)
    rng = np.random.default_rng(random_state)
    normal, offset, _ = refined_plane_params(
        pts, previous_plane, distance, n_iter, max_samples, min_inlier_fraction, keep_fraction, rng
    )
    return _finish(pts, normal, offset, distance)


def refined_plane_params(
    pts: NDArray[np.float32],
    previous_plane: PlaneFit,
    distance: float,
    n_iter: int,
    max_samples: int,
    min_inlier_fraction: float,
    keep_fraction: float,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], float, bool]:
    """`refine_plane` without the full pass: ``(normal, offset, reused)``.

    Examples
    --------
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> first = fit_plane_ransac(table)
    >>> refined_plane_params(table.astype(np.float32), first, 0.01, 100, 4000, 0.1, 0.8,
    ...                      np.random.default_rng(0))[2]
    True
    """
    sample = _subsample(pts, max_samples, rng)
    held = float(
        np.mean(np.abs(sample @ previous_plane.normal + previous_plane.offset) <= distance)
    )
    if held >= max(min_inlier_fraction, keep_fraction * previous_plane.inlier_fraction):
        return previous_plane.normal, previous_plane.offset, True
    params = ransac_plane_params(pts, distance, n_iter, max_samples, min_inlier_fraction, rng)
    return params[0], params[1], False


def plane_inliers(points: ArrayLike, plane: PlaneFit, distance: float) -> NDArray[np.bool_]:
    """Points within ``distance`` of ``plane`` (False at NaN points).

    Examples
    --------
    >>> plane = PlaneFit(np.array([0.0, 0.0, -1.0]), 1.0, np.ones(1, bool), 1.0)
    >>> plane_inliers(np.array([[0.0, 0.0, 1.004], [0.0, 0.0, 0.9]]), plane, 0.01)
    array([ True, False])
    """
    return np.abs(signed_distance32(np.asarray(points), plane.normal, plane.offset)) <= distance


def _check_points(points: ArrayLike) -> NDArray[np.float32]:
    pts = np.asarray(points)
    if pts.ndim < 2 or pts.shape[-1] != 3 or not np.issubdtype(pts.dtype, np.number):
        raise InputError(
            f"points must be an (N, 3) or (H, W, 3) array of metres; got shape {pts.shape}"
        )
    return np.ascontiguousarray(pts, dtype=np.float32)


def _check_ransac_params(
    distance: float, n_iter: int, max_samples: int, min_inlier_fraction: float
) -> None:
    if not np.isfinite(distance) or distance <= 0:
        raise InputError(f"distance must be a positive distance in metres; got {distance}")
    if int(n_iter) != n_iter or n_iter < 1:
        raise InputError(f"n_iter must be a positive integer; got {n_iter!r}")
    if int(max_samples) != max_samples or max_samples < 3:
        raise InputError(f"max_samples must be an integer ≥ 3; got {max_samples!r}")
    if not 0.0 <= min_inlier_fraction <= 1.0:
        raise InputError(f"min_inlier_fraction must be in [0, 1]; got {min_inlier_fraction}")


def _subsample(
    pts: NDArray[np.float32], max_samples: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """At most ``max_samples`` finite points drawn uniformly with replacement, float64 (S, 3).

    Rejection sampling: random pixels are drawn and the non-finite ones dropped, so the cost is
    O(max_samples) and no full-frame index is built. A cloud with no more than
    ``max_samples`` points, or too sparse for a few rounds of draws to fill the sample, is
    sampled exactly from its finite points instead.
    """
    flat = pts.reshape(-1, 3)
    if flat.shape[0] > max_samples:
        sample = np.empty((max_samples, 3))
        got = 0
        for _ in range(4):  # ≥ 1/8 of the pixels finite fills the sample almost surely
            draws = rng.integers(0, flat.shape[0], 2 * max_samples)
            got = _gather_finite(flat, draws, sample, got)
            if got == max_samples:
                return sample
    idx = np.flatnonzero(np.isfinite(flat).all(axis=1))
    if idx.size < 3:
        raise NoPlaneFoundError(f"no plane: only {idx.size} finite points (need ≥ 3)")
    if idx.size > max_samples:
        idx = idx[rng.integers(0, idx.size, max_samples)]
    return flat[idx].astype(np.float64)


@njit(cache=True, nogil=True)
def _gather_finite(flat, candidates, out, got):  # pragma: no cover - compiled
    """Append the finite ``flat[candidates]`` rows to ``out`` from row ``got``; return the count."""
    for j in candidates:
        if got == out.shape[0]:
            break
        x, y, z = flat[j, 0], flat[j, 1], flat[j, 2]
        if np.isfinite(x) and np.isfinite(y) and np.isfinite(z):
            out[got, 0], out[got, 1], out[got, 2] = x, y, z
            got += 1
    return got


def _best_candidate(
    sample: NDArray[np.float64], distance: float, n_iter: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64] | None, float]:
    """All candidates at once: (n_iter, 3) normals, scored preemptively on the subsample.

    Preemptive RANSAC (Nistér 2005): every candidate is scored on the first
    ``_PREEMPT_POINTS`` sample points (a random subset already), only the ``_PREEMPT_KEEP``
    best of them on the whole (S, 3) subsample: a quarter of the point-plane tests.
    """
    tri = sample[rng.integers(0, len(sample), (n_iter, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12  # collinear or repeated points give no plane
    if not ok.any():
        return None, 0.0
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, tri[ok, 0])
    if len(sample) > _PREEMPT_POINTS and len(normals) > _PREEMPT_KEEP:
        first = _score_candidates(sample[:_PREEMPT_POINTS], normals, offsets, distance)
        keep = np.sort(np.argsort(-first, kind="stable")[:_PREEMPT_KEEP])
        normals, offsets = normals[keep], offsets[keep]
    scores = _score_candidates(sample, normals, offsets, distance)
    best = int(np.argmax(scores))  # first of the best: deterministic
    return normals[best], float(offsets[best])


_PREEMPT_POINTS = 500  # points scoring every candidate
_REFIT_ALL = 20_000  # clouds up to this many points are refit on every point
_PREEMPT_KEEP = 10  # candidates scored on the whole subsample


@njit(cache=True, nogil=True)
def _score_candidates(sample, normals, offsets, distance):
    """Inlier count of each candidate plane on the sample: sequential, no BLAS threads."""
    scores = np.zeros(normals.shape[0], dtype=np.int64)
    for k in range(normals.shape[0]):
        a, b, c, d = normals[k, 0], normals[k, 1], normals[k, 2], offsets[k]
        count = 0
        for i in range(sample.shape[0]):
            if abs(a * sample[i, 0] + b * sample[i, 1] + c * sample[i, 2] + d) <= distance:
                count += 1
        scores[k] = count
    return scores


def _lstsq_plane(inlier_points: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Total least squares: the normal is the eigenvector of the smallest scatter eigenvalue.

    Same plane as the smallest right-singular vector of the centred points, from a 3×3
    eigenproblem instead of an (S, 3) SVD.
    """
    centroid = inlier_points.mean(axis=0)
    centred = inlier_points - centroid
    _, vectors = np.linalg.eigh(centred.T @ centred)
    normal = vectors[:, 0]
    return normal, float(-normal @ centroid)


def _finish(
    pts: NDArray[np.float32], normal: NDArray[np.float64], offset: float, distance: float
) -> PlaneFit:
    inliers = np.empty(pts.shape[:-1], dtype=np.bool_)
    keep = np.empty(pts.shape[:-1], dtype=np.bool_)
    n_finite, n_in = plane_masks(pts, normal, offset, distance, True, inliers, keep)
    return PlaneFit(np.asarray(normal, np.float64), float(offset), inliers, n_in / max(n_finite, 1))


def plane_masks(
    pts: NDArray[np.float32],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    remove_below: bool,
    inliers: NDArray[np.bool_],
    keep: NDArray[np.bool_],
) -> tuple[int, int]:
    """Fill the plane's inlier mask and the off-plane mask in one pass; return the counts.

    ``inliers``: finite points with ``|s| ≤ distance``; ``keep``: finite points with
    ``s > distance`` (and ``s < −distance`` when not ``remove_below``), ``s`` the signed
    distance in float32. Both have the leading shape of ``pts`` and are written in place.

    Returns
    -------
    (n_finite, n_inliers) : (int, int)

    Examples
    --------
    >>> pts = np.array([[0, 0, 1.0], [0, 0, 0.5], [np.nan] * 3], np.float32)
    >>> inl, keep = np.empty(3, bool), np.empty(3, bool)
    >>> plane_masks(pts, np.array([0, 0, -1.0]), 1.0, 0.01, True, inl, keep)
    (2, 1)
    >>> inl.tolist(), keep.tolist()
    ([True, False, False], [False, True, False])
    """
    n32 = np.asarray(normal, dtype=np.float32)
    n_finite, n_in = _plane_masks_kernel(
        pts.reshape(-1),
        n32,
        np.float32(offset),
        np.float32(distance),
        remove_below,
        inliers.reshape(-1),
        keep.reshape(-1),
    )
    return int(n_finite), int(n_in)


@njit(cache=True, nogil=True)
def _plane_masks_kernel(flat, normal, offset, distance, remove_below, inliers, keep):
    """Run the full pass of plane removal: float32 arithmetic, no NaN shortcuts (no fastmath)."""
    a, b, c = normal[0], normal[1], normal[2]
    n_finite = 0
    n_in = 0
    for i in range(inliers.size):
        x, y, z = flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            inliers[i] = False
            keep[i] = False
            continue
        n_finite += 1
        s = a * x + b * y + c * z + offset
        on = abs(s) <= distance
        inliers[i] = on
        n_in += on
        keep[i] = s > distance or (not remove_below and s < -distance)
    return n_finite, n_in


def signed_distance32(points: np.ndarray, normal: np.ndarray, offset: float) -> np.ndarray:
    """Compute ``normal · p + offset`` in float32 for ``(..., 3)`` points in one compiled pass.

    NaN points give NaN. ``points @ normal`` in numpy costs several times more on a VGA
    frame (strided (N, 3) × (3,) product).

    Examples
    --------
    >>> signed_distance32(np.array([[0.0, 0.0, 2.0]], np.float32), np.array([0, 0, -1.0]), 1.0)
    array([-1.], dtype=float32)
    """
    pts = np.ascontiguousarray(points, dtype=np.float32)
    n32 = np.asarray(normal, dtype=np.float32)
    out = np.empty(pts.shape[:-1], dtype=np.float32)
    _signed_distance_kernel(pts.reshape(-1), n32, np.float32(offset), out.reshape(-1))
    return out


@njit(cache=True, nogil=True)
def _signed_distance_kernel(flat, normal, offset, out):
    a, b, c = normal[0], normal[1], normal[2]
    for i in range(out.size):
        out[i] = a * flat[3 * i] + b * flat[3 * i + 1] + c * flat[3 * i + 2] + offset
