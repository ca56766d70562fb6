"""The grid's neighbours are the reference's: `surface.nearest_samples`, ties and all."""

from itertools import permutations, product

import numpy as np
import pytest

import rgbd_rbf.features.surface as surface
from rgbd_rbf.features import _surface_neighbours as neighbours

K = surface.SURFACE_NEIGHBOURS


def _grid_nearest(P: np.ndarray) -> np.ndarray:
    """Each row's neighbours through `_grid` and `_nearest`, guessing as the kernel does."""
    S = np.ascontiguousarray(P.T, dtype=np.float64)
    m = S.shape[1]
    grid = neighbours.scratch(surface.SURFACE_SAMPLES)
    neighbours._grid(S, m, grid)
    near, dist = np.empty((m, K), np.int64), np.empty(K)
    guess = np.inf
    for i in range(m):
        guess = 1.5 * neighbours._nearest(S, i, grid, guess, dist, near[i])
    return near


def _stable_nearest(P: np.ndarray) -> np.ndarray:
    """Every distance sorted, stable: the definition both must meet."""
    gap = P[None, :, :] - P[:, None, :]
    d = gap[..., 0] ** 2 + gap[..., 1] ** 2 + gap[..., 2] ** 2
    return np.argsort(d, axis=1, kind="stable")[:, :K]


def _check(P: np.ndarray) -> None:
    P = np.asarray(P, np.float64)
    expected = _stable_nearest(P)
    np.testing.assert_array_equal(surface.nearest_samples(P), expected)
    np.testing.assert_array_equal(_grid_nearest(P), expected)


def _shell() -> np.ndarray:
    """A point, 36 points exactly as far from it (squared 50), then 36 three times as far."""
    pairs = {p for a, b in ((1, 7), (5, 5)) for p in permutations((a, b, 0))}
    ring = sorted({(sx * x, sy * y, sz * z) for x, y, z in pairs
                   for sx, sy, sz in product((1, -1), repeat=3)}, reverse=True)  # fmt: skip
    return np.vstack([[0.0, 0.0, 0.0], np.array(ring, float), 3 * np.array(ring, float)])


def test_the_kernel_repeats_the_neighbour_count():
    assert neighbours._NEIGHBOURS == surface.SURFACE_NEIGHBOURS


RNG = np.random.default_rng(5)
CASES = {
    "regular grid (ties everywhere)": np.stack(
        np.meshgrid(np.arange(20.0), np.arange(30.0), [0.0]), -1
    ).reshape(-1, 3),
    "cubic lattice": np.stack(np.meshgrid(*[np.arange(8.0)] * 3), -1).reshape(-1, 3)[:600],
    "shell of equal distances": _shell(),
    "duplicate points": np.repeat(RNG.normal(size=(40, 3)), 15, axis=0),
    "every point the same": np.ones((30, 3)),
    "17 points": RNG.normal(size=(17, 3)),
    "long thin line": np.c_[np.linspace(0, 100, 600), np.zeros(600), 1e-9 * np.arange(600)],
    "line with ties": np.c_[np.arange(600.0) % 97, np.zeros(600), np.zeros(600)],
    "very different scales": np.vstack(
        [1e-9 * RNG.normal(size=(500, 3)), 1e6 * RNG.normal(size=(100, 3))]
    ),
    "far from the origin": 1e7 + RNG.normal(size=(600, 3)) * 1e-3,
    "a cluster and outliers": np.vstack([RNG.normal(size=(590, 3)), 1e3 + np.eye(10, 3) * 50]),
    "quantised depth": np.round(RNG.normal(size=(600, 3)) * 20) / 20,
}


@pytest.mark.parametrize("name", list(CASES))
def test_the_grid_finds_the_reference_neighbours(name):
    _check(CASES[name])


def test_huge_coordinates_fall_back_to_one_cell():
    # the box's extent overflows, and distances too (inf ties, to the earlier sample; the
    # reference's tree search reports no neighbour there, so only the definition is checked)
    P = RNG.normal(size=(100, 3)) * 1e307
    with np.errstate(over="ignore", invalid="ignore"):
        np.testing.assert_array_equal(_grid_nearest(P), _stable_nearest(P))


@pytest.mark.real
def test_the_grid_finds_the_reference_neighbours_on_the_sample_objects():
    from rgbd_rbf.datasets import load_sample_manifest, load_samples

    objects, _ = load_samples(load_sample_manifest())
    tied = 0
    for o in objects:
        P = np.asarray(o.points, np.float64)
        P = P[np.isfinite(P).all(axis=1)]
        P = P[surface._spread(len(P), surface.SURFACE_SAMPLES)]
        _check(P)
        d = np.sort(((P[:, None] - P[None]) ** 2).sum(-1), axis=1)
        tied += bool((d[:, K - 1] == d[:, K]).any())
    assert tied > 40  # depth images tie often: the tie rule is exercised
