"""Training: Bugmann's networks per class and group, cross-fitted calibration, thresholds.

`Trainer` adds classes to a `ClassifierState` (the estimator's ``fit`` and ``partial_fit``
both go through `Trainer.add_classes`). Everything works in the *model space*: the input
columns after the optional log and global scaling (`ClassifierState.model_space`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError, TooFewSamplesError
from ..rbf import estimate_sigma
from ..rbf.exemplars import farthest_point_subset, nearest_exemplar_distances
from ._calibrate import (
    class_balanced_quantile,
    class_scale,
    conformal_threshold,
    cross_fit_folds,
    pooled_threshold,
)
from ._decision import class_scores
from ._exemplars import exemplar_calibration_scores, membership, other_class_distances
from ._novelty import calibration_scores, model_centres, nearest_node, other_class_node_distances
from ._params import Options
from ._relative import auto_margin, normalised, ratios
from ._scores import DISTANCE_COMBINES, class_components, nonconformity
from ._state import ClassifierState, ClassModel
from ._transform import (
    class_scaling,
    positive_columns,
    skew_reducing_columns,
    standard_scaling,
)

__all__ = ["HALF_OUTPUT_DISTANCE", "Trainer", "check_groups", "plain"]

# A lone unit-weight Gaussian answers 0.5 at sigma * sqrt(2 ln 2) from its centre: the
# uncalibrated distance threshold per group, the analogue of Algorithm 2's 0.5.
HALF_OUTPUT_DISTANCE = math.sqrt(2.0 * math.log(2.0))


@dataclass
class _Fitted:
    """A new class's model before its threshold, with its cross-fitted calibration."""

    model: ClassModel
    scores: np.ndarray | None = None  # (n_cal,) nonconformity, None if uncalibrated
    index: np.ndarray | None = None  # (n_cal,) rows of fit's X behind ``scores``, in order
    near: np.ndarray | None = None  # (n_cal, G) own-fold nearest-node distances (novelty)
    near_novelty: np.ndarray | None = None  # (n_cal,) own-fold exemplar distance, one norm
    near_exemplar: np.ndarray | None = None  # (n_cal,) own-fold nearest-exemplar distances


