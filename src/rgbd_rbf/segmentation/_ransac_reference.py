"""The RANSAC plane fit as first written, for testing `_ransac.fit_params` against (private).

Same draws in the same order; the inliers are gathered twice and centred into a new array.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.errors import NoPlaneFoundError
from rgbd_rbf.segmentation._ransac import (
    RansacSettings,
    _best_candidate,
    _lstsq_plane,
    _oriented,
    _refit_on_frame,
    _subsample,
)

__all__ = ["fit_params_reference"]


def fit_params_reference(
    pts: NDArray[np.float32], settings: RansacSettings, rng: np.random.Generator
) -> tuple[NDArray[np.float64], float]:
    """`_ransac.fit_params`, step by step: ``(normal (3,), offset)``, oriented.

    Examples
    --------
    >>> from rgbd_rbf.segmentation._ransac import DEFAULTS
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> n, d = fit_params_reference(table.astype(np.float32), DEFAULTS, np.random.default_rng(0))
    >>> np.round(n, 6) + 0.0, round(d, 6)
    (array([ 0.,  0., -1.]), 1.0)
    """
    distance = settings.distance
    sample = _subsample(pts, settings.max_samples, rng)
    normal, offset = _best_candidate(sample, distance, settings.n_iter, rng)
    if normal is None:
        raise NoPlaneFoundError(f"no plane found: the {len(sample)} sampled points are degenerate")
    near = np.abs(sample @ normal + offset) <= distance
    if near.mean() < settings.min_inlier_fraction:
        raise NoPlaneFoundError(
            f"no dominant plane: the best plane holds {near.mean():.1%} of the sampled points, "
            f"below min_inlier_fraction={settings.min_inlier_fraction}"
        )
    normal, offset = _lstsq_plane(sample[near])
    return _oriented(*_refit_on_frame(pts, normal, offset, distance, sample[near].mean(axis=0)))
