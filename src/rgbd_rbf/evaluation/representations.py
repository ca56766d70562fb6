"""The baselines' representations: which signature columns are logged, and group weights.

`transformed_baseline` puts one of these before its standard scaling (`ColumnLog`) and,
for ``"log-var-weighted"``, after it (`GroupWeights` with the robust preset's weights, the
classifier's own representation).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin

from rgbd_rbf.classify import skew_reducing_columns
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import FEATURE_GROUPS

__all__ = ["BASELINE_TRANSFORMS", "ColumnLog", "GroupWeights", "preset_group_weights"]

#: the floor under a logged value (a flat object's variance of mass is exactly 0)
LOG_FLOOR = 1e-12

BASELINE_TRANSFORMS = ("none", "log", "log-var", "log-positive", "log-skew", "log-var-weighted")
_LOGGED_GROUPS = {"none": (), "log": ("size", "mass"), "log-var": ("size", "mass", "colour_var"),
                  "log-var-weighted": ("size", "mass", "colour_var")}  # fmt: skip


class ColumnLog(TransformerMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """Log of some signature columns: a group list, or the columns positive in ``fit``.

    Parameters
    ----------
    kind : {"none", "log", "log-var", "log-positive", "log-skew", "log-var-weighted"}
        ``"log"``: the size and mass columns; ``"log-var"`` (and ``"log-var-weighted"``,
        whose weights `transformed_baseline` applies after the scaling): the colour-variance
        columns too;
        ``"log-positive"``: every column whose fitted values are all > 0; ``"log-skew"``:
        those of them whose log is less skewed than the column (the classifier's
        ``shape_transform="log-skew"``).

    Examples
    --------
    >>> X = np.array([[1.0, -1.0], [np.e, 2.0]])
    >>> ColumnLog("log-positive").fit(X).transform(X).round(3).tolist()
    [[0.0, -1.0], [1.0, 2.0]]
    """

    def __init__(self, kind: str = "log") -> None:
        self.kind = kind

    def fit(self, X: np.ndarray, y: Any = None) -> ColumnLog:
        """Choose the columns (fitted only for ``"log-positive"``).

        Examples
        --------
        >>> ColumnLog("log-positive").fit(np.array([[1.0, -1.0]])).columns_.tolist()
        [0]
        """
        X = np.asarray(X, dtype=np.float64)
        if self.kind not in BASELINE_TRANSFORMS:
            raise InputError(f"kind must be one of {list(BASELINE_TRANSFORMS)}; got {self.kind!r}")
        if self.kind == "log-positive":
            self.columns_ = np.flatnonzero((X > 0.0).all(axis=0))
        elif self.kind == "log-skew":
            self.columns_ = skew_reducing_columns(np.asarray(X, dtype=np.float64))
        else:
            groups = _LOGGED_GROUPS[self.kind]
            self.columns_ = np.array([c for g in groups for c in FEATURE_GROUPS[g]], dtype=int)
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return a copy of X with ``ln(max(x, 1e-12))`` in the chosen columns.

        Examples
        --------
        >>> X = np.array([[np.e, -1.0]])
        >>> ColumnLog("log-positive").fit(X).transform(X).tolist()
        [[1.0, -1.0]]
        """
        out = np.array(X, dtype=np.float64, copy=True)
        cols = self.columns_
        out[:, cols] = np.log(np.maximum(out[:, cols], LOG_FLOOR))
        return out


class GroupWeights(TransformerMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """Multiply each named signature group's columns by a weight (the robust preset's).

    Parameters
    ----------
    weights : dict of group name -> float or None
        Groups of `rgbd_rbf.features.FEATURE_GROUPS`; ``None`` (or a group left out): 1.

    Examples
    --------
    >>> X = np.ones((1, 12))
    >>> GroupWeights({"size": 0.5}).fit(X).transform(X)[0, :4].tolist()
    [0.5, 0.5, 0.5, 1.0]
    """

    def __init__(self, weights: dict[str, float] | None = None) -> None:
        self.weights = weights

    def fit(self, X: np.ndarray, y: Any = None) -> GroupWeights:
        """Check the group names (nothing is learned but the width).

        Examples
        --------
        >>> GroupWeights({"mass": 2.0}).fit(np.ones((2, 12))).n_features_in_
        12
        """
        unknown = sorted(set(self.weights or {}) - set(FEATURE_GROUPS))
        if unknown:
            raise InputError(f"weights name groups {unknown}; known: {sorted(FEATURE_GROUPS)}")
        self.n_features_in_ = np.asarray(X).shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return a copy of X with each weighted group's columns multiplied by its weight.

        Examples
        --------
        >>> X = np.ones((1, 12))
        >>> GroupWeights({"colour_var": 3.0}).fit(X).transform(X)[0, 9:].tolist()
        [3.0, 3.0, 3.0]
        """
        out = np.array(X, dtype=np.float64, copy=True)
        for name, weight in (self.weights or {}).items():
            out[:, list(FEATURE_GROUPS[name])] *= float(weight)
        return out


def preset_group_weights() -> dict[str, float] | None:
    """Return the robust preset's group weights (``group_scale``), for ``"log-var-weighted"``.

    Examples
    --------
    >>> from rgbd_rbf.classify import PRESETS
    >>> preset_group_weights() == PRESETS["robust"].get("group_scale")
    True
    """
    from rgbd_rbf.classify import PRESETS

    weights = PRESETS["robust"].get("group_scale")
    return dict(weights) if weights else None
