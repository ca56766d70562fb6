"""Surface cues: faces, arcs and domes told apart whatever the region's size."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import SURFACE_CUE_NAMES, surface_cues

RNG = np.random.default_rng(0)


def _plane(n: int = 40) -> np.ndarray:
    u, v = np.meshgrid(np.linspace(0, 0.2, n), np.linspace(0, 0.2, n))
    return np.c_[u.ravel(), v.ravel(), np.full(u.size, 1.0)]


def _box_corner(n: int = 30) -> np.ndarray:
    """Two faces of a box meeting at a right angle, seen from the corner."""
    a, h = np.meshgrid(np.linspace(0, 0.1, n), np.linspace(0, 0.1, n))
    left = np.c_[-a.ravel(), h.ravel(), 1 + a.ravel()]
    right = np.c_[a.ravel(), h.ravel(), 1 + a.ravel()]
    return np.vstack([left, right])


def _cylinder_side(radius: float = 0.05, n: int = 40) -> np.ndarray:
    t, h = np.meshgrid(np.linspace(-1.2, 1.2, n), np.linspace(0, 0.15, n))
    return np.c_[radius * np.sin(t.ravel()), h.ravel(), 1 - radius * np.cos(t.ravel())]


def _dome(radius: float = 0.05, n: int = 40) -> np.ndarray:
    t, p = np.meshgrid(np.linspace(-1.0, 1.0, n), np.linspace(-1.0, 1.0, n))
    x, y = np.sin(t) * np.cos(p), np.sin(p)
    z = -np.cos(t) * np.cos(p)
    return radius * np.c_[x.ravel(), y.ravel(), z.ravel()] + [0, 0, 1]


def test_names_match_the_cues() -> None:
    assert len(SURFACE_CUE_NAMES) == surface_cues(_plane()).shape[0] == 5


def test_a_plane_is_one_face_without_variation() -> None:
    mu2, mu3, share1, share2, variation = surface_cues(_plane())
    assert mu2 < 1e-9 and mu3 < 1e-9 and share1 == 1.0 and share2 == 0.0
    assert variation < 1e-9


def test_a_box_corner_is_two_faces() -> None:
    mu2, mu3, share1, share2, _ = surface_cues(_box_corner())
    assert share1 + share2 > 0.9 and min(share1, share2) > 0.35
    assert mu2 > 0.3 and mu3 < 0.01


def test_a_cylinder_turns_and_a_dome_turns_every_way() -> None:
    side, dome, corner = (
        surface_cues(_cylinder_side()),
        surface_cues(_dome()),
        surface_cues(_box_corner()),
    )
    assert side[2] < 0.5 and side[2] + side[3] < corner[2] + corner[3]
    assert side[1] < 0.01 < dome[1]


def test_the_cues_do_not_depend_on_size_or_position() -> None:
    points = _cylinder_side() + RNG.normal(0, 1e-4, (1600, 3))
    bigger = 3.0 * points + [0.5, -0.2, 2.0]
    np.testing.assert_allclose(surface_cues(bigger), surface_cues(points), atol=1e-9)


def test_non_finite_points_are_ignored() -> None:
    points = _plane()
    holed = np.vstack([points, np.full((5, 3), np.nan)])
    np.testing.assert_array_equal(surface_cues(holed), surface_cues(points))


@pytest.mark.parametrize(
    ("points", "message"),
    [(np.ones((20, 2)), r"\(N, 3\) points"), (np.ones((10, 3)), "at least 17 finite points")],
)
def test_bad_points_are_named(points: np.ndarray, message: str) -> None:
    with pytest.raises(InputError, match=message):
        surface_cues(points)
