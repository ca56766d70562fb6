"""The relative rule: drop a label that is far less typical than the best one.

Not in the paper. A class ``c`` is kept when its *normalised* nonconformity
``r_c = nonconformity_c / threshold_c`` is ``<= 1`` (the class's own test) **and**
``r_c <= margin * min_k r_k``. Every class's networks, thresholds and nonconformity still
depend on that class's samples only; the relative rule makes the *set* depend on which other
classes exist (a label may be dropped because a much better class is present).

``relative_margin="auto"`` calibrates the margin on the same cross-fitted calibration scores
as the thresholds. For each calibration sample of class ``c`` its ``r_c`` comes from the
networks of ``c`` trained without that sample's fold, and every other class's ``r_k`` from
that class's final networks, trained on their own samples, which never contain it. The ratio
``rho = r_c / min_k r_k`` (``>= 1``) is then a held-out score of "how far from the best the
true class falls", and the margin is its ``ceil((n + 1)(1 - RELATIVE_ALPHA))``-th smallest
value over the ``n`` calibration samples of every class (split conformal, same assumptions
and limits as the thresholds, see `rgbd_rbf.classify._calibrate`). By the union bound the
true label is lost with probability at most ``(1 - coverage) + RELATIVE_ALPHA``.
"""

from __future__ import annotations

import math

import numpy as np

from ._calibrate import conformal_threshold

__all__ = ["RELATIVE_ALPHA", "auto_margin", "normalised", "relative_keep"]

# Miscoverage spent on the relative rule by relative_margin="auto": small next to the
# usual 1 - coverage = 0.05, so that the margin only removes labels far from the best.
RELATIVE_ALPHA = 0.01


def normalised(nonconformity: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """Return ``r = nonconformity / threshold`` per class, ``(n, K)`` float64 (``<= 1`` = kept).

    A threshold of 0 keeps only a nonconformity of 0 (``r = 0``), anything else gets
    ``r = inf``; an infinite threshold gives ``r = 0`` (the class accepts everything).

    Examples
    --------
    >>> normalised(np.array([[1.0, 0.0, 2.0]]), np.array([2.0, 0.0, 0.0])).tolist()
    [[0.5, 0.0, inf]]
    """
    thr = np.broadcast_to(thresholds, nonconformity.shape)
    r: np.ndarray
    with np.errstate(divide="ignore", invalid="ignore"):
        r = nonconformity / thr
    zero = thr == 0
    if zero.any():
        r = np.where(zero, np.where(nonconformity <= 0, 0.0, np.inf), r)
    return r


def relative_keep(r: np.ndarray, margin: float) -> np.ndarray:
    """Return which classes survive the margin: ``r_c <= margin * min_k r_k``, ``(n, K)`` bool.

    Examples
    --------
    >>> relative_keep(np.array([[0.2, 0.3, 0.5]]), 2.0).tolist()
    [[True, True, False]]
    """
    keep: np.ndarray = r <= margin * r.min(axis=1, keepdims=True)
    return keep


def ratios(r_own: np.ndarray, r_all: np.ndarray, own: np.ndarray) -> np.ndarray:
    """Return ``rho = r_own / min_k r_k`` per calibration sample, ``(n,)`` float64 ``>= 1``.

    Parameters
    ----------
    r_own : (n,) float64
        Cross-fitted normalised nonconformity of each sample's own class.
    r_all : (n, K) float64
        Normalised nonconformity of every class (column ``own[i]`` is replaced by ``r_own``).
    own : (n,) int
        Column of each sample's class.

    Examples
    --------
    >>> ratios(np.array([0.4, 0.0]), np.array([[9.0, 0.2], [1.0, 0.0]]), np.array([0, 1])).tolist()
    [2.0, 1.0]
    """
    r = r_all.copy()
    r[np.arange(len(own)), own] = r_own
    best = r.min(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = r_own / best
    # the own class is the best (0/0 included): ratio 1; a best of exactly 0 elsewhere: inf
    return np.where(r_own <= best, 1.0, rho)


def auto_margin(rho: np.ndarray) -> float:
    """Return the margin: the conformal ``1 - RELATIVE_ALPHA`` quantile of the ratios.

    With too few ratios for that rank the largest one is used; an infinite result switches
    the rule off (every label within its own threshold is kept).

    Examples
    --------
    >>> auto_margin(np.linspace(1.0, 2.0, 101))  # ceil(102 * 0.99) = 101st: the largest
    2.0
    >>> auto_margin(np.linspace(1.0, 2.0, 201))  # ceil(202 * 0.99) = 200th smallest
    1.995
    """
    margin, _ = conformal_threshold(rho, 1.0 - RELATIVE_ALPHA)
    return margin if math.isfinite(margin) else math.inf
