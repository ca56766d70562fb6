"""Split-conformal label sets on top of any classifier with ``predict_proba``.

A calibration part is held out of the training data (by whole groups — physical objects or
videos — where the data has them, since neighbouring frames are near-duplicates, else at
random). The nonconformity of a calibration object is ``1 - p(true class)``; the threshold is
the finite-sample quantile, the ``ceil((n + 1)(1 - alpha))``-th smallest of the ``n`` scores,
and a test object's set holds every class whose score is at most that threshold. Then
``P(true label in set) >= 1 - alpha`` when calibration and test objects are exchangeable
(Vovk et al.; Angelopoulos & Bates, "A gentle introduction to conformal prediction", 2021).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from sklearn.base import clone

from rgbd_rbf.errors import InputError

__all__ = [
    "FoldConformalClassifier",
    "SplitConformalClassifier",
    "calibration_split",
    "conformal_quantile",
]


def conformal_quantile(scores: np.ndarray, alpha: float) -> float:
    """Return the ``ceil((n + 1)(1 - alpha))``-th smallest score (``inf`` past ``n``).

    Parameters
    ----------
    scores : (n,) float
        Nonconformity scores of the calibration objects.
    alpha : float in (0, 1)
        Miscoverage level.

    Raises
    ------
    InputError
        If ``alpha`` is outside (0, 1) or ``scores`` is empty.

    Examples
    --------
    >>> conformal_quantile(np.array([0.1, 0.4, 0.2, 0.3]), 0.4)  # ceil(5 * 0.6) = 3rd
    0.3
    >>> conformal_quantile(np.array([0.1, 0.2]), 0.1)  # ceil(3 * 0.9) = 3 > 2
    inf
    """
    if not 0.0 < alpha < 1.0:
        raise InputError(f"alpha must be in (0, 1); got {alpha}")
    s = np.sort(np.asarray(scores, dtype=float).ravel())
    if s.size == 0:
        raise InputError("conformal calibration needs at least one calibration object; got 0")
    rank = math.ceil((s.size + 1) * (1.0 - alpha))
    return float(s[rank - 1]) if rank <= s.size else math.inf


def calibration_split(
    y: Sequence[Any] | np.ndarray,
    groups: Sequence[Any] | np.ndarray | None = None,
    *,
    fraction: float = 0.25,
    random_state: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Split indices into a fitting part and a calibration part, per class.

    Parameters
    ----------
    y : (n,) labels
    groups : (n,) hashable, optional
        Group of each object (physical object, video). Whole groups go to one side; per class
        about ``fraction`` of its groups are held out, always keeping one for fitting. A class
        with a single group, or no ``groups`` at all, is split at random instead, keeping at
        least 2 objects for fitting (a class with fewer than 3 objects is not held out).
    fraction : float in (0, 1)
        Share held out for calibration.
    random_state : int
        Seed; the same seed gives the same split.

    Returns
    -------
    fit_index, calib_index : (n_fit,) and (n_cal,) intp, sorted

    Examples
    --------
    >>> fit, cal = calibration_split(["a"] * 4 + ["b"] * 4, [1, 1, 2, 2, 3, 3, 4, 4], fraction=0.5)
    >>> len(fit), len(cal)
    (4, 4)
    """
    if not 0.0 < fraction < 1.0:
        raise InputError(f"calibration fraction must be in (0, 1); got {fraction}")
    labels = np.asarray(y).astype(str)
    grp = labels if groups is None else np.asarray(groups).astype(str)
    if grp.shape != labels.shape:
        raise InputError(f"groups must have one entry per object ({labels.size}); got {grp.size}")
    rng = np.random.default_rng(random_state)
    calib = np.zeros(labels.size, dtype=bool)
    for cls in np.unique(labels):
        idx = np.flatnonzero(labels == cls)
        names = np.unique(grp[idx])
        if groups is not None and names.size >= 2:
            k = min(max(1, round(fraction * names.size)), names.size - 1)
            calib[idx[np.isin(grp[idx], rng.choice(names, k, replace=False))]] = True
        elif idx.size >= 3:  # keep at least 2 objects of the class for fitting
            k = min(max(1, round(fraction * idx.size)), idx.size - 2)
            calib[rng.choice(idx, k, replace=False)] = True
    return np.flatnonzero(~calib), np.flatnonzero(calib)


