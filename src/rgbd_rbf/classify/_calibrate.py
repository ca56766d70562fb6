"""Calibrated coverage: cross-fitted nonconformity scores and split-conformal thresholds.

The argument (split conformal prediction; Vovk et al. 2005, Angelopoulos & Bates 2021): if
the ``n`` calibration scores of a class and a new object's score of that class are
exchangeable, the ``ceil((n + 1)(1 - alpha))``-th smallest calibration score ``t`` satisfies
``P(score_new <= t) >= 1 - alpha``. Here the scores come from *cross-fitting* — each fold of
calibration groups is scored by networks trained on the class's other groups — and the
final networks are trained on every sample, which is the cross-conformal / CV+ setting: its
guarantee is weaker (about ``1 - 2 alpha`` in the worst case, Barber et al. 2021). And
exchangeability does not hold across viewpoints: a camera elevation absent from training is
not exchangeable with the calibration groups, so the achieved coverage must be measured.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = [
    "SCALE_QUANTILE",
    "class_balanced_quantile",
    "class_scale",
    "conformal_threshold",
    "cross_fit_folds",
]

# Each class's calibration scores are divided by their 90th percentile before pooling, so
# that one pooled threshold means "this far out, in units of the class's own spread".
SCALE_QUANTILE = 0.9


def class_balanced_quantile(parts: list[np.ndarray], level: float) -> float:
    """Return the ``level`` quantile of the pooled scores, each class weighing the same.

    The smallest score ``t`` such that the classes' mean share of scores ``<= t`` reaches
    ``level`` (the inverted empirical distribution, each of class ``k``'s ``n_k`` scores
    weighing ``1 / (K n_k)``); ``inf`` when no class has a score.

    Parameters
    ----------
    parts : list of (n_k,) float64
        The scores of each class (empty ones are skipped).
    level : float in (0, 1)

    Examples
    --------
    >>> class_balanced_quantile([np.array([1.0, 2.0]), np.array([10.0])], 0.25)
    1.0
    >>> class_balanced_quantile([np.array([1.0, 2.0]), np.array([10.0])], 0.5)
    2.0
    """
    kept = [np.asarray(p, dtype=np.float64).ravel() for p in parts if len(p)]
    if not kept:
        return math.inf
    scores = np.concatenate(kept)
    weights = np.concatenate([np.full(len(p), 1.0 / (len(kept) * len(p))) for p in kept])
    order = np.argsort(scores, kind="stable")
    reached = np.cumsum(weights[order]) >= level - 1e-12  # 1e-12: sums of exact shares
    return float(scores[order][np.argmax(reached)])


def conformal_threshold(scores: np.ndarray, coverage: float) -> tuple[float, bool]:
    """Return the ``ceil((n + 1) coverage)``-th smallest score and whether it exists.

    Parameters
    ----------
    scores : (n,) float64
        Nonconformity scores of calibration objects (smaller = more typical).
    coverage : float in (0, 1)

    Returns
    -------
    threshold : float
        That order statistic; when ``ceil((n + 1) coverage) > n`` (too few scores for the
        guarantee) the largest score instead.
    exact : bool
        False in that second case.

    Examples
    --------
    >>> conformal_threshold(np.array([0.1, 0.4, 0.2, 0.3]), 0.6)  # ceil(5 * 0.6) = 3rd
    (0.3, True)
    >>> conformal_threshold(np.array([0.1, 0.2]), 0.9)  # ceil(3 * 0.9) = 3 > 2
    (0.2, False)
    """
    s = np.sort(np.asarray(scores, dtype=np.float64).ravel())
    if s.size == 0:
        raise InputError("coverage calibration needs at least one calibration score; got 0")
    rank = math.ceil((s.size + 1) * coverage - 1e-9)  # 1e-9: (n+1)·q exact in decimals
    if rank > s.size:
        return float(s[-1]), False
    return float(s[max(rank, 1) - 1]), True


def cross_fit_folds(groups: np.ndarray | None, n_samples: int, n_folds: int) -> list[np.ndarray]:
    """Split one class's samples into folds of whole calibration groups, ``(n,)`` bool masks.

    Parameters
    ----------
    groups : (n_samples,) array or None
        Calibration group of each sample of the class (video, scene, physical object,
        block of frames). Whole groups go to one fold: the sorted distinct groups are cut
        into ``min(n_folds, n_groups)`` contiguous chunks.
    n_samples : int, ≥ 2
    n_folds : int, ≥ 2

    Returns
    -------
    list of (n_samples,) bool
        Held-out mask of each fold. With fewer than two groups (or ``groups=None``) the
        samples are cut into contiguous blocks in the order given instead — neighbouring
        frames stay together, but the scores are then only as honest as that order.

    Examples
    --------
    >>> [m.tolist() for m in cross_fit_folds(np.array(["a", "b", "a"]), 3, 5)]
    [[True, False, True], [False, True, False]]
    >>> [m.nonzero()[0].tolist() for m in cross_fit_folds(None, 4, 2)]
    [[0, 1], [2, 3]]
    """
    if groups is not None:
        names = np.unique(groups)
        if len(names) >= 2:
            chunks = np.array_split(names, min(n_folds, len(names)))
            return [np.isin(groups, chunk) for chunk in chunks]
    blocks = np.array_split(np.arange(n_samples), min(n_folds, n_samples))
    masks = []
    for block in blocks:
        mask = np.zeros(n_samples, dtype=bool)
        mask[block] = True
        masks.append(mask)
    return masks


def class_scale(scores: np.ndarray) -> float:
    """Return the class's normalising scale: its ``SCALE_QUANTILE`` score (1 if that is 0).

    Examples
    --------
    >>> class_scale(np.arange(11.0))
    9.0
    """
    q = float(np.quantile(scores, SCALE_QUANTILE))
    return q if q > 0.0 and math.isfinite(q) else 1.0


def pooled_threshold(
    scores: list[np.ndarray], coverage: float | None, *, raw: bool = False
) -> tuple[float, bool]:
    """Threshold on the pooled scores of the first fit's classes, and exactness.

    Each class's scores are divided by their `class_scale` before pooling (``"pooled"``
    calibration), or pooled as they are with ``raw=True`` (``"global"``: one distance for
    every class); NaN when uncalibrated (``coverage=None``).

    Examples
    --------
    >>> pooled_threshold([np.arange(11.0), 2 * np.arange(11.0)], 0.5)
    (0.5555555555555556, True)
    >>> pooled_threshold([np.arange(11.0), 2 * np.arange(11.0)], 0.5, raw=True)
    (7.0, True)
    """
    if coverage is None:
        return math.nan, False
    pooled = np.concatenate([s if raw else s / class_scale(s) for s in scores])
    return conformal_threshold(pooled, coverage)
