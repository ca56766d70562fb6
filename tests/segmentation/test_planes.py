import numpy as np
import pytest

from rgbd_rbf.errors import InputError, NoPlaneFoundError
from rgbd_rbf.segmentation import (
    PlaneFit,
    fit_plane_ransac,
    floor_mask,
    plane_inliers,
    refine_plane,
)
from rgbd_rbf.segmentation._ransac import DEFAULTS, fit_params, refine_params


def test_floor_mask_keeps_what_stands_above_the_band():
    pts = np.array([[0, 0, -0.05], [0, 0, 0.009], [0, 0, 0.011], [np.nan] * 3])
    np.testing.assert_array_equal(floor_mask(pts, 0.0, 0.01), [True, True, False, False])
    np.testing.assert_array_equal(floor_mask(pts[:, ::-1], 0.0, up_axis=0)[:3], [1, 1, 0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tolerance": -1.0}, "tolerance must be a non-negative"),
        ({"up_axis": 3}, "up_axis must be 0, 1 or 2"),
    ],
)
def test_floor_mask_rejects_bad_parameters(kwargs, match):
    with pytest.raises(InputError, match=match):
        floor_mask(np.zeros((1, 3)), 0.0, **kwargs)


def test_floor_mask_rejects_points_of_the_wrong_shape():
    with pytest.raises(InputError, match="points_robot must be"):
        floor_mask(np.zeros((2, 2)), 0.0)