class SplitConformalClassifier:
    """Label sets from a probabilistic classifier, calibrated on held-out objects.

    Parameters
    ----------
    estimator : scikit-learn classifier
        Has ``fit`` and ``predict_proba``; cloned, never modified.
    alpha : float in (0, 1)
        Target miscoverage: the sets hold the true label with probability at least ``1 - alpha``.
    fraction : float
        Share of the training objects held out for calibration (see :func:`calibration_split`).
    random_state : int

    Attributes
    ----------
    estimator_ : fitted estimator (on the fitting part only)
    classes_ : (K,) labels
    threshold_ : float
        The conformal quantile of the calibration scores.
    n_calibration_ : int

    Examples
    --------
    >>> from sklearn.neighbors import KNeighborsClassifier
    >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
    >>> y = ["a"] * 20 + ["b"] * 20
    >>> cp = SplitConformalClassifier(KNeighborsClassifier(3), alpha=0.1).fit(X, y)
    >>> cp.predict_set(np.array([[0.0], [1.0]])).tolist()
    [[True, False], [False, True]]
    """

    def __init__(
        self,
        estimator: Any,
        *,
        alpha: float = 0.1,
        fraction: float = 0.25,
        random_state: int = 0,
    ) -> None:
        self.estimator = estimator
        self.alpha = alpha
        self.fraction = fraction
        self.random_state = random_state
        self._fitted = False  # set by fit, with estimator_, classes_, threshold_

    def fit(
        self,
        X: np.ndarray,
        y: Sequence[Any] | np.ndarray,
        groups: Sequence[Any] | np.ndarray | None = None,
    ) -> SplitConformalClassifier:
        """Fit the estimator on one part of ``(X, y)`` and calibrate on the rest.

        Examples
        --------
        >>> from sklearn.neighbors import KNeighborsClassifier
        >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
        >>> y = ["a"] * 20 + ["b"] * 20
        >>> cp = SplitConformalClassifier(KNeighborsClassifier(3), alpha=0.1).fit(X, y)
        >>> cp.n_calibration_, cp.threshold_, cp.classes_.tolist()
        (10, 0.0, ['a', 'b'])
        """
        X = np.asarray(X, dtype=float)
        labels = np.asarray(y).astype(str)
        fit_idx, cal_idx = calibration_split(
            labels, groups, fraction=self.fraction, random_state=self.random_state
        )
        if cal_idx.size == 0:
            raise InputError("conformal calibration needs at least 2 objects per class")
        self.estimator_ = clone(self.estimator).fit(X[fit_idx], labels[fit_idx])
        self.classes_ = np.asarray(self.estimator_.classes_)
        scores = _true_class_scores(self.estimator_, X[cal_idx], labels[cal_idx])
        self.threshold_ = conformal_quantile(scores, self.alpha)
        self.n_calibration_ = int(cal_idx.size)
        self._fitted = True
        return self

    def predict_set(self, X: np.ndarray) -> np.ndarray:
        """Return ``(n, K) bool``: every class whose nonconformity is within the threshold.

        Examples
        --------
        >>> from sklearn.neighbors import KNeighborsClassifier
        >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
        >>> y = ["a"] * 20 + ["b"] * 20
        >>> cp = SplitConformalClassifier(KNeighborsClassifier(3), alpha=0.1).fit(X, y)
        >>> cp.predict_set(np.array([[0.05], [1.05]])).tolist()
        [[True, False], [False, True]]
        """
        if not self._fitted:
            raise InputError(f"{type(self).__name__} is not fitted yet; call fit first")
        return _sets_within(self.estimator_, X, self.threshold_)


def _sets_within(model: Any, X: np.ndarray, threshold: float) -> np.ndarray:
    """``(n, K) bool``: the classes whose ``1 - p`` under ``model`` is at most ``threshold``."""
    proba = model.predict_proba(np.asarray(X, dtype=float))
    sets: np.ndarray = (1.0 - proba) <= threshold
    return sets


