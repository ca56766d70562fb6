"""The whole trade-off of rejecting on a score: unknown objects rejected vs known covered.

`rejection_curve` sweeps a rejection threshold over a score (e.g. the max raw RBF output) and
returns a `RejectionCurve`; `rgbd_rbf.evaluation.rejection` studies rejection at one
threshold and by leaving classes out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["RejectionCurve", "rejection_curve"]


@dataclass(frozen=True, eq=False)
class RejectionCurve:
    """The whole trade-off of rejecting on a score: unknown objects rejected vs known covered.

    Attributes
    ----------
    thresholds : (m,) float, increasing
        Objects whose score is below the threshold are rejected, besides those whose set is
        already empty. The first is ``-inf`` (the sets as they are), the last ``+inf``
        (everything rejected).
    unknown_rejected : (m,) float
        Share of unknown objects rejected at each threshold.
    known_coverage : (m,) float
        Share of known objects not rejected whose set holds their label.
    known_rejected : (m,) float
        Share of known objects rejected.
    auroc : float or None
        ROC AUC of the score alone for telling known (high) from unknown (low) objects;
        None without both kinds.

    Examples
    --------
    >>> c = rejection_curve(np.array([0.9, 0.8, 0.3, 0.7]), np.array([0, 0, 1, 1], bool),
    ...                     np.array([1, 1, 0, 0], bool))
    >>> c.thresholds.tolist(), c.unknown_rejected.tolist(), c.auroc
    ([-inf, 0.3, 0.7, 0.8, 0.9, inf], [0.0, 0.0, 0.5, 1.0, 1.0, 1.0], 1.0)
    """

    thresholds: np.ndarray
    unknown_rejected: np.ndarray
    known_coverage: np.ndarray
    known_rejected: np.ndarray
    auroc: float | None

    def best_rejection(self, min_known_coverage: float) -> dict[str, float] | None:
        """Return the point rejecting the most unknown objects with known coverage ≥ the floor.

        Returns
        -------
        dict or None
            ``threshold``, ``unknown_rejected``, ``known_coverage``, ``known_rejected``;
            None when even the sets as they are stay below the floor.

        Examples
        --------
        >>> c = rejection_curve(np.array([0.9, 0.8, 0.3, 0.7]), np.array([0, 0, 1, 1], bool),
        ...                     np.array([1, 1, 0, 0], bool))
        >>> c.best_rejection(1.0)["unknown_rejected"]
        1.0
        """
        ok = np.flatnonzero(self.known_coverage >= min_known_coverage)
        if ok.size == 0:
            return None
        i = ok[np.argmax(self.unknown_rejected[ok])]
        return {
            "threshold": float(self.thresholds[i]),
            "unknown_rejected": float(self.unknown_rejected[i]),
            "known_coverage": float(self.known_coverage[i]),
            "known_rejected": float(self.known_rejected[i]),
        }


def rejection_curve(
    score: np.ndarray,
    is_unknown: np.ndarray,
    known_hit: np.ndarray,
    empty: np.ndarray | None = None,
) -> RejectionCurve:
    """Trade-off curve of rejecting the objects whose score is below a threshold.

    Parameters
    ----------
    score : (n,) float
        Higher = more like a known class (e.g. the max of ``decision_function``, or minus the
        distance to the nearest training sample).
    is_unknown : (n,) bool
        Whether the object's class is unknown to its model.
    known_hit : (n,) bool
        Whether the object's set holds its true label (False for unknown objects).
    empty : (n,) bool, optional
        Whether the object's set is empty (rejected whatever the threshold). Default none.

    Returns
    -------
    RejectionCurve

    Raises
    ------
    InputError
        Arrays of different shapes, or no object.

    Examples
    --------
    >>> c = rejection_curve(np.array([0.9, 0.8, 0.3, 0.7]), np.array([0, 0, 1, 1], bool),
    ...                     np.array([1, 1, 0, 0], bool))
    >>> c.unknown_rejected.tolist(), c.known_coverage.tolist(), c.auroc
    ([0.0, 0.0, 0.5, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 0.5, 0.0], 1.0)
    """
    score = np.asarray(score, dtype=float)
    unknown = np.asarray(is_unknown, dtype=bool)
    hit = np.asarray(known_hit, dtype=bool)
    empty = np.zeros(score.shape, bool) if empty is None else np.asarray(empty, dtype=bool)
    if (
        score.ndim != 1
        or score.size == 0
        or not (unknown.shape == hit.shape == empty.shape == score.shape)
    ):
        raise InputError(
            "score, is_unknown, known_hit and empty must be non-empty (n,) arrays of one "
            f"length; got shapes {score.shape}, {unknown.shape}, {hit.shape}, {empty.shape}"
        )
    hit = hit & ~unknown
    thresholds = np.concatenate([[-np.inf], np.unique(score), [np.inf]])
    return RejectionCurve(
        thresholds,
        _share_rejected(score, empty, unknown, thresholds),
        _share_kept(score, hit & ~empty, ~unknown, thresholds),
        _share_rejected(score, empty, ~unknown, thresholds),
        _auroc(score, unknown),
    )


def _share_rejected(
    score: np.ndarray, empty: np.ndarray, group: np.ndarray, thresholds: np.ndarray
) -> np.ndarray:
    """Share of ``group`` empty or scoring below each threshold."""
    n = int(group.sum())
    if n == 0:
        return np.full(thresholds.shape, np.nan)
    live = np.sort(score[group & ~empty])
    rejected: np.ndarray = int((group & empty).sum()) + np.searchsorted(live, thresholds, "left")
    return np.asarray(rejected / n)


def _share_kept(
    score: np.ndarray, covered: np.ndarray, group: np.ndarray, thresholds: np.ndarray
) -> np.ndarray:
    """Share of ``group`` covered and scoring at least each threshold."""
    n = int(group.sum())
    if n == 0:
        return np.full(thresholds.shape, np.nan)
    kept = np.sort(score[covered & group])
    n_kept: np.ndarray = kept.size - np.searchsorted(kept, thresholds, side="left")
    return np.asarray(n_kept / n)


def _auroc(score: np.ndarray, unknown: np.ndarray) -> float | None:
    if unknown.all() or not unknown.any():
        return None
    from sklearn.metrics import roc_auc_score

    return float(roc_auc_score(unknown, -score))