def _tilted_table(n=3000, outliers=600, seed=0):
    """A plane z = 1 + 0.2 x − 0.1 y with boxes of outliers above it."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-0.5, 0.5, (n, 2))
    plane = np.c_[xy, 1.0 + 0.2 * xy[:, 0] - 0.1 * xy[:, 1]]
    above = plane[:outliers] - np.array([0.0, 0.0, rng.uniform(0.05, 0.3)])
    return np.vstack([plane, above, np.full((5, 3), np.nan)]), n


def test_fit_plane_ransac_recovers_an_exact_plane_among_outliers():
    pts, n = _tilted_table()
    fit = fit_plane_ransac(pts)
    expected = np.array([0.2, -0.1, -1.0]) / np.linalg.norm([0.2, -0.1, -1.0])
    np.testing.assert_allclose(fit.normal, expected, atol=1e-6)
    np.testing.assert_allclose(fit.offset, 1.0 / np.linalg.norm([0.2, -0.1, -1.0]), atol=1e-6)
    assert fit.inliers[:n].all() and not fit.inliers[n:].any()
    assert fit.inlier_fraction == pytest.approx(n / (n + 600))
    # the camera (origin) is on the positive side, points above the table positive
    assert fit.offset > 0 and (fit.signed_distance(pts[n : n + 600]) > 0).all()


def test_fit_plane_ransac_is_reproducible_for_a_seed():
    pts, _ = _tilted_table()
    noisy = pts + np.random.default_rng(1).normal(0, 0.003, pts.shape)
    a, b = fit_plane_ransac(noisy, random_state=3), fit_plane_ransac(noisy, random_state=3)
    np.testing.assert_array_equal(a.normal, b.normal)
    np.testing.assert_array_equal(a.inliers, b.inliers)


def test_fit_plane_ransac_keeps_the_organized_shape():
    pts, _ = _tilted_table(n=3000, outliers=0)
    fit = fit_plane_ransac(pts[:3000].reshape(30, 100, 3))
    assert fit.inliers.shape == (30, 100) and fit.inliers.all()


def test_fit_plane_ransac_reports_a_scene_without_a_dominant_plane():
    blob = np.random.default_rng(0).uniform(0, 1, (2000, 3))
    with pytest.raises(NoPlaneFoundError, match="no dominant plane: the best plane holds"):
        fit_plane_ransac(blob, min_inlier_fraction=0.3)


@pytest.mark.parametrize(
    ("pts", "match"),
    [
        (np.full((10, 3), np.nan), r"only 0 finite points"),
        (np.zeros((10, 3)), r"sampled points are degenerate"),
    ],
)
def test_fit_plane_ransac_needs_three_distinct_points(pts, match):
    with pytest.raises(NoPlaneFoundError, match=match):
        fit_plane_ransac(pts)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"distance": 0.0}, "distance must be a positive"),
        ({"n_iter": 0}, "n_iter must be a positive integer"),
        ({"max_samples": 2}, "max_samples must be an integer ≥ 3"),
        ({"min_inlier_fraction": 1.5}, r"min_inlier_fraction must be in \[0, 1\]"),
    ],
)
def test_fit_plane_ransac_rejects_bad_parameters(kwargs, match):
    with pytest.raises(InputError, match=match):
        fit_plane_ransac(np.random.default_rng(0).normal(size=(10, 3)), **kwargs)


def test_fit_plane_ransac_rejects_points_of_the_wrong_shape():
    with pytest.raises(InputError, match=r"points must be an \(N, 3\) or \(H, W, 3\)"):
        fit_plane_ransac(np.zeros(3))


def test_refine_plane_reuses_a_plane_that_still_fits():
    pts, n = _tilted_table()
    first = fit_plane_ransac(pts)
    again = refine_plane(pts + np.array([0.0, 0.0, 0.003]), first)
    assert again.normal is first.normal and again.inliers[:n].all()


def test_refine_plane_refits_when_the_plane_moved():
    pts, _ = _tilted_table()
    first = fit_plane_ransac(pts)
    moved = pts + np.array([0.0, 0.0, 0.2])
    again = refine_plane(moved, first)
    assert again.normal is not first.normal
    np.testing.assert_allclose(again.normal, first.normal, atol=1e-6)
    assert again.offset == pytest.approx(first.offset + 0.2 * abs(first.normal[2]), abs=1e-6)


def test_plane_inliers_measures_distance_to_the_plane():
    plane = PlaneFit(np.array([0.0, 0.0, -1.0]), 1.0, np.ones(1, bool), 1.0)
    mask = plane_inliers(np.array([[0, 0, 0.995], [0, 0, 1.02], [np.nan] * 3]), plane, 0.01)
    np.testing.assert_array_equal(mask, [True, False, False])


# ------------------------------------------------------------------------------------------


def test_a_sparse_cloud_is_sampled_from_its_finite_points():
    pts, n = _tilted_table()
    sparse = np.full((200_000, 3), np.nan)
    sparse[:: 200_000 // len(pts)][: len(pts)] = pts  # 2 % finite: rejection sampling gives up
    fit = fit_plane_ransac(sparse)
    expected = np.array([0.2, -0.1, -1.0]) / np.linalg.norm([0.2, -0.1, -1.0])
    np.testing.assert_allclose(fit.normal, expected, atol=1e-6)
    assert fit.inliers.sum() == n


def test_plane_params_without_a_full_pass_match_fit_plane_ransac():
    pts, _ = _tilted_table()
    pts32 = pts.astype(np.float32)
    normal, offset = fit_params(pts32, DEFAULTS, np.random.default_rng(0))
    fit = fit_plane_ransac(pts32)
    np.testing.assert_array_equal(normal, fit.normal)
    assert offset == fit.offset
    again = refine_params(pts32, fit, DEFAULTS, np.random.default_rng(0))
    assert again[0] is fit.normal and again[2]


def test_the_ransac_defaults_are_those_of_every_plane_fit():
    import inspect

    from rgbd_rbf.segmentation import remove_support_plane

    for func in (fit_plane_ransac, refine_plane, remove_support_plane):
        params = inspect.signature(func).parameters
        for name in ("distance", "n_iter", "max_samples", "min_inlier_fraction"):
            assert params[name].default == getattr(DEFAULTS, name), (func.__name__, name)
    assert inspect.signature(refine_plane).parameters["keep_fraction"].default == 0.8
    assert (DEFAULTS.distance, DEFAULTS.n_iter, DEFAULTS.max_samples) == (0.01, 100, 4000)
