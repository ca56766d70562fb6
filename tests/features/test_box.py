"""`rgbd_rbf.features.box`: the principal-axes box of a region, exact on known geometry."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import oriented_box, pca_box_extents, principal_axes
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


def _reference_box(points):
    """The plain box: finite rows selected, mean and PCA on them, extents down the columns."""
    pts = np.asarray(points, dtype=np.float64)
    pts = pts[np.isfinite(pts).all(axis=1)]
    centroid = pts.mean(axis=0)
    _, axes = principal_axes(pts)
    for k in (0, 1):
        if axes[np.argmax(np.abs(axes[:, k])), k] < 0:
            axes[:, k] = -axes[:, k]
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])
    projected = (pts - centroid) @ axes
    lo, hi = projected.min(axis=0), projected.max(axis=0)
    return centroid, centroid + axes @ ((lo + hi) / 2), axes, hi - lo


def _regions(seed):
    """Regions as the pipeline gives them (float32 rows) and in other layouts and sizes."""
    rng = np.random.default_rng(seed)
    for n in (1, 2, 3, 7, 64, 1000, 4097):
        pts = rng.normal([0.1, -0.2, 1.2], [0.05, 0.03, 0.01], (n, 3))
        yield pts.astype(np.float32)
        yield pts
        yield np.asfortranarray(pts)
        yield np.vstack([pts, pts])[::2]  # a strided view
        holed = pts.copy()
        holed[:: max(n // 3, 1), 1] = np.nan  # some rows left out
        if np.isfinite(holed).all(axis=1).any():
            yield holed
    yield np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0]])  # flat: zero extents, signed zeros
    yield np.array([[0.0, 0.0, 0.0], [-0.0, 0.0, -0.0], [0.0, -0.0, 0.0]])
    yield _cuboid(np.array([0.3, 0.2, 0.0]), np.eye(3), np.zeros(3))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_box_is_the_plain_computation_bit_for_bit(seed):
    for points in _regions(seed):
        before = points.copy()
        box = oriented_box(points)
        for got, want in zip(
            (box.centroid, box.center, box.axes, box.size), _reference_box(points), strict=True
        ):
            assert got.tobytes() == want.tobytes()
        assert np.array_equal(points, before, equal_nan=True)  # the input is left alone


def test_extents_keep_the_columns_order_for_zeros_and_nan():
    from rgbd_rbf.features.box import _extents

    cases = [
        np.array([[0.0, -0.0, 1.0], [-0.0, 0.0, 2.0], [0.5, 0.0, -1.0]]),
        np.array([[-0.0, 0.0, 0.0], [0.0, -0.0, -0.0]]),
        np.array([[np.nan, 1.0, 2.0], [1.0, np.nan, 3.0]]),
        np.random.default_rng(3).normal(size=(500, 3)),
    ]
    rng = np.random.default_rng(4)
    for _ in range(200):  # zeros of both signs at the extremes: a row-wise min often differs
        p = np.abs(rng.normal(size=(int(rng.integers(3, 300)), 3)))
        zero = rng.random(p.shape) < 0.3
        p[zero] = 0.0
        p[zero & (rng.random(p.shape) < 0.5)] = -0.0
        cases += [p, -p]
    for projected in cases:
        lo, hi = _extents(projected)
        assert lo.tobytes() == projected.min(axis=0).tobytes()
        assert hi.tobytes() == projected.max(axis=0).tobytes()
