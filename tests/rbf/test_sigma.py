"""estimate_sigma, eq. (5), against a brute-force n×n reference."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.rbf import estimate_sigma


def _brute_force(X, coef):
    P = np.unique(X, axis=0)
    d = np.sqrt(((P[:, None] - P[None]) ** 2).sum(axis=2))
    np.fill_diagonal(d, np.inf)
    return coef * 0.5 * d.min(axis=1).max()


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("d", [1, 3, 5])
def test_matches_brute_force(seed, d):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(int(rng.integers(2, 200)), d)) * rng.uniform(0.1, 50, size=d)
    coef = float(rng.uniform(0.2, 8.0))
    assert estimate_sigma(X, coef) == pytest.approx(_brute_force(X, coef), rel=1e-12)


def test_exact_small_case():
    X = np.array([[0.0, 0.0], [3.0, 4.0], [3.0, 4.0], [0.0, 1.0]])
    # distinct: (0,0),(0,1),(3,4): nearest distances 1, 1, sqrt(9+9)
    assert estimate_sigma(X, 2.1) == pytest.approx(2.1 * 0.5 * np.sqrt(18.0))


def test_duplicates_are_ignored_not_zero():
    X = np.repeat(np.array([[0.0], [2.0]]), 5, axis=0)  # repeated frames
    assert estimate_sigma(X, 1.0) == 1.0


def test_single_distinct_point_uses_fallback():
    X = np.array([[1.0, 2.0], [1.0, 2.0]])
    assert estimate_sigma(X, 2.1, single=0.25) == 0.25


@pytest.mark.parametrize(
    ("X", "coef", "match"),
    [
        ([[1.0, 2.0]], 2.1, r"at least two distinct points; got 1 distinct point \(one sample\)"),
        ([[1.0], [1.0]], 2.1, r"pass single=<sigma> or give more samples"),
        ([[0.0], [1.0]], 0.0, r"coef \(the sigma coefficient\) must be a finite number > 0; got 0"),
        ([[0.0], [1.0]], -1.0, r"must be a finite number > 0; got -1\.0"),
        ([[0.0], [np.inf]], 2.1, r"X contains NaN or infinity"),
        (np.empty((0, 3)), 2.1, r"non-empty 2-D array .* got shape \(0, 3\)"),
        ([[0.0], [5e-324]], 1.0, r"eq\. \(5\) gave sigma = 0\.0"),
    ],
)
def test_bad_input_raises(X, coef, match):
    with pytest.raises(InputError, match=match):
        estimate_sigma(X, coef)
