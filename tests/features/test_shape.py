"""`rgbd_rbf.features.shape`: the PCA of a region's positions."""

from __future__ import annotations

import numpy as np

from rgbd_rbf.features.shape import centred_axes, principal_axes


def test_centred_axes_are_the_principal_axes_and_the_centred_points():
    rng = np.random.default_rng(6)
    for n in (1, 2, 5, 300):
        points = rng.normal([0.2, 0.1, 1.0], [0.04, 0.02, 0.01], (n, 3))
        mean, centred, variances, axes = centred_axes(points)
        want_variances, want_axes = principal_axes(points)
        assert variances.tobytes() == want_variances.tobytes()
        assert axes.tobytes() == want_axes.tobytes()
        assert mean.tobytes() == points.mean(axis=0).tobytes()
        assert centred.tobytes() == (points - points.mean(axis=0)).tobytes()
