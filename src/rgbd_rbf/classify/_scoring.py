"""Scoring half of `RBFSetClassifier`: class scores, label sets and consistent analog scores.

A mixin kept apart from `_estimator.py` (the public surface). `_decide` is the one place
where sets are made, so that ``predict_set(X) == (decision_function(X) >= 0.5)`` holds in
every configuration by construction.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ._labels import label_kind
from ._relative import normalised, relative_keep
from ._scores import OUTPUT_COMBINES, class_components, combined_score, group_scores
from ._scores import nonconformity as combined_nonconformity

__all__ = ["ScoringMixin", "label_dtype"]

# Largest float64 below 0.5: the score of a class dropped by the relative margin.
_BELOW_HALF = float(np.nextafter(0.5, 0.0))


class ScoringMixin:
    """Scores and sets of a fitted `RBFSetClassifier` (its attributes are those of ``self``)."""

    # parameters and learned attributes of RBFSetClassifier used here (for the type checker)
    combine: str
    coverage: float | None
    scaling: str | None
    classes_: np.ndarray
    groups_: list[np.ndarray]
    networks_: list[list[Any]]
    log_columns_: np.ndarray
    class_shift_: np.ndarray
    class_scale_: np.ndarray
    group_weights_: np.ndarray
    thresholds_: np.ndarray
    _model_space: Callable[[np.ndarray], np.ndarray]  # provided by TrainingMixin

    def _is_paper_path(self) -> bool:
        """Tell whether scores are Algorithm 2's minimum of eq. (1) on the raw columns."""
        return self.combine == "and" and self.scaling is None and not len(self.log_columns_)

    def _is_output_test(self) -> bool:
        """Tell whether sets come from 'output >= 0.5' (the paper's uncalibrated test)."""
        return self.coverage is None and self.combine in OUTPUT_COMBINES

    def _output_scores(self, X: np.ndarray) -> np.ndarray:
        """Return the combined network outputs of every class (accept at ``>= 0.5``), ``(n, K)``."""
        if not self._is_paper_path():
            return self._class_scores(X, nonconforming=False)
        scores = np.full((len(X), len(self.classes_)), np.inf)
        for g, cols in enumerate(self.groups_):
            nets = [row[g] for row in self.networks_]
            np.minimum(scores, group_scores(X[:, cols], nets), out=scores)
        return scores

    def _decide(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the label sets ``(n, K)`` bool and consistent analog scores ``(n, K)``."""
        sets, _, out = self._sets(X, scores=True)
        assert out is not None
        # the invariant by construction: >= 0.5 exactly on the sets
        return sets, np.where(sets, np.maximum(out, 0.5), np.minimum(out, _BELOW_HALF))

    def _sets(
        self, X: np.ndarray, *, scores: bool = False
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Return the sets, the normalised nonconformity ``r`` and the raw scores (or None)."""
        margin = getattr(self, "relative_margin_", np.inf)
        r = out = None
        if self._is_output_test():
            out = self._output_scores(X)
            sets = out >= 0.5
            if np.isfinite(margin):  # -log2(output): 1 at 0.5, as nonconformity / ln 2
                r = np.maximum(0.0, -np.log2(np.maximum(out, 1e-300)))
        else:
            r = normalised(self._class_scores(X, nonconforming=True), self.thresholds_)
            sets = r <= 1.0
            out = np.exp2(-r) if scores else None
        if r is not None and np.isfinite(margin):
            sets &= relative_keep(r, margin)
        return sets, r, out

    def _class_scores(self, X: np.ndarray, *, nonconforming: bool) -> np.ndarray:
        """Each class's combined score (or nonconformity), ``(n, n_classes)`` float64."""
        Xm = self._model_space(X)
        out = np.empty((len(X), len(self.classes_)))
        for k, nets in enumerate(self.networks_):
            Xk = (
                Xm
                if self.scaling != "class"
                else (Xm - self.class_shift_[k]) / self.class_scale_[k]
            )
            comp = class_components(Xk, nets, self.groups_, self.combine)
            score = combined_nonconformity if nonconforming else combined_score
            out[:, k] = score(comp, self.combine, self.group_weights_[k])
        return out


def label_dtype(classes: np.ndarray, outlier_label: Any) -> np.dtype:
    """Return a dtype that holds both the class labels and the outlier label without truncation."""
    outlier = np.asarray(outlier_label)
    if label_kind(classes) != label_kind(outlier.reshape(1)) or classes.dtype == object:
        return np.dtype(object)  # numbers and a string: keep each label as it is
    return np.result_type(classes.dtype, outlier.dtype)
