"""Bugmann's width rule, eq. (5): half the largest nearest-neighbour distance, × a coefficient."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["SIGMA_RULES", "estimate_sigma"]


def _distinct_points(X: Any) -> np.ndarray:
    """Return the distinct rows of ``X`` as a finite ``(n, d)`` float64 array."""
    X = np.asarray(X, dtype=np.float64)
    if X.ndim != 2 or len(X) == 0:
        raise InputError(f"X must be a non-empty 2-D array (n_points, n_dims); got shape {X.shape}")
    if not np.isfinite(X).all():
        raise InputError("X contains NaN or infinity; remove or impute those rows first")
    return np.unique(X, axis=0)


SIGMA_RULES = ("max-nn", "median-nn")


def estimate_sigma(
    X: Any, coef: float = 2.1, *, single: float | None = None, rule: str = "max-nn"
) -> float:
    """Width of the Gaussians of one class's network, eq. (5) scaled by ``coef``.

    ``sigma = coef × ½ × max_i min_{j≠i} ||p_i − p_j||`` over the class's training points,
    with nearest neighbours found by a KD-tree (no n×n matrix). ``rule="median-nn"`` takes
    the median instead of the largest nearest-neighbour distance (not the paper's rule: a
    typical spacing, which ignores one isolated sample but shrinks with dense, near-duplicate
    views).

    Duplicate points: exact repeats (say the same frame stored twice) are counted once, so
    every point's nearest neighbour is its nearest *distinct* point and a class holding
    repeated frames does not get a zero width.

    Parameters
    ----------
    X : (n_points, n_dims) array-like of float
        The class's training points (one feature group), finite.
    coef : float, default 2.1
        The paper's sigma coefficient (Table III), > 0.
    single : float or None, default None
        Width returned as is (in the units of ``X``, not multiplied by ``coef``) when the
        points hold fewer than two distinct rows, where eq. (5) is undefined. ``None`` raises
        an `InputError` instead.
    rule : {"max-nn", "median-nn"}, default "max-nn"
        ``"max-nn"`` is eq. (5).

    Returns
    -------
    float
        sigma, > 0 and finite, in the units of ``X``.

    Raises
    ------
    InputError
        ``coef`` is not > 0; ``X`` is empty or not finite; one distinct point and no
        ``single``; or the distances underflow to 0.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [4.0, 0.0]])
    >>> estimate_sigma(X, coef=1.0)  # nearest distinct neighbours: 1, 1, 3 -> ½ × 3
    1.5
    """
    if not (isinstance(coef, int | float | np.floating | np.integer) and 0 < coef < math.inf):
        raise InputError(f"coef (the sigma coefficient) must be a finite number > 0; got {coef!r}")
    if rule not in SIGMA_RULES:
        raise InputError(f"rule must be one of {SIGMA_RULES}; got {rule!r}")
    points = _distinct_points(X)
    if len(points) < 2:
        if single is None:
            raise InputError(
                f"eq. (5) needs at least two distinct points; got {len(points)} distinct point "
                "(one sample): pass single=<sigma> or give more samples"
            )
        return float(single)
    from scipy.spatial import cKDTree  # training only: predicting a saved model needs no SciPy

    distances, _ = cKDTree(points).query(points, k=2)
    nearest = distances[:, 1]
    spacing = nearest.max() if rule == "max-nn" else np.median(nearest)
    sigma = float(coef) * 0.5 * float(spacing)
    if not (sigma > 0.0 and math.isfinite(sigma)):
        raise InputError(f"eq. (5) gave sigma = {sigma!r}; the points are too close to resolve")
    return sigma
