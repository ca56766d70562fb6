"""Training of `RBFSetClassifier`: Bugmann's networks per class and group, and calibration.

A mixin kept apart from `_estimator.py` (which holds the public surface and prediction) so
that each module stays short. Every method works in the *model space*: the input columns
after the optional log and global scaling (`_model_space`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from sklearn.utils import check_random_state

from ..errors import InputError
from ..rbf import GaussianRBFNetwork, estimate_sigma
from ._calibrate import cross_fit_folds
from ._groups import resolve_groups
from ._relative import auto_margin, normalised, ratios
from ._robust import ClassState, check_calibration_options, group_weights, merge_states
from ._scores import class_components, nonconformity
from ._transform import apply_log, class_scaling, log_columns, standard_scaling

__all__ = ["TrainingMixin", "check_groups", "plain"]


class TrainingMixin:
    """Training half of `RBFSetClassifier` (its parameters are attributes of ``self``)."""

    # parameters and learned attributes of RBFSetClassifier used here (for the type checker)
    sigma_coef: float
    groups: Any
    tolerance: float
    epochs: int
    learning_rate: float
    threshold: float
    centre_mix: float
    normalized: bool
    sigma_single: float | None
    shuffle: bool
    random_state: Any
    shape_transform: str | None
    scaling: str | None
    sigma_rule: str
    combine: str
    coverage: float | None
    calibration_folds: int
    group_weights: str | None
    relative_margin: float | str | None
    class_shift_: np.ndarray
    class_scale_: np.ndarray
    thresholds_: np.ndarray
    _class_scores: Callable[..., np.ndarray]  # provided by ScoringMixin

    def _start(self, n_features: int) -> None:
        """Forget every class and resolve the feature groups for ``n_features`` columns."""
        check_calibration_options(self)
        self.groups_, self.group_names_ = resolve_groups(self.groups, n_features)
        self.networks_: list[list[GaussianRBFNetwork]] = []
        self.classes_ = np.array([])
        self._rng = check_random_state(self.random_state)
        self.log_columns_ = (
            log_columns(self.groups_, self.group_names_)
            if self.shape_transform == "log"
            else np.zeros(0, dtype=np.int64)
        )
        self.input_shift_ = np.zeros(n_features)
        self.input_scale_ = np.ones(n_features)
        for name in ("class_shift_", "class_scale_", "group_weights_", "thresholds_",
                     "calibration_scale_", "coverage_exact_", "n_calibration_"):  # fmt: skip
            if hasattr(self, name):
                delattr(self, name)

    def _freeze_inputs(self, X: np.ndarray) -> None:
        """Set the global scaling from the first fit's samples; it stays frozen afterwards."""
        if self.scaling == "standard":
            self.input_shift_, self.input_scale_ = standard_scaling(self._logged(X))

    def _logged(self, X: np.ndarray) -> np.ndarray:
        return apply_log(X, self.log_columns_) if len(self.log_columns_) else X

    def _model_space(self, X: np.ndarray) -> np.ndarray:
        """X in the networks' common coordinates: log of the shape columns, global scaling."""
        if not len(self.log_columns_) and self.scaling != "standard":
            return X  # the paper's raw units, untouched (bit-identical to eq. (1) on X)
        return (self._logged(X) - self.input_shift_) / self.input_scale_

    def _add_classes(
        self, X: np.ndarray, y: np.ndarray, labels: np.ndarray, groups: np.ndarray | None
    ) -> Any:
        """Train ``labels``' networks (known ones further) and keep ``classes_`` sorted."""
        first = len(self.classes_) == 0
        Xm = self._model_space(X)
        known = np.isin(labels, self.classes_) if not first else np.zeros(len(labels), bool)
        for label in labels[known]:
            k = int(np.flatnonzero(self.classes_ == label)[0])
            points = (Xm[y == label] - self.class_shift_[k]) / self.class_scale_[k]
            for net, cols in zip(self.networks_[k], self.groups_, strict=True):
                net.partial_fit(points[:, cols])
        pooled: dict[int, float] = {}
        fresh = labels[~known]
        trained, states = [], []
        for label in fresh:
            mask = y == label
            nets, state = self._train_class(Xm, mask, label, pooled)
            state.scores = self._calibrate(Xm, mask, label, groups, pooled, state)
            trained.append(nets)
            states.append(state)
        classes = np.concatenate([self.classes_, fresh]) if not first else fresh
        order = np.argsort(classes, kind="stable")
        networks = self.networks_ + trained
        self.classes_ = classes[order]
        self.networks_ = [networks[k] for k in order]
        self.sigma_ = np.array([[net.sigma for net in row] for row in self.networks_])
        self.n_nodes_ = np.array([[net.n_nodes for net in row] for row in self.networks_])
        merge_states(self, states, order, first)
        if first:
            self.relative_margin_ = self._margin(X, y, states)
        return self

    def _margin(self, X: np.ndarray, y: np.ndarray, states: list[ClassState]) -> float:
        """Margin of the relative rule, set at the first fit (see `_relative`)."""
        if self.relative_margin is None:
            return np.inf
        if self.relative_margin != "auto":
            return float(self.relative_margin)
        index = np.concatenate([s.index for s in states])
        own = np.searchsorted(self.classes_, y[index])
        r_all = normalised(self._class_scores(X[index], nonconforming=True), self.thresholds_)
        r_own = normalised(np.concatenate([s.scores for s in states]), self.thresholds_[own])
        return auto_margin(ratios(r_own, r_all, own))

    def _train_class(
        self, Xm: np.ndarray, mask: np.ndarray, label: Any, pooled: dict[int, float]
    ) -> tuple[list[GaussianRBFNetwork], ClassState]:
        """Train one class's network in every group on its rows ``Xm[mask]`` (model space)."""
        points = Xm[mask]
        n_features = Xm.shape[1]
        shift, scale = np.zeros(n_features), np.ones(n_features)
        if self.scaling == "class":  # per-axis widths of this class's Gaussians (§VII)
            shift, scale = class_scaling(points)
            points = (points - shift) / scale
        row = []
        for g, cols in enumerate(self.groups_):
            block = points[:, cols]
            if (block != block[0]).any():  # two distinct points or more: eq. (5)
                sigma = estimate_sigma(block, self.sigma_coef, rule=self.sigma_rule)
            else:
                sigma = self._single_sigma(Xm, g, label, pooled)
            row.append(self._network(sigma).fit(block))
        sigmas = np.array([net.sigma for net in row])
        ones = np.ones(len(self.groups_))
        return row, ClassState(shift, scale, ones, None, sigmas)

    def _calibrate(
        self,
        Xm: np.ndarray,
        mask: np.ndarray,
        label: Any,
        groups: np.ndarray | None,
        pooled: dict[int, float],
        state: ClassState,
    ) -> np.ndarray | None:
        """Cross-fitted nonconformity scores of one class (sets ``state.weights``)."""
        if self.coverage is None:
            return None
        index = np.flatnonzero(mask)
        if len(index) < 2:
            raise InputError(
                f"coverage calibration needs at least 2 samples of each class; class "
                f"{plain(label)!r} has {len(index)}: pass coverage=None or more samples"
            )
        folds = cross_fit_folds(None if groups is None else groups[index], len(index),
                                self.calibration_folds)  # fmt: skip
        parts = []
        state.index = np.concatenate([index[hold] for hold in folds])
        for hold in folds:
            rest = np.zeros(len(mask), bool)
            rest[index[~hold]] = True
            nets, fold_state = self._train_class(Xm, rest, label, pooled)
            held = (Xm[index[hold]] - fold_state.shift) / fold_state.scale
            parts.append(class_components(held, nets, self.groups_, self.combine))
        components = np.concatenate(parts)
        state.weights = group_weights(components, self.group_weights)
        return nonconformity(components, self.combine, state.weights)

    def _single_sigma(self, X: np.ndarray, g: int, label: Any, pooled: dict[int, float]) -> float:
        # (X in model space; with scaling="class" the pooled width is in global units)
        """Width for a class with one distinct sample in group ``g`` (see ``sigma_single``)."""
        if self.sigma_single is not None:
            return float(self.sigma_single)
        if g not in pooled:
            points = X[:, self.groups_[g]]
            if not (points != points[0]).any():
                raise InputError(
                    f"class {plain(label)!r} has only one sample (one distinct point) in group "
                    f"{self.group_names_[g]!r}, and so do all the samples of that group, so "
                    "eq. (5) cannot set its width; pass sigma_single=<width> or more samples"
                )
            pooled[g] = estimate_sigma(points, self.sigma_coef, rule=self.sigma_rule)
        return pooled[g]

    def _network(self, sigma: float) -> GaussianRBFNetwork:
        seed = int(self._rng.randint(np.iinfo(np.int32).max)) if self.shuffle else None
        return GaussianRBFNetwork(
            sigma,
            normalized=self.normalized,
            tolerance=self.tolerance,
            epochs=self.epochs,
            learning_rate=self.learning_rate,
            threshold=self.threshold,
            centre_mix=self.centre_mix,
            shuffle=self.shuffle,
            random_state=seed,
        )


def check_groups(groups: Any, n_samples: int) -> np.ndarray | None:
    """Return the calibration groups as a ``(n_samples,)`` str array (or None)."""
    if groups is None:
        return None
    out = np.asarray(groups).astype(str).ravel()
    if len(out) != n_samples:
        raise InputError(
            f"groups must give one calibration group per sample ({n_samples}); got {len(out)}"
        )
    return out


def plain(label: Any) -> Any:
    """Return a numpy scalar label as the Python value, for readable messages."""
    return label.item() if isinstance(label, np.generic) else label
