"""The baselines' representations: which signature columns are logged, and group weights.

`transformed_baseline` puts one of these before its standard scaling (`ColumnLog`) and,
for ``"log-var-weighted"``, after it (`GroupWeights` with the robust preset's weights, the
classifier's own representation).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin

from rgbd_rbf.classify import append_form_cues, skew_reducing_columns
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import FEATURE_GROUPS

__all__ = [
    "BASELINE_TRANSFORMS",
    "ColumnLog",
    "FormCues",
    "GroupWeights",
    "preset_group_weights",
]

#: the floor under a logged value (a flat object's variance of mass is exactly 0)
LOG_FLOOR = 1e-12

BASELINE_TRANSFORMS = ("none", "log", "log-var", "log-positive", "log-skew", "log-var-weighted",
                       "log-var-weighted-form")  # fmt: skip
_LOGGED_GROUPS = {"none": (), "log": ("size", "mass"), "log-var": ("size", "mass", "colour_var"),
                  "log-var-weighted": ("size", "mass", "colour_var"),
                  "log-var-weighted-form": ("size", "mass", "colour_var")}  # fmt: skip
#: the columns of the form cues once `FormCues` has appended them to the 12-column signature
FORM_COLUMNS = tuple(range(12, 19))


class ColumnLog(TransformerMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """Log of some signature columns: a group list, or the columns positive in ``fit``.

    Parameters
    ----------
    kind : one of `BASELINE_TRANSFORMS`
        ``"log"``: the size and mass columns; ``"log-var"`` (and ``"log-var-weighted"`` and
        ``"log-var-weighted-form"``, whose weights `transformed_baseline` applies after the
        scaling): the colour-variance columns too;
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
        Groups of `rgbd_rbf.features.FEATURE_GROUPS`, and ``"form"`` (the columns
        `FORM_COLUMNS` that `FormCues` appends; then X must have them); ``None`` (or a group
        left out): 1.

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
        known = {**FEATURE_GROUPS, "form": FORM_COLUMNS}
        unknown = sorted(set(self.weights or {}) - set(known))
        if unknown:
            raise InputError(f"weights name groups {unknown}; known: {sorted(known)}")
        self.n_features_in_ = np.asarray(X).shape[1]
        if "form" in (self.weights or {}) and self.n_features_in_ <= FORM_COLUMNS[-1]:
            raise InputError(
                f"a weight for the form group needs the form cues' columns {FORM_COLUMNS[0]}-"
                f"{FORM_COLUMNS[-1]} (FormCues first); X has {self.n_features_in_} columns"
            )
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
        known = {**FEATURE_GROUPS, "form": FORM_COLUMNS}
        for name, weight in (self.weights or {}).items():
            out[:, list(known[name])] *= float(weight)
        return out


class FormCues(TransformerMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """Append the seven scale-free form cues to the 12-column signature (19 columns out).

    The cues the classifier computes with ``form_cues=True``
    (`rgbd_rbf.classify.append_form_cues`), from the raw signature, before any log: what
    ``"log-var-weighted-form"`` offers a baseline so that it sees the robust preset's own
    columns.

    Examples
    --------
    >>> row = np.array([[4.0, 2.0, 1.0, 2.0, 0.5, 0.125, 0, 0, 0, 0, 0, 0]])
    >>> FormCues().fit(row).transform(row)[0, 12:14].tolist()
    [0.5, 0.25]
    """

    def fit(self, X: np.ndarray, y: Any = None) -> FormCues:
        """Check that X is the 12-column signature.

        Examples
        --------
        >>> FormCues().fit(np.ones((2, 12))).n_features_in_
        12
        """
        self.n_features_in_ = np.asarray(X).shape[1]
        if self.n_features_in_ != 12:
            raise InputError(
                f"the form cues read the 12-column signature; got {self.n_features_in_} columns"
            )
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return ``(n, 19)``: X and its cues.

        Examples
        --------
        >>> FormCues().fit(np.ones((1, 12))).transform(np.ones((1, 12))).shape
        (1, 19)
        """
        out: np.ndarray = append_form_cues(np.asarray(X, dtype=np.float64))
        return out


def preset_group_weights(form: bool = False) -> dict[str, float] | None:
    """Return the robust preset's group weights, for the ``"log-var-weighted"`` transforms.

    ``form=False``: the signature's groups only (``"log-var-weighted"``, 12 columns);
    ``form=True``: the form group's weight too (``"log-var-weighted-form"``, after
    `FormCues`).

    Examples
    --------
    >>> preset_group_weights()
    {'size': 0.5, 'mass': 2.0, 'colour_mean': 2.0}
    >>> preset_group_weights(form=True)["form"]
    0.25
    """
    from rgbd_rbf.classify import PRESETS

    weights = PRESETS["robust"].get("group_scale") or {}
    kept = {name: w for name, w in weights.items() if name in FEATURE_GROUPS or form}
    return dict(kept) or None