class Trainer:
    """Trains classes into one `ClassifierState` with the given `Options`.

    Parameters
    ----------
    options : Options
    state : ClassifierState
        Changed in place: new classes are added, known ones trained further.

    Examples
    --------
    >>> opts = Options()
    >>> state = ClassifierState.empty(opts, 1)
    >>> X, y = np.array([[0.0], [0.2], [5.0]]), np.array(["a", "a", "b"])
    >>> Trainer(opts, state).add_classes(X, y, np.array(["a", "b"]), None)
    >>> state.classes.tolist(), state.n_nodes.tolist()
    (['a', 'b'], [[2], [1]])
    """

    def __init__(self, options: Options, state: ClassifierState) -> None:
        self.options = options
        self.state = state

    def freeze_inputs(self, X: np.ndarray) -> None:
        """Set the log columns and global scaling from the first fit's samples (then frozen)."""
        X = self.state.expanded(X)
        if self.options.shape_transform == "log-positive":
            self.state.log_columns = positive_columns(X)
        elif self.options.shape_transform == "log-skew":
            self.state.log_columns = skew_reducing_columns(X)
        if self.options.scaling == "standard":
            self.state.input_shift, self.state.input_scale = standard_scaling(self.state.logged(X))
        if self.options.group_scale is not None:
            self.state.input_scale = self._weighted(self.state.input_scale)

    def _weighted(self, scale: np.ndarray) -> np.ndarray:
        """Return the global scale ``(F,)``, each weighted group's columns divided by its weight.

        Folded into the frozen scaling, a weight ``w`` multiplies that group's model-space
        columns, so every distance of the group (nodes, widths, exemplars) is ``w`` times
        longer and counts ``w`` times more in the summed group distances.
        """
        weights = dict(self.options.group_scale or {})
        names = self.state.group_names
        unknown = sorted(set(weights) - set(names))
        if unknown:
            raise InputError(f"group_scale names groups {unknown} the model has not: {names}")
        out: np.ndarray = scale.copy()
        for name, weight in weights.items():
            out[self.state.groups[names.index(name)]] /= float(weight)
        return out

    def add_classes(
        self, X: np.ndarray, y: np.ndarray, labels: np.ndarray, groups: np.ndarray | None
    ) -> None:
        """Train ``labels``' networks (known ones further, the others untouched).

        Parameters
        ----------
        X : (n, F) float64, raw units
        y : (n,) labels
        labels : (m,) the classes this call trains, each with samples in ``y``
        groups : (n,) str or None
            Calibration groups (see ``RBFSetClassifier.fit``).
        """
        state = self.state
        first = len(state.classes) == 0
        Xm = state.model_space(X)
        known = np.isin(labels, state.classes) if not first else np.zeros(len(labels), bool)
        for label in labels[known]:
            self._train_further(state.models[state.index_of(label)], Xm[y == label])
        pooled: dict[int, float] = {}
        fresh = labels[~known]
        fitted = [self._fit_class(Xm, y == label, label, groups, pooled) for label in fresh]
        if first:
            scores = [f.scores for f in fitted if f.scores is not None]
            state.pooled_threshold, state.pooled_exact = pooled_threshold(
                scores, self.options.coverage, raw=self.options.calibration == "global"
            )
        for f in fitted:
            self._set_threshold(f)
        state.add(fresh, [f.model for f in fitted])
        if first:
            state.relative_margin = self._margin(X, y, fitted)
            state.novelty_threshold = self._novelty_threshold(Xm, fitted)

    def _novelty_threshold(self, Xm: np.ndarray, fitted: list[_Fitted]) -> float:
        """Threshold of the novelty score, set at the first fit (NaN when off).

        The split-conformal quantile of the calibration objects' novelty; with
        ``novelty_accept``, no larger than the quantile of each class's novelty against the
        other classes alone (each class playing the unknown in turn). With
        ``novelty_scale="class"`` both are taken on the scaled distances (each class's
        divided by its ``calibration_scale``, set just before).
        """
        if self.options.novelty is None:
            return math.nan
        index = [f.index for f in fitted if f.index is not None]
        models = [f.model for f in fitted]  # every class is calibrated (coverage is set)
        scores = self._calibration_novelty(Xm, fitted, index, models)
        threshold = conformal_threshold(scores, self.options.novelty_coverage)[0]
        if self.options.novelty_accept is None:
            return threshold
        unknown = self._held_out_class_novelty(Xm, index, models)
        return min(threshold, class_balanced_quantile(unknown, self.options.novelty_accept))

    def _calibration_novelty(
        self,
        Xm: np.ndarray,
        fitted: list[_Fitted],
        index: list[np.ndarray],
        models: list[ClassModel],
    ) -> np.ndarray:
        """Cross-fitted novelty of the calibration objects, pooled (the test's own kind)."""
        if self.options.novelty == "nearest-exemplar":
            euclidean = self._euclidean_novelty
            chosen = [f.near_novelty if euclidean else f.near_exemplar for f in fitted]
            own = [d for d in chosen if d is not None]
            return exemplar_calibration_scores(
                Xm, own, index, models, self.state.metric_groups(euclidean),
                self._novelty_scales(models),
            )  # fmt: skip
        near = [f.near for f in fitted if f.near is not None]
        return calibration_scores(Xm, near, index, models, self.state.groups)

    def _held_out_class_novelty(
        self, Xm: np.ndarray, index: list[np.ndarray], models: list[ClassModel]
    ) -> list[np.ndarray]:
        """Per class, its rows' novelty against the other classes alone."""
        if self.options.novelty == "nearest-exemplar":
            scales = self._novelty_scales(models)
            groups = self.state.metric_groups(self._euclidean_novelty)
            return other_class_distances(Xm, index, models, groups, scales)
        parts = other_class_node_distances(Xm, index, models, self.state.groups)
        return [d.sum(axis=1) for d in parts]

    @property
    def _euclidean_novelty(self) -> bool:
        """The novelty's exemplar distance is one norm over every column."""
        return self.options.novelty_metric == "euclidean"

    def _novelty_scales(self, models: list[ClassModel]) -> np.ndarray | None:
        """Each class's novelty scale ``(K,)`` (``novelty_scale="class"``), else None."""
        if self.options.novelty_scale != "class":
            return None
        return np.array([m.calibration_scale for m in models], dtype=np.float64)

    def _train_further(self, model: ClassModel, points: np.ndarray) -> None:
        """Bugmann's algorithm continued on more samples of a known class, sigma kept."""
        points = model.in_frame(points)
        for net, cols in zip(model.networks, self.state.groups, strict=True):
            net.partial_fit(points[:, cols])

    def _fit_class(
        self,
        Xm: np.ndarray,
        mask: np.ndarray,
        label: Any,
        groups: np.ndarray | None,
        pooled: dict[int, float],
    ) -> _Fitted:
        """Train a new class on its rows ``Xm[mask]`` and calibrate it (with ``coverage``)."""
        fitted = _Fitted(self._train_class(Xm, mask, label, pooled))
        if self.options.coverage is not None:
            self._calibrate(Xm, mask, label, groups, pooled, fitted)
        return fitted

    def _train_class(
        self, Xm: np.ndarray, mask: np.ndarray, label: Any, pooled: dict[int, float]
    ) -> ClassModel:
        """Train one class's network in every group on its rows ``Xm[mask]`` (model space)."""
        points = Xm[mask]
        n_features = Xm.shape[1]
        shift, scale = np.zeros(n_features), np.ones(n_features)
        if self.options.scaling == "class":  # per-axis widths of this class's Gaussians (§VII)
            shift, scale = class_scaling(points)
            points = (points - shift) / scale
        row = []
        for g, cols in enumerate(self.state.groups):
            block = points[:, cols]
            if (block != block[0]).any():  # two distinct points or more: eq. (5)
                sigma = estimate_sigma(block, self.options.sigma_coef, rule=self.options.sigma_rule)
            else:
                sigma = self._single_sigma(Xm, g, label, pooled)
            row.append(self.options.network(sigma, self.state.rng).fit(block))
        ones = np.ones(len(self.state.groups))
        model = ClassModel(row, shift, scale, ones, math.nan)
        model.exemplars = self._exemplars(Xm[mask])
        return model

    def _exemplars(self, points: np.ndarray) -> np.ndarray:
        """Return the class's kept samples ``(m, F)`` (model space), at most ``exemplars``."""
        limit = self.options.exemplars
        if limit is None:
            return np.zeros((0, points.shape[1]))
        if limit == "all":
            return np.ascontiguousarray(points)
        chosen = farthest_point_subset(points, int(limit), self.state.column_groups)
        return np.ascontiguousarray(points[chosen])

    def _calibrate(
        self,
        Xm: np.ndarray,
        mask: np.ndarray,
        label: Any,
        groups: np.ndarray | None,
        pooled: dict[int, float],
        fitted: _Fitted,
    ) -> None:
        """Cross-fitted nonconformity scores of one class (and its group weights)."""
        index = np.flatnonzero(mask)
        if len(index) < 2:
            raise TooFewSamplesError(
                f"coverage calibration needs at least 2 samples of each class; class "
                f"{plain(label)!r} has {len(index)}: pass coverage=None or more samples",
                label=str(plain(label)),
                count=len(index),
                need="calibration",
            )
        folds = cross_fit_folds(None if groups is None else groups[index], len(index),
                                self.options.calibration_folds)  # fmt: skip
        parts, near, near_exemplar, near_novelty = [], [], [], []
        fitted.index = np.concatenate([index[hold] for hold in folds])
        combine = self.options.combine
        for hold in folds:
            rest = np.zeros(len(mask), bool)
            rest[index[~hold]] = True
            fold = self._train_class(Xm, rest, label, pooled)
            held = fold.in_frame(Xm[index[hold]])
            parts.append(class_components(held, fold.networks, self.state.groups, combine))
            if self.options.novelty == "nearest-node":
                near.append(self._fold_near(fold, Xm[index[hold]]))
            if self.options.exemplars is not None:  # the fold's own exemplars never saw these
                near_exemplar.append(self._nearest_exemplar(fold, Xm[index[hold]]))
            if self._euclidean_novelty:
                near_novelty.append(self._nearest_exemplar(fold, Xm[index[hold]], True))
        if near:
            fitted.near = np.concatenate(near)
        if near_novelty:
            fitted.near_novelty = np.concatenate(near_novelty)
        components = np.concatenate(parts)
        fitted.model.group_weights = _group_weights(components, self.options.group_weights)
        scores = nonconformity(components, combine, fitted.model.group_weights)
        if near_exemplar:
            fitted.near_exemplar = np.concatenate(near_exemplar)
            scores = membership(scores, fitted.near_exemplar, self.options.membership)
        fitted.scores = scores

    def _nearest_exemplar(
        self, fold: ClassModel, held: np.ndarray, euclidean: bool = False
    ) -> np.ndarray:
        """Distance ``(n,)`` of held-out rows (model space) to a fold's nearest exemplar."""
        group = self.state.metric_groups(euclidean)
        return nearest_exemplar_distances(held, [fold.exemplars], group)[:, 0]

    def _fold_near(self, fold: ClassModel, held: np.ndarray) -> np.ndarray:
        """Distance ``(n, G)`` of held-out rows (model space) to a fold's nearest node per group."""
        out = np.empty((len(held), len(self.state.groups)))
        for g, cols in enumerate(self.state.groups):
            out[:, g] = nearest_node(held[:, cols], model_centres(fold, cols, g))
        return out

    def _set_threshold(self, fitted: _Fitted) -> None:
        """Set a new class's threshold: calibrated (pooled or its own), else the default."""
        model, scores, coverage = fitted.model, fitted.scores, self.options.coverage
        if coverage is None or scores is None:
            model.threshold = _default_threshold(model, self.options.combine)
            return
        model.calibration_scale, model.n_calibration = class_scale(scores), len(scores)
        # "global": one distance for every class; "pooled"/"class": in the class's own units
        scale = 1.0 if self.options.calibration == "global" else model.calibration_scale
        model.threshold = self.state.pooled_threshold * scale
        model.coverage_exact = self.state.pooled_exact
        if self.options.calibration == "class":
            own, exact = conformal_threshold(scores, coverage)
            # too few scores for the finite-sample rank: borrow the pooled threshold
            model.threshold, model.coverage_exact = (own if exact else model.threshold), exact

    def _margin(self, X: np.ndarray, y: np.ndarray, fitted: list[_Fitted]) -> float:
        """Margin of the relative rule, set at the first fit (see `_relative`)."""
        margin = self.options.relative_margin
        if margin is None:
            return math.inf
        if margin != "auto":
            return float(margin)
        state = self.state
        index = np.concatenate([f.index for f in fitted if f.index is not None])
        own = np.searchsorted(state.classes, y[index])
        thresholds = state.stacked("threshold")
        nc = class_scores(state, self.options, X[index], nonconforming=True)
        r_all = normalised(nc, thresholds)
        r_own = normalised(
            np.concatenate([f.scores for f in fitted if f.scores is not None]), thresholds[own]
        )
        return auto_margin(ratios(r_own, r_all, own))

    def _single_sigma(self, X: np.ndarray, g: int, label: Any, pooled: dict[int, float]) -> float:
        """Width for a class with one distinct sample in group ``g`` (see ``sigma_single``).

        ``X`` is in model space; with ``scaling="class"`` the pooled width is in global units.
        """
        if self.options.sigma_single is not None:
            return float(self.options.sigma_single)
        if g not in pooled:
            points = X[:, self.state.groups[g]]
            if not (points != points[0]).any():
                raise TooFewSamplesError(
                    f"class {plain(label)!r} has only one sample (one distinct point) in group "
                    f"{self.state.group_names[g]!r}, and so do all the samples of that group, so "
                    "eq. (5) cannot set its width; pass sigma_single=<width> or more samples",
                    label=str(plain(label)),
                    count=1,
                    need="width",
                )
            pooled[g] = estimate_sigma(
                points, self.options.sigma_coef, rule=self.options.sigma_rule
            )
        return pooled[g]


def _group_weights(components: np.ndarray, mode: str | None) -> np.ndarray:
    """Per-group weights ``(G,)``: ones, or 1 / the 90th percentile of each group's distances."""
    if mode is None:
        return np.ones(components.shape[1])
    q = np.quantile(components, 0.9, axis=0)
    return 1.0 / np.where((q > 0) & np.isfinite(q), q, 1.0)


def _default_threshold(model: ClassModel, combine: str) -> float:
    """Uncalibrated nonconformity threshold: the analogue of 'every output ≥ 0.5'."""
    if combine in DISTANCE_COMBINES:
        return float(HALF_OUTPUT_DISTANCE * (model.group_weights * model.sigma).sum())
    return math.log(2.0)


def check_groups(groups: Any, n_samples: int) -> np.ndarray | None:
    """Return the calibration groups as a ``(n_samples,)`` str array (or None).

    Examples
    --------
    >>> check_groups(["v1", "v2"], 2).tolist()
    ['v1', 'v2']
    """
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