def _true_class_scores(model: Any, X: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """``1 - p(true class)`` under a fitted ``model``; a class it never saw has p = 0."""
    proba = model.predict_proba(X)
    col = {c: k for k, c in enumerate(np.asarray(model.classes_).astype(str))}
    p_true = np.array([proba[i, col[c]] if c in col else 0.0 for i, c in enumerate(labels)])
    return np.asarray(1.0 - p_true)


class FoldConformalClassifier:
    """Label sets calibrated on given folds of the training data (cross-conformal).

    For each fold ``(fit, validation)`` a clone of the estimator is fitted on ``fit`` and
    scores ``1 - p(true class)`` on ``validation``; the threshold is the conformal quantile
    (:func:`conformal_quantile`) of the pooled out-of-fold scores, and the final estimator is
    fitted on every training row. With folds that imitate the shift of the test side (the
    inner folds of :func:`rgbd_rbf.datasets.shift_rotations`: a held-out elevation, a held-out
    stretch of a sweep), the threshold is learnt from that shift. The guarantee of split
    conformal prediction does not carry over exactly (the final model sees more data than the
    fold models), so the achieved coverage must be measured.

    Parameters
    ----------
    estimator : scikit-learn classifier
        Has ``fit`` and ``predict_proba``; cloned, never modified.
    alpha : float in (0, 1)
        Target miscoverage.

    Attributes
    ----------
    estimator_ : fitted on all the training rows
    classes_ : (K,) labels
    threshold_ : float
    n_calibration_ : int
        Out-of-fold scores pooled.

    Examples
    --------
    >>> from sklearn.neighbors import KNeighborsClassifier
    >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
    >>> y = ["a"] * 20 + ["b"] * 20
    >>> even, odd = np.arange(0, 40, 2), np.arange(1, 40, 2)
    >>> cp = FoldConformalClassifier(KNeighborsClassifier(3), alpha=0.1)
    >>> cp.fit(X, y, [(even, odd), (odd, even)]).predict_set(np.array([[0.0], [1.0]])).tolist()
    [[True, False], [False, True]]
    """

    def __init__(self, estimator: Any, *, alpha: float = 0.1) -> None:
        self.estimator = estimator
        self.alpha = alpha
        self._fitted = False  # set by fit, with estimator_, classes_, threshold_

    def fit(
        self,
        X: np.ndarray,
        y: Sequence[Any] | np.ndarray,
        folds: Sequence[tuple[np.ndarray, np.ndarray]],
    ) -> FoldConformalClassifier:
        """Calibrate on ``folds`` (pairs of row indices into ``X``), then fit on every row.

        Examples
        --------
        >>> from sklearn.neighbors import KNeighborsClassifier
        >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
        >>> y = ["a"] * 20 + ["b"] * 20
        >>> even, odd = np.arange(0, 40, 2), np.arange(1, 40, 2)
        >>> cp = FoldConformalClassifier(KNeighborsClassifier(3), alpha=0.1)
        >>> cp.fit(X, y, [(even, odd), (odd, even)]).n_calibration_  # every row scored once
        40
        """
        X = np.asarray(X, dtype=float)
        labels = np.asarray(y).astype(str)
        if not folds or any(len(val) == 0 or len(fit) == 0 for fit, val in folds):
            raise InputError(
                "FoldConformalClassifier needs at least one fold with rows to fit and to "
                "validate; got " + (f"{len(folds)} folds" if folds else "no fold")
            )
        scores = [
            _true_class_scores(clone(self.estimator).fit(X[fit], labels[fit]), X[val], labels[val])
            for fit, val in folds
        ]
        pooled = np.concatenate(scores)
        self.threshold_ = conformal_quantile(pooled, self.alpha)
        self.n_calibration_ = int(pooled.size)
        self.estimator_ = clone(self.estimator).fit(X, labels)
        self.classes_ = np.asarray(self.estimator_.classes_)
        self._fitted = True
        return self

    def predict_set(self, X: np.ndarray) -> np.ndarray:
        """Return ``(n, K) bool``: every class whose nonconformity is within the threshold.

        Examples
        --------
        >>> from sklearn.neighbors import KNeighborsClassifier
        >>> X = np.r_[np.zeros((20, 1)), np.ones((20, 1))] + np.linspace(0, 0.1, 40)[:, None]
        >>> y = ["a"] * 20 + ["b"] * 20
        >>> even, odd = np.arange(0, 40, 2), np.arange(1, 40, 2)
        >>> cp = FoldConformalClassifier(KNeighborsClassifier(3)).fit(X, y, [(even, odd)])
        >>> cp.predict_set(np.array([[0.05], [1.05]])).tolist()
        [[True, False], [False, True]]
        """
        if not self._fitted:
            raise InputError(f"{type(self).__name__} is not fitted yet; call fit first")
        return _sets_within(self.estimator_, X, self.threshold_)
