"""`expit`: the background score's logistic function, bit for bit SciPy's."""

import numpy as np


def test_expit_has_scipys_bits():
    from scipy.special import expit as scipy_expit

    from rgbd_rbf.features._logistic import expit

    x = np.r_[np.random.default_rng(4).normal(0, 8, 20_000), np.linspace(-800, 800, 4001)]
    x = np.r_[x, np.nan, np.inf, -np.inf]
    np.testing.assert_array_equal(expit(x), scipy_expit(x))
