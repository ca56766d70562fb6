import colorsys

import numpy as np
import pytest

from rgbd_rbf.features.colour import circular_mean_hue, hsv_to_cartesian, rgb_to_hsv, wrap_angle


def test_rgb_to_hsv_matches_colorsys_on_random_colours():
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, size=(500, 3), dtype=np.uint8)
    rgb[:5] = [[0, 0, 0], [255, 255, 255], [7, 7, 7], [255, 0, 255], [0, 255, 0]]
    expected = np.array([colorsys.rgb_to_hsv(*(c / 255.0)) for c in rgb.astype(float)])
    expected[:, 0] *= 2 * np.pi
    got = rgb_to_hsv(rgb)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got[:, 0].min() >= 0 and got[:, 0].max() < 2 * np.pi


def test_rgb_to_hsv_keeps_leading_shape():
    assert rgb_to_hsv(np.zeros((4, 5, 3), np.uint8)).shape == (4, 5, 3)


def test_cartesian_puts_grey_on_the_axis_and_near_reds_near():
    hsv = rgb_to_hsv(np.array([[128, 128, 128], [200, 10, 20], [200, 20, 10]], np.uint8))
    cart = hsv_to_cartesian(hsv)
    np.testing.assert_allclose(cart[0], [0.0, 0.0, 128 / 255])
    # hues ≈ 357° and ≈ 3°: 354° apart as numbers, close as colours
    assert abs(np.rad2deg(hsv[1, 0] - hsv[2, 0])) > 350
    assert np.linalg.norm(cart[1] - cart[2]) < 0.11  # 2·s·sin(3.2°)


def test_circular_mean_wraps_350_and_10_to_0():
    mean, defined = circular_mean_hue(np.deg2rad([350.0, 10.0]), np.ones(2))
    assert defined
    assert mean == pytest.approx(0.0, abs=1e-12)


def test_circular_mean_ignores_grey_pixels():
    mean, defined = circular_mean_hue(np.deg2rad([120.0, 0.0, 0.0]), np.array([0.5, 0.0, 0.0]))
    assert defined
    assert np.rad2deg(mean) == pytest.approx(120.0)


@pytest.mark.parametrize(
    ("hue_deg", "sat"),
    [([0.0, 0.0], [0.0, 0.0]), ([0.0, 180.0], [1.0, 1.0]), ([0.0, 120.0, 240.0], [1.0, 1.0, 1.0])],
)
def test_circular_mean_undefined_is_zero_with_flag(hue_deg, sat):
    assert circular_mean_hue(np.deg2rad(hue_deg), np.array(sat)) == (0.0, False)


def test_wrap_angle_never_returns_two_pi():
    assert wrap_angle(-1e-17) == 0.0
    assert wrap_angle(2 * np.pi) == 0.0
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)
