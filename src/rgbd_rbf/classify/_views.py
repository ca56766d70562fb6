"""The fitted side of `RBFSetClassifier`: its learned attributes, read-only views of ``state_``.

`FittedViews` holds what every fitted estimator reads: the learned attributes (``classes_``,
``sigma_``, ``thresholds_`` …, each computed from the `ClassifierState` in ``state_``), the
current parameters as `Options`, and the check run before every prediction. It keeps no
state of its own: ``state_`` is set by ``fit``, ``partial_fit`` and ``from_state``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from sklearn.utils.validation import check_is_fitted, validate_data

from ._params import PARAMETER_RULES, Options
from ._predictor import SetPredictor
from ._state import ClassifierState

__all__ = ["FittedViews"]


def _view(get: Callable[[ClassifierState], Any], doc: str) -> Any:
    """Return a read-only learned attribute computed from ``state_`` (absent before the fit)."""
    return property(lambda self: get(self.state_), doc=doc)


class FittedViews:
    """Learned attributes and prediction checks of `RBFSetClassifier` (documented there).

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0]], ["a", "a", "b"])
    >>> isinstance(clf, FittedViews), clf.classes_.tolist(), clf.n_nodes_.tolist()
    (True, ['a', 'b'], [[2], [1]])
    """

    state_: ClassifierState  # set by fit / partial_fit / from_state (annotation only)

    def _options(self) -> Options:
        """Return the current parameters as `Options` (unchecked: checked at the fit)."""
        return Options(**{name: getattr(self, name) for name in PARAMETER_RULES})

    def _checked(self, X: Any) -> np.ndarray:
        """Return X checked for prediction the scikit-learn way (fitted models only)."""
        check_is_fitted(self)
        checked: np.ndarray = validate_data(self, X, reset=False, dtype=np.float64)
        return checked

    def _predictor(self) -> SetPredictor:
        """Return the `SetPredictor` of ``state_`` and the current parameters (it predicts)."""
        check_is_fitted(self)
        return SetPredictor(self.state_, self._options())

    # ------------------------------------------------- learned attributes (views of state_)

    classes_ = _view(lambda s: s.classes, "(n_classes,) sorted labels")
    networks_ = _view(lambda s: s.networks, "networks_[k][g]: class k, group g")
    sigma_ = _view(lambda s: s.sigma, "(n_classes, n_groups) float64 widths")
    n_nodes_ = _view(lambda s: s.n_nodes, "(n_classes, n_groups) int64 hidden nodes")
    groups_ = _view(lambda s: s.groups, "list of (n_columns_g,) int64 column arrays")
    group_names_ = _view(lambda s: s.group_names, "list of group names")
    log_columns_ = _view(lambda s: s.log_columns, "(m,) int64 columns taken the log of")
    input_shift_ = _view(lambda s: s.input_shift, "(n_features,) float64 global shift")
    input_scale_ = _view(lambda s: s.input_scale, "(n_features,) float64 global scale")
    pooled_threshold_ = _view(lambda s: s.pooled_threshold, "pooled threshold (NaN: none)")
    pooled_exact_ = _view(lambda s: s.pooled_exact, "whether the pooled threshold is exact")
    relative_margin_ = _view(lambda s: s.relative_margin, "margin of the relative rule")
    novelty_threshold_ = _view(lambda s: s.novelty_threshold, "novelty threshold (NaN: off)")
    exemplars_ = _view(lambda s: [m.exemplars for m in s.models], "per class (m_k, F) samples")
    n_exemplars_ = _view(
        lambda s: np.array([len(m.exemplars) for m in s.models], dtype=np.int64),
        "(n_classes,) int64 exemplars kept",
    )

    class_shift_ = _view(lambda s: s.stacked("shift"), "(n_classes, n_features) float64")
    class_scale_ = _view(lambda s: s.stacked("scale"), "(n_classes, n_features) float64")
    group_weights_ = _view(lambda s: s.stacked("group_weights"), "(n_classes, n_groups)")
    thresholds_ = _view(lambda s: s.stacked("threshold"), "(n_classes,) float64")
    calibration_scale_ = _view(lambda s: s.stacked("calibration_scale"), "(n_classes,)")
    coverage_exact_ = _view(lambda s: s.stacked("coverage_exact"), "(n_classes,) bool")
    n_calibration_ = _view(lambda s: s.stacked("n_calibration"), "(n_classes,) int64")
