"""The RANSAC plane fit as first written, for testing `_ransac.fit_params` against (private).

Same draws in the same order; the candidates' normals are gathered by a boolean index, the
inliers gathered twice and centred into a new array.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.errors import NoPlaneFoundError
from rgbd_rbf.segmentation._ransac import (
    _PREEMPT_KEEP,
    _PREEMPT_POINTS,
    RansacSettings,
    _lstsq_plane,
    _oriented,
    _refit_on_frame,
    _score_candidates,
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
    normal, offset = _best_candidate_reference(sample, distance, settings.n_iter, rng)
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


def _best_candidate_reference(
    sample: NDArray[np.float64], distance: float, n_iter: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64] | None, float]:
    """`_ransac._best_candidate` as first written."""
    tri = sample[rng.integers(0, len(sample), (n_iter, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12
    if not ok.any():
        return None, 0.0
    normals = normals[ok] / norms[ok, None]
    offsets = -np.einsum("ij,ij->i", normals, tri[ok, 0])
    if len(sample) > _PREEMPT_POINTS and len(normals) > _PREEMPT_KEEP:
        first = _score_candidates(sample[:_PREEMPT_POINTS], normals, offsets, distance)
        keep = np.sort(np.argsort(-first, kind="stable")[:_PREEMPT_KEEP])
        normals, offsets = normals[keep], offsets[keep]
    scores = _score_candidates(sample, normals, offsets, distance)
    best = int(np.argmax(scores))
    return normals[best], float(offsets[best])
