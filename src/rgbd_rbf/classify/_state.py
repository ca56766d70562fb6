"""What a fitted `RBFSetClassifier` has learned: one `ClassModel` per class, one `ClassifierState`.

Every learned value lives here once. `ClassModel` is one class's part — its networks (one
per feature group), its frame (``scaling="class"``), group weights, threshold and
calibration results — and depends on that class's samples only (the paper's independence,
§V-B). `ClassifierState` holds the classes in the order of ``classes_`` and what they share:
the feature groups, the frozen input transform (log columns, global scaling), the pooled
threshold and the relative margin. Persistence, `partial_fit` and parallel training all go
through these two types: `ClassifierState.to_arrays` / `ClassifierState.from_arrays` give and
take the arrays of a model file (`_layout`), `ClassifierState.merge` joins states of disjoint
classes (`_state_merge`).

Shapes: ``K`` classes, ``G`` groups, ``F`` input columns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..rbf import GaussianRBFNetwork
from ..rbf.exemplars import column_groups, nearest_exemplar_distances
from ._class_model import CLASS_VALUES, ClassModel, ClassValue, StateError
from ._cues import FORM_CUE_NAMES, append_form_cues, model_groups
from ._groups import resolve_groups
from ._layout import StateLayout, read_state_arrays, state_arrays
from ._params import Options, random_state
from ._state_merge import merge_states, shared_differences
from ._transform import apply_log, log_columns

__all__ = [
    "CLASS_VALUES",
    "ClassModel",
    "ClassValue",
    "ClassifierState",
    "StateError",
    "StateLayout",
]


@dataclass(eq=False)
class ClassifierState:
    """Everything a fitted `RBFSetClassifier` has learned (its ``state_``).

    Attributes
    ----------
    classes : (K,) array
        Sorted labels, the order of every per-class output.
    models : list of K ClassModel
        ``models[k]`` belongs to ``classes[k]``.
    groups : list of G (n_columns_g,) int64 arrays
        Input columns of each feature group.
    group_names : list of G str
    log_columns : (m,) int64
        Columns whose log is taken first (``shape_transform="log"``).
    input_shift, input_scale : (F,) float64
        The global scaling frozen at the first fit (0 and 1 unless ``scaling="standard"``).
    pooled_threshold : float
        Pooled normalised threshold of the first fit (NaN when uncalibrated).
    pooled_exact : bool
    relative_margin : float
        Margin of the relative rule (``inf`` when off), frozen at the first fit.
    novelty_threshold : float
        Threshold on the novelty score of ``novelty="nearest-node"`` (see `_novelty`), frozen
        at the first fit; NaN when off.
    form_cues : bool
        Whether the seven scale-free form cues (`_cues`) are appended to the input columns
        before anything else (``form_cues=True``): then ``F = n_inputs + 7`` model columns,
        the last group named ``"form"``.
    rng : numpy RandomState
        Seeds of the networks made later (``shuffle``); not a learned value.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> state = RBFSetClassifier().fit([[0.0], [1.0], [5.0], [6.0]], ["a", "a", "b", "b"]).state_
    >>> state.classes.tolist(), state.n_features, state.stacked("threshold").shape
    (['a', 'b'], 1, (2,))
    """

    classes: np.ndarray
    models: list[ClassModel]
    groups: list[np.ndarray]
    group_names: list[str]
    log_columns: np.ndarray
    input_shift: np.ndarray
    input_scale: np.ndarray
    pooled_threshold: float = math.nan
    pooled_exact: bool = False
    relative_margin: float = math.inf
    novelty_threshold: float = math.nan
    form_cues: bool = False
    rng: Any = None

    # ------------------------------------------------------------------ building

    @classmethod
    def empty(cls, options: Options, n_features: int) -> ClassifierState:
        """Return the state of no class for ``n_features`` input columns (a fit's start).

        Parameters
        ----------
        options : Options
        n_features : int
            Columns of the input X (with ``form_cues``, the model has 7 more).

        Examples
        --------
        >>> ClassifierState.empty(Options(), 12).group_names
        ['size', 'mass', 'colour_mean', 'colour_var']
        >>> ClassifierState.empty(Options(form_cues=True), 12).group_names[-1]
        'form'
        """
        cols, names = model_groups(options, n_features)
        width = n_features + (len(FORM_CUE_NAMES) if options.form_cues else 0)
        # "log-positive" is fitted on the first fit's samples (`Trainer.freeze_inputs`)
        logged = (
            log_columns(cols, names, options.shape_transform)
            if options.shape_transform in ("log", "log-var")
            else np.zeros(0, dtype=np.int64)
        )
        return cls(
            classes=np.array([]),
            models=[],
            groups=cols,
            group_names=names,
            log_columns=logged,
            input_shift=np.zeros(width),
            input_scale=np.ones(width),
            form_cues=bool(options.form_cues),
            rng=random_state(options.random_state),
        )

    def add(self, labels: np.ndarray, models: list[ClassModel]) -> None:
        """Add new classes and keep every per-class list in the sorted order of labels.

        Examples
        --------
        >>> s = ClassifierState.empty(Options(), 1)
        >>> s.add(np.array(["b", "a"]), [ClassModel([], *[np.zeros(1)] * 3, t) for t in (1., 2.)])
        >>> s.classes.tolist(), s.stacked("threshold").tolist()
        (['a', 'b'], [2.0, 1.0])
        """
        if not len(labels):
            return
        classes = np.concatenate([self.classes, labels]) if len(self.classes) else labels
        order = np.argsort(classes, kind="stable")
        every = self.models + list(models)
        self.classes = classes[order]
        self.models = [every[k] for k in order]

    # ------------------------------------------------------------------- reading

    @property
    def n_features(self) -> int:
        """Number of model columns F (the input columns, then any form cues).

        Examples
        --------
        >>> ClassifierState.empty(Options(), 12).n_features
        12
        >>> ClassifierState.empty(Options(form_cues=True), 12).n_features
        19
        """
        return len(self.input_shift)

    @property
    def n_inputs(self) -> int:
        """Number of columns of the input X (``n_features_in_``).

        Examples
        --------
        >>> ClassifierState.empty(Options(form_cues=True), 12).n_inputs
        12
        """
        return self.n_features - (len(FORM_CUE_NAMES) if self.form_cues else 0)

    def expanded(self, X: np.ndarray) -> np.ndarray:
        """Return the input X ``(n, n_inputs)`` with the form cues appended when on, ``(n, F)``.

        Examples
        --------
        >>> ClassifierState.empty(Options(form_cues=True), 12).expanded(np.ones((2, 12))).shape
        (2, 19)
        """
        return append_form_cues(X) if self.form_cues else X

    @property
    def column_groups(self) -> np.ndarray:
        """Group of every input column, ``(F,)`` int64.

        Examples
        --------
        >>> ClassifierState.empty(Options(), 12).column_groups.tolist()[:4]
        [0, 0, 0, 1]
        """
        return column_groups(self.groups, self.n_features)

    def metric_groups(self, euclidean: bool = False) -> np.ndarray:
        """Return the column groups an exemplar distance sums over, ``(F,)`` int64.

        `column_groups` (the sum of the groups' norms), or one group for every column
        (``euclidean``: one norm over all of them).

        Examples
        --------
        >>> ClassifierState.empty(Options(), 12).metric_groups(euclidean=True).tolist()[:4]
        [0, 0, 0, 0]
        """
        groups = self.column_groups
        return np.zeros_like(groups) if euclidean else groups

    def exemplar_distances(self, Xm: np.ndarray, euclidean: bool = False) -> np.ndarray:
        """Distance ``(n, K)`` of model-space rows to each class's nearest exemplar.

        ``inf`` for a class that keeps none. Summed over the groups' norms, or one norm
        over every column (``euclidean``).

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier(exemplars=4).fit([[0.0], [1.0], [5.0]], ["a", "a", "b"])
        >>> clf.state_.exemplar_distances(np.array([[0.8]])).round(6).tolist()
        [[0.2, 4.2]]
        """
        return nearest_exemplar_distances(
            Xm, [m.exemplars for m in self.models], self.metric_groups(euclidean)
        )

    @property
    def networks(self) -> list[list[GaussianRBFNetwork]]:
        """``networks[k][g]``: network of class ``k`` and group ``g``.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> state = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"]).state_
        >>> state.networks[0][0].n_nodes
        2
        """
        return [m.networks for m in self.models]

    @property
    def sigma(self) -> np.ndarray:
        """Widths ``(K, G)`` float64 (the paper's Table II).

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"]).state_.sigma.tolist()
        [[1.05]]
        """
        return np.array([[net.sigma for net in m.networks] for m in self.models])

    @property
    def n_nodes(self) -> np.ndarray:
        """Hidden nodes ``(K, G)`` int64.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"]).state_.n_nodes.tolist()
        [[2]]
        """
        return np.array([[net.n_nodes for net in m.networks] for m in self.models])

    def stacked(self, field: str) -> np.ndarray:
        """Return one `CLASS_VALUES` field of every class, stacked, ``(K, ...)``.

        Examples
        --------
        >>> s = ClassifierState.empty(Options(), 2)
        >>> s.stacked("shift").shape
        (0,)
        """
        value = next(v for v in CLASS_VALUES if v.field == field)
        return np.array([getattr(m, field) for m in self.models], dtype=value.dtype)

    def index_of(self, label: Any) -> int:
        """Return the column of ``label`` in ``classes``.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> RBFSetClassifier().fit([[0.0], [5.0]], ["b", "a"]).state_.index_of("b")
        1
        """
        return int(np.flatnonzero(self.classes == label)[0])

    def model_space(self, X: np.ndarray) -> np.ndarray:
        """Return X ``(n, F)`` in the networks' common coordinates (log, global scaling).

        Examples
        --------
        >>> s = ClassifierState.empty(Options(), 1)
        >>> s.model_space(np.array([[3.0]])).tolist()
        [[3.0]]
        """
        X = self.expanded(X)
        if not len(self.log_columns) and not self._scaled:
            return X  # the paper's raw units, untouched (bit-identical to eq. (1) on X)
        out: np.ndarray = (self.logged(X) - self.input_shift) / self.input_scale
        return out

    @property
    def _scaled(self) -> bool:
        return bool((self.input_shift != 0).any() or (self.input_scale != 1).any())

    def logged(self, X: np.ndarray) -> np.ndarray:
        """Return X with the log of `log_columns` taken (X itself when there are none).

        Examples
        --------
        >>> s = ClassifierState.empty(Options(shape_transform="log"), 12)
        >>> s.logged(np.full((1, 12), np.e))[0, [0, 11]].round(6).tolist()
        [1.0, 2.718282]
        """
        return apply_log(X, self.log_columns) if len(self.log_columns) else X

    # ------------------------------------------------------------------- merging

    def shared_differences(self, other: ClassifierState) -> list[str]:
        """Name the shared (not per-class) values that differ from ``other``'s.

        Examples
        --------
        >>> a, b = ClassifierState.empty(Options(), 2), ClassifierState.empty(Options(), 2)
        >>> b.input_scale = np.array([1.0, 2.0])
        >>> a.shared_differences(b)
        ['input_scale']
        """
        return shared_differences(self, other)

    @classmethod
    def merge(cls, parts: list[ClassifierState]) -> ClassifierState:
        """Join states of disjoint classes trained apart into one (shared values equal).

        Raises
        ------
        InputError
            A class in two parts, or a shared value that differs.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> a = RBFSetClassifier().fit([[0.0], [0.1]], ["cup", "cup"]).state_
        >>> b = RBFSetClassifier().fit([[5.0], [5.1]], ["box", "box"]).state_
        >>> ClassifierState.merge([a, b]).classes.tolist()
        ['box', 'cup']
        """
        return merge_states(parts)

    # ---------------------------------------------------------------- file arrays

    def layout(self) -> StateLayout:
        """Return the shape of this state that a model file's header records.

        Examples
        --------
        >>> ClassifierState.empty(Options(), 3).layout().n_features
        3
        """
        return StateLayout(
            self.classes,
            [g.tolist() for g in self.groups],
            list(self.group_names),
            self.n_features,
            self.sigma,
            self.n_nodes,
        )

    @classmethod
    def neutral(cls, layout: StateLayout, options: Options) -> ClassifierState:
        """Return the state of a paper-faithful model of ``layout``, its networks not read yet.

        What a version-1 file implies: the log columns a fit with ``options`` gives, the
        layout's groups and names, and per class a neutral frame, unit group weights and
        the uncalibrated threshold ``ln 2``.

        Examples
        --------
        >>> layout = ClassifierState.empty(Options(), 1).layout()
        >>> ClassifierState.neutral(layout, Options()).models
        []
        """
        cues = len(FORM_CUE_NAMES) if options.form_cues else 0
        state = cls.empty(options, layout.n_features - cues)
        state.groups, _ = resolve_groups(layout.groups, layout.n_features)
        state.group_names = [str(name) for name in layout.group_names]
        n, n_groups = layout.n_features, len(layout.groups)
        state.classes = layout.classes
        state.models = [
            ClassModel(
                [],
                np.zeros(n),
                np.ones(n),
                np.ones(n_groups),
                math.log(2.0),
                exemplars=np.zeros((0, n)),
            )
            for _ in layout.classes
        ]
        return state

    def to_arrays(self, version: int = 5) -> dict[str, np.ndarray]:
        """Return the learned arrays by model-file entry name (format ``version`` ≥ 2).

        ``learned_*`` entries (the shared values, then one per `CLASS_VALUES`, stacked),
        ``centers_{k}_{g}`` / ``weights_{k}_{g}``, the nodes of every network, and (format
        5) ``exemplars_{k}`` ``(m_k, F)``, each class's kept samples.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> state = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"]).state_
        >>> sorted(state.to_arrays())[:3]
        ['centers_0_0', 'exemplars_0', 'learned_calibration_scale']
        """
        return state_arrays(self, version)

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, np.ndarray], layout: StateLayout, options: Options, version: int
    ) -> ClassifierState:
        """Rebuild a state from `to_arrays`'s entries, checking every one against ``layout``.

        Format version 1 holds no ``learned_*`` entries (the neutral values of a
        paper-faithful model are used); version 2 has no relative margin (off); versions
        before 4 have no novelty threshold (off); before 5 no exemplars (none kept).

        Raises
        ------
        StateError
            An entry missing or unexpected, of another dtype or shape than ``layout``
            implies, or holding values no fit gives (NaN, scales ≤ 0, columns out of range).

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"])
        >>> layout = clf.state_.layout()
        >>> again = ClassifierState.from_arrays(clf.state_.to_arrays(), layout, Options(), 5)
        >>> again.networks[0][0].weights_.tolist() == clf.networks_[0][0].weights_.tolist()
        True
        """
        state = cls.neutral(layout, options)
        read_state_arrays(state, arrays, layout, options, version)
        return state
