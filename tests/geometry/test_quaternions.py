"""`rgbd_rbf.geometry.quaternions`: quaternions ↔ matrices, slerp, poses."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.geometry.quaternions import (
    matrix_to_quaternion,
    pose_matrix,
    quaternion_to_matrix,
    slerp,
)


def _random_rotations(n: int, seed: int = 0) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(n, 4))
    return np.array([quaternion_to_matrix(v) for v in q])


def test_round_trip_and_orthonormal():
    for r in _random_rotations(200):
        assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
        q = matrix_to_quaternion(r)
        assert q[3] >= 0 and np.isclose(np.linalg.norm(q), 1.0)
        assert np.allclose(quaternion_to_matrix(q), r, atol=1e-12)


def test_half_turns_use_the_off_diagonal_branches():
    for axis in np.eye(3):
        r = 2 * np.outer(axis, axis) - np.eye(3)  # 180° about the axis: trace -1
        assert np.allclose(np.abs(matrix_to_quaternion(r)[:3]), axis)


def test_slerp_is_the_rotation_by_a_fraction_of_the_angle():
    q0, q1 = [0, 0, 0, 1.0], [0, 0, np.sin(0.6), np.cos(0.6)]  # 1.2 rad about z
    mid = quaternion_to_matrix(slerp(q0, q1, 0.25))
    assert np.isclose(np.arctan2(mid[1, 0], mid[0, 0]), 0.3)
    assert np.allclose(slerp(q0, np.negative(q1), 0.25), slerp(q0, q1, 0.25))  # shorter way


def test_pose_and_bad_quaternion():
    pose = pose_matrix([1, 2, 3], [0, 0, 0, 2.0])  # normalised
    assert np.allclose(pose, np.r_[np.c_[np.eye(3), [1, 2, 3]], [[0, 0, 0, 1]]])
    with pytest.raises(InputError, match=r"a quaternion must be 4 finite numbers"):
        quaternion_to_matrix([0, 0, 0, 0])
    with pytest.raises(InputError, match=r"a quaternion must be 4 finite numbers"):
        quaternion_to_matrix([0, 0, np.nan, 1])
