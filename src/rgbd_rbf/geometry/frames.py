"""Rigid frames: points moved between the camera's frame and the robot's.

Frames are named in variable names (``points_cam``, ``points_robot``, ``cam2robot``), as the
paper calibrates the Kinect in the robot's frame (§II). A transform is a 4×4 homogeneous
matrix of a rotation and a translation in metres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from rgbd_rbf.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy.typing import ArrayLike, NDArray

__all__ = ["transform_points"]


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
    points_out: NDArray[np.floating] = pts.astype(dtype, copy=False) @ rotation.T + translation
    return points_out.astype(dtype, copy=False)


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
