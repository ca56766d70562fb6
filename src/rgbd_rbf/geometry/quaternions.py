"""Rotations as ROS writes them: unit quaternions ``(x, y, z, w)`` and 3×3 matrices.

``geometry_msgs/Quaternion`` (the orientation of a pose, a box, a ``/tf`` transform) stores
``x, y, z, w``; the matrices here act on column vectors (``points_b = R @ points_a``), so that a
pose ``a2b`` is ``[[R, t], [0, 1]]`` as in `rgbd_rbf.fusion.centroids_to_world`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from rgbd_rbf.errors import InputError

__all__ = ["matrix_to_quaternion", "pose_matrix", "quaternion_to_matrix", "slerp"]


def quaternion_to_matrix(xyzw: ArrayLike) -> np.ndarray:
    """Return the ``(3, 3)`` rotation of a quaternion ``(x, y, z, w)`` (normalised first).

    Raises
    ------
    InputError
        If the quaternion is not 4 finite numbers of non-zero norm.

    Examples
    --------
    >>> quaternion_to_matrix([0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)]).round(6).tolist()
    [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    """
    q = np.asarray(xyzw, dtype=np.float64)
    norm = np.linalg.norm(q) if q.shape == (4,) and np.isfinite(q).all() else 0.0
    if norm < 1e-12:
        raise InputError(f"a quaternion must be 4 finite numbers (x, y, z, w), norm > 0; got {q}")
    x, y, z, w = q / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Return the unit quaternion ``(4,) (x, y, z, w)``, ``w ≥ 0``, of a ``(3, 3)`` rotation.

    Shepperd's method: the largest of ``w², x², y², z²`` is taken from the trace, the others
    from off-diagonal sums, so that no division by a small number happens.

    Examples
    --------
    >>> matrix_to_quaternion(np.diag([1.0, -1.0, -1.0])).round(6).tolist()
    [1.0, 0.0, 0.0, 0.0]
    """
    r = np.asarray(rotation, dtype=np.float64)
    diag = np.array([r[0, 0], r[1, 1], r[2, 2], np.trace(r)])
    k = int(np.argmax(diag))
    if k == 3:
        w = 0.5 * np.sqrt(1.0 + diag[3])
        q = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1], 0.0]) / (4 * w)
        q[3] = w
    else:
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        q = np.empty(4)
        q[i] = 0.5 * np.sqrt(max(1.0 + r[i, i] - r[j, j] - r[m, m], 0.0))
        q[j] = (r[j, i] + r[i, j]) / (4 * q[i])
        q[m] = (r[m, i] + r[i, m]) / (4 * q[i])
        q[3] = (r[m, j] - r[j, m]) / (4 * q[i])
    q /= np.linalg.norm(q)
    xyzw: np.ndarray = -q if q[3] < 0 else q
    return xyzw


def slerp(q0: np.ndarray, q1: np.ndarray, fraction: float) -> np.ndarray:
    """Spherical interpolation of two unit quaternions ``(x, y, z, w)``, ``fraction`` in [0, 1].

    Examples
    --------
    >>> half = slerp([0, 0, 0, 1], [0, 0, 1, 0], 0.5)
    >>> half.round(6).tolist()
    [0.0, 0.0, 0.707107, 0.707107]
    """
    a, b = np.asarray(q0, np.float64), np.asarray(q1, np.float64)
    dot = float(a @ b)
    if dot < 0:  # the shorter way round
        b, dot = -b, -dot
    if dot > 1 - 1e-9:
        out: np.ndarray = a + fraction * (b - a)
    else:
        angle = np.arccos(dot)
        out = (np.sin((1 - fraction) * angle) * a + np.sin(fraction * angle) * b) / np.sin(angle)
    unit: np.ndarray = out / np.linalg.norm(out)
    return unit


def pose_matrix(translation: ArrayLike, xyzw: ArrayLike) -> np.ndarray:
    """Return the ``(4, 4)`` pose ``[[R, t], [0, 1]]`` of a translation and a quaternion.

    Examples
    --------
    >>> pose_matrix([1.0, 2.0, 3.0], [0, 0, 0, 1])[:3, 3].tolist()
    [1.0, 2.0, 3.0]
    """
    pose = np.eye(4)
    pose[:3, :3] = quaternion_to_matrix(xyzw)
    pose[:3, 3] = np.asarray(translation, dtype=np.float64)
    return pose
