"""`rgbd_rbf.features.box`: the principal-axes box of a region, exact on known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import oriented_box, pca_box_extents
from rgbd_rbf.geometry.quaternions import quaternion_to_matrix


def _cuboid(size, rotation, centre):
    """A regular grid filling the box: its covariance is diagonal along the box axes."""
    axes = [np.linspace(-s / 2, s / 2, n) for s, n in zip(size, (13, 9, 5), strict=True)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    return pts @ rotation.T + centre


def test_box_of_a_turned_cuboid():
    rotation = quaternion_to_matrix([0.2, -0.4, 0.3, 0.8])
    size, centre = np.array([0.3, 0.2, 0.1]), np.array([0.5, -0.2, 1.4])
    box = oriented_box(_cuboid(size, rotation, centre))
    assert np.allclose(box.size, size, atol=1e-9)
    assert np.allclose(box.center, centre, atol=1e-9)
    assert np.allclose(np.abs(box.axes.T @ rotation), np.eye(3), atol=1e-9)  # same axes
    assert np.isclose(np.linalg.det(box.axes), 1.0)  # right-handed
    assert np.allclose(quaternion_to_matrix(box.quaternion()), box.axes)
    # the signature's size feature is the same box
    assert np.allclose(np.sort(box.size)[::-1], pca_box_extents(_cuboid(size, rotation, centre)))


def test_centroid_is_not_the_centre_and_signs_are_fixed():
    pts = _cuboid(np.array([0.4, 0.1, 0.05]), np.eye(3), np.zeros(3))
    lopsided = np.vstack([pts, np.repeat(pts[:1], 3000, axis=0)])  # points crowd on one side
    box = oriented_box(lopsided)
    assert not np.allclose(box.centroid, box.center, atol=0.01)
    assert np.allclose(box.center, 0, atol=1e-9)
    for k in (0, 1):
        assert box.axes[np.argmax(np.abs(box.axes[:, k])), k] > 0
    as_json = oriented_box(pts).to_dict()
    assert sorted(as_json) == ["center", "orientation_xyzw", "size"]


def test_bad_points():
    with pytest.raises(InputError, match=r"points must have shape \(N, 3\) in metres"):
        oriented_box(np.zeros((4, 2)))
    with pytest.raises(InputError, match=r"points hold no finite row"):
        oriented_box(np.full((3, 3), np.nan))
