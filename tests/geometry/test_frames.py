import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.geometry import transform_points


def _rigid(angle=0.3, t=(0.1, -0.2, 0.5)):
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    m[:3, 3] = t
    return m


def test_transform_points_rotates_then_translates_and_keeps_float32_and_nan():
    pts = np.array([[[1.0, 0.0, 0.0], [np.nan, np.nan, np.nan]]], np.float32)
    out = transform_points(pts, _rigid(np.pi / 2))
    assert out.dtype == np.float32 and out.shape == pts.shape
    np.testing.assert_allclose(out[0, 0], [0.1, 0.8, 0.5], atol=1e-6)
    assert np.isnan(out[0, 1]).all()


def test_transform_points_round_trip_with_the_inverse():
    m = _rigid()
    pts = np.random.default_rng(0).normal(size=(10, 3))
    np.testing.assert_allclose(transform_points(transform_points(pts, m), np.linalg.inv(m)), pts)


@pytest.mark.parametrize(
    ("matrix", "match"),
    [
        (np.eye(3), r"finite 4×4 homogeneous transform; got shape \(3, 3\)"),
        (np.diag([1.0, 1.0, 1.0, 2.0]), r"last row must be \[0, 0, 0, 1\]"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), r"must be a rotation"),
        (np.diag([-1.0, 1.0, 1.0, 1.0]), r"det -1"),
    ],
)
def test_transform_points_rejects_non_rigid_matrices(matrix, match):
    with pytest.raises(InputError, match=match):
        transform_points(np.zeros((1, 3)), matrix)


def test_transform_points_rejects_points_of_the_wrong_shape():
    with pytest.raises(InputError, match=r"points must be an \(\.\.\., 3\) array"):
        transform_points(np.zeros((4, 2)), np.eye(4))
