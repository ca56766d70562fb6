"""The shift protocol's shared pieces: fitting as ``train`` does, set figures, the selection rule.

Benchmarks that evaluate a configuration on the rotations of
:func:`rgbd_rbf.datasets.shift_rotations` (and the selection rules that choose a preset on
their inner folds) all need the same few steps; they live here once, tested, so that every
script computes a figure the same way:

* `fit_like_train` fits a configuration as ``rgbd-rbf train`` does (calibration groups of
  :func:`rgbd_rbf.datasets.calibration_groups`);
* `set_figures` turns label sets into the figures every table reports (coverage, mean
  labels, singleton-correct, empty, the three errors, per class and overall);
* `validation_figures` measures a configuration on a rotation's inner folds only (the
  training side: what a selection rule may look at);
* `shortfall` and `choose_candidate` are the worst-rotation selection rule;
* `summarize_rotations` gives, per method, the mean over rotations, the worst rotation and
  the worst class;
* `PooledRejection` gathers leave-one-class-out scores over hidden classes into one curve.

Tables are anything with ``X``, ``labels``, ``objects`` and ``views`` columns (a
:class:`rgbd_rbf.datasets.FeatureTable`); rows are chosen by integer index arrays.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.evaluation.metrics import set_metrics
from rgbd_rbf.evaluation.rejection_curve import RejectionCurve, rejection_curve
from rgbd_rbf.models.fitting import DEFAULT_GROUPING, fit_table

if TYPE_CHECKING:
    from rgbd_rbf.datasets.rotations import Rotation

__all__ = [
    "KNOWN_FLOOR",
    "TARGETS",
    "TIE",
    "LabelledTable",
    "PooledRejection",
    "choose_candidate",
    "fit_like_train",
    "model_figures",
    "relative_folds",
    "set_errors",
    "set_figures",
    "shortfall",
    "singleton_sets",
    "summarize_rotations",
    "thin_curve",
    "validation_figures",
]

TARGETS: dict[str, float] = {"coverage": 0.97, "worst_class": 0.85, "mean_labels": 1.05}
"""Targets of the shift protocol's selection rule (coverage, worst class, mean labels)."""
TIE = 0.005
"""Scores within this of the best one count as a tie."""
KNOWN_FLOOR = 0.95
"""Known coverage floor of the "best rejection" point read off a rejection curve."""


class LabelledTable(Protocol):
    """What the protocol reads of a table: ``X (n, F)`` float and ``(n,)`` str columns.

    Examples
    --------
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table: LabelledTable = compute_features(load_sample_manifest(), cache=False,
    ...                                         progress=False)
    >>> table.X.shape[0] == len(table.labels) == len(table.objects) == len(table.views)
    True
    """

    X: np.ndarray
    labels: np.ndarray
    objects: np.ndarray
    views: np.ndarray


def fit_like_train(
    params: dict[str, Any], table: LabelledTable, rows: np.ndarray
) -> RBFSetClassifier:
    """Fit ``RBFSetClassifier(**params)`` on ``rows`` as ``rgbd-rbf train`` does.

    Through `rgbd_rbf.models.fitting.fit_table`: the calibration groups are those of its
    grouping (``params["grouping"]`` when given, else ``rgbd-rbf train``'s), the rest of
    ``params`` the estimator's.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> t = SimpleNamespace(X=np.array([[0.0], [0.1], [5.0], [5.1]]),
    ...                     labels=np.array(["a", "a", "b", "b"]),
    ...                     objects=np.array(["a_1", "a_1", "b_1", "b_1"]),
    ...                     views=np.array(["1_1", "1_2", "1_1", "1_2"]))
    >>> fit_like_train({}, t, np.arange(4)).classes_.tolist()
    ['a', 'b']
    """
    # one place says how train fits: models.fitting (the paper preset adds no parameter)
    chosen = SimpleNamespace(
        X=table.X[rows],
        y=np.asarray(table.labels[rows]).astype(str),
        objects=table.objects[rows],
        views=table.views[rows],
    )
    rest = {key: value for key, value in params.items() if key != "grouping"}
    grouping = params.get("grouping", DEFAULT_GROUPING)
    model: RBFSetClassifier = fit_table(chosen, preset="paper", grouping=grouping, **rest)
    return model


def relative_folds(rotation: Rotation) -> list[tuple[np.ndarray, np.ndarray]]:
    """Return a rotation's inner folds as indices into its training side ``rotation.train``.

    Examples
    --------
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> r = Rotation("r", np.array([3, 5, 7]), np.array([9]),
    ...              (Fold("f", np.array([3, 7]), np.array([5])),), None, 0, "")
    >>> [(f.tolist(), v.tolist()) for f, v in relative_folds(r)]
    [([0, 2], [1])]
    """
    position = {int(r): k for k, r in enumerate(rotation.train)}
    return [
        (
            np.array([position[int(i)] for i in f.fit], dtype=np.int64),
            np.array([position[int(i)] for i in f.validation], dtype=np.int64),
        )
        for f in rotation.inner
    ]


def singleton_sets(labels: np.ndarray, classes: np.ndarray) -> np.ndarray:
    """Point predictions ``(n,)`` as one-hot sets ``(n, K)`` bool over ``classes``.

    Examples
    --------
    >>> singleton_sets(np.array(["b", "a"]), np.array(["a", "b"])).tolist()
    [[False, True], [True, False]]
    """
    out: np.ndarray = np.asarray(labels)[:, None] == np.asarray(classes)[None, :]
    return out


def set_errors(sets: np.ndarray, classes: np.ndarray, y: np.ndarray) -> dict[str, float | None]:
    """Return the three errors of label sets, each a share of its own objects.

    * ``known_emptied``: known objects (label in ``classes``) given the empty set;
    * ``known_wrong``: known objects given a non-empty set without their label;
    * ``unknown_accepted``: unknown objects (label not in ``classes``) given any label.

    A share is None when there is no object of its kind.

    Examples
    --------
    >>> sets = np.array([[True, False], [False, False], [False, True], [True, False]])
    >>> set_errors(sets, np.array(["a", "b"]), np.array(["a", "a", "a", "z"]))
    {'known_emptied': 0.3333333333333333, 'known_wrong': 0.3333333333333333, \
'unknown_accepted': 1.0}
    """
    y = np.asarray(y).astype(str)
    classes = np.asarray(classes).astype(str)
    sets = np.asarray(sets, dtype=bool)
    known: np.ndarray = np.isin(y, classes)
    column = np.searchsorted(classes, y[known])
    hit: np.ndarray = sets[known][np.arange(known.sum()), np.minimum(column, len(classes) - 1)]
    nonempty: np.ndarray = np.asarray(sets.any(axis=1))

    def share(mask: np.ndarray) -> float | None:
        return float(mask.mean()) if len(mask) else None

    return {
        "known_emptied": share(~nonempty[known]),
        "known_wrong": share(nonempty[known] & ~hit),
        "unknown_accepted": share(nonempty[~known]),
    }


def _rates(m: Any) -> dict[str, Any]:
    return {
        "n": m.n,
        "coverage": m.coverage,
        "mean_labels": m.mean_labels,
        "singleton_correct": m.singleton_rate,
        "empty": m.empty_rate,
    }


def set_figures(
    sets: np.ndarray, classes: np.ndarray, y: np.ndarray, top1: np.ndarray | None = None
) -> dict[str, Any]:
    """Set figures of the known objects, overall and per class, and the three errors.

    Parameters
    ----------
    sets : (n, K) bool
        Label sets, columns in the order of ``classes``.
    classes : (K,) str
        Sorted labels of the model.
    y : (n,) str
        True labels; those not in ``classes`` are unknown objects (counted only in
        ``unknown_accepted``).
    top1 : (n,) or None
        Point answers (``predict``), for the ``top1`` rate of the known objects.

    Returns
    -------
    dict
        ``n``, ``coverage``, ``mean_labels``, ``singleton_correct``, ``empty``, ``top1``,
        ``known_emptied``, ``known_wrong``, ``unknown_accepted``, ``n_unknown``,
        ``per_class`` (class -> the first five) and ``worst_class`` ([class, coverage]).

    Examples
    --------
    >>> sets = np.array([[True, False], [True, True], [False, False]])
    >>> f = set_figures(sets, np.array(["a", "b"]), np.array(["a", "b", "b"]))
    >>> f["coverage"], f["mean_labels"], f["worst_class"]
    (0.6666666666666666, 1.0, ['b', 0.5])
    """
    y = np.asarray(y).astype(str)
    classes = np.asarray(classes).astype(str)
    known = np.isin(y, classes)
    report = set_metrics(sets[known], y[known], classes)
    out: dict[str, Any] = _rates(report.overall)
    out["top1"] = None if top1 is None else float(np.mean(np.asarray(top1)[known] == y[known]))
    out.update(set_errors(sets, classes, y))
    out["n_unknown"] = int((~known).sum())
    out["per_class"] = {c: _rates(m) for c, m in report.per_class.items()}
    worst = report.worst_class()
    out["worst_class"] = None if worst is None else [worst[0], worst[1].coverage]
    return out


def model_figures(model: Any, X: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """`set_figures` of a fitted set classifier's ``predict_set`` and ``predict`` on X.

    Examples
    --------
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
    >>> model_figures(clf, np.array([[0.05], [5.05]]), np.array(["a", "b"]))["coverage"]
    1.0
    """
    return set_figures(
        np.asarray(model.predict_set(X)),
        np.asarray(model.classes_).astype(str),
        y,
        np.asarray(model.predict(X)).astype(str),
    )


def validation_figures(
    params: dict[str, Any], table: LabelledTable, rotation: Rotation
) -> dict[str, Any]:
    """Return a configuration's `set_figures` on a rotation's inner folds, pooled (no test row).

    Each inner fold is fitted (`fit_like_train`) on its fit rows and predicts its
    validation rows; a class a fold's fit rows lack is never in its sets.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> t = SimpleNamespace(X=np.array([[0.0], [0.1], [5.0], [5.1]]),
    ...                     labels=np.array(["a", "a", "b", "b"]),
    ...                     objects=np.array(["a_1", "a_1", "b_1", "b_1"]),
    ...                     views=np.array(["1_1", "1_2", "1_1", "1_2"]))
    >>> r = Rotation("r", np.arange(4), np.zeros(0, np.int64),
    ...              (Fold("f", np.array([0, 2]), np.array([1, 3])),), None, 0, "")
    >>> validation_figures({"sigma_coef": 100.0}, t, r)["coverage"]
    1.0
    """
    y = np.asarray(table.labels).astype(str)
    classes = np.unique(y[rotation.train])
    sets, truth = [], []
    for fold in rotation.inner:
        model = fit_like_train(params, table, fold.fit)
        fold_sets = np.asarray(model.predict_set(table.X[fold.validation]))
        full = np.zeros((len(fold.validation), len(classes)), dtype=bool)
        for k, c in enumerate(np.asarray(model.classes_).astype(str)):
            full[:, np.searchsorted(classes, c)] = fold_sets[:, k]
        sets.append(full)
        truth.append(y[fold.validation])
    return set_figures(np.concatenate(sets), classes, np.concatenate(truth))


def shortfall(val: dict[str, Any], targets: dict[str, float] = TARGETS) -> float:
    """How far one rotation's figures fall short of the targets (0 when every one is met).

    ``max(0, coverage target − coverage) + max(0, worst-class target − worst class
    coverage) + max(0, mean labels − labels target)``.

    Examples
    --------
    >>> round(shortfall({"coverage": 0.95, "worst_class": ["box", 0.80], "mean_labels": 1.10}), 6)
    0.12
    """
    worst = val["worst_class"][1] if val["worst_class"] else 0.0
    return float(
        max(0.0, targets["coverage"] - val["coverage"])
        + max(0.0, targets["worst_class"] - worst)
        + max(0.0, val["mean_labels"] - targets["mean_labels"])
    )


def choose_candidate(
    names: list[str],
    vals: dict[str, list[dict[str, Any]]],
    *,
    targets: dict[str, float] = TARGETS,
    tie: float = TIE,
) -> str:
    """Choose by the worst-rotation rule: smallest largest `shortfall` over the rotations wins.

    ``vals[name]`` holds one candidate's validation figures per rotation. Candidates within
    ``tie`` of the best are separated by the larger worst-rotation ``singleton_correct``,
    then by the order of ``names`` (earlier = simpler wins).

    Examples
    --------
    >>> a = [{"coverage": 0.9, "worst_class": ["x", 0.9], "mean_labels": 1.0,
    ...       "singleton_correct": 0.9}]
    >>> b = [{"coverage": 0.98, "worst_class": ["x", 0.9], "mean_labels": 1.0,
    ...       "singleton_correct": 0.8}]
    >>> choose_candidate(["a", "b"], {"a": a, "b": b})
    'b'
    """
    worst = {n: max(shortfall(v, targets) for v in vals[n]) for n in names}
    best = min(worst.values())
    near = [n for n in names if worst[n] <= best + tie]
    return max(near, key=lambda n: (min(v["singleton_correct"] for v in vals[n]), -near.index(n)))


def _mean(values: list[Any]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


SUMMARY_KEYS = (
    "coverage",
    "mean_labels",
    "singleton_correct",
    "empty",
    "top1",
    "known_emptied",
    "known_wrong",
)


def summarize_rotations(per_rotation: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per method: the mean over rotations, the worst rotation and the worst class.

    ``per_rotation[rotation][method]`` holds `set_figures`; the worst rotation is the one of
    lowest coverage, the worst class the lowest class coverage over every rotation
    (``[class, rotation, coverage]``); ``max_known_wrong`` the largest wrong non-empty share.

    Examples
    --------
    >>> f = lambda c: {"coverage": c, "per_class": {"a": {"coverage": c}}}
    >>> s = summarize_rotations({"r1": {"m": f(0.9)}, "r2": {"m": f(0.8)}})
    >>> s["m"]["worst_rotation"], s["m"]["worst_class"]
    (['r2', 0.8], ['a', 'r2', 0.8])
    """
    methods = next(iter(per_rotation.values())).keys()
    out = {}
    for m in methods:
        rows = {r: v[m] for r, v in per_rotation.items()}
        worst_rot = min(rows, key=lambda r: rows[r]["coverage"])
        classes = [
            (c, r, row["per_class"][c]["coverage"])
            for r, row in rows.items()
            for c in row["per_class"]
        ]
        wrong = [row.get("known_wrong") for row in rows.values()]
        out[m] = {
            "mean": {k: _mean([row.get(k) for row in rows.values()]) for k in SUMMARY_KEYS},
            "worst_rotation": [worst_rot, rows[worst_rot]["coverage"]],
            "worst_class": list(min(classes, key=lambda t: t[2])),
            "max_known_wrong": max((w for w in wrong if w is not None), default=None),
        }
    return out


@dataclass
class PooledRejection:
    """Per-object rejection arrays pooled over the hidden classes of one rotation.

    Examples
    --------
    >>> p = PooledRejection()
    >>> p.add(np.array([0.9, 0.1]), np.array([False, True]), np.array([True, False]),
    ...       np.array([False, True]))
    >>> p.curve().auroc
    1.0
    """

    score: list[np.ndarray] = field(default_factory=list)
    unknown: list[np.ndarray] = field(default_factory=list)
    hit: list[np.ndarray] = field(default_factory=list)
    empty: list[np.ndarray] = field(default_factory=list)

    def add(
        self, score: np.ndarray, unknown: np.ndarray, hit: np.ndarray, empty: np.ndarray
    ) -> None:
        """Add the ``(n,)`` arrays of one hidden class (see `rejection_curve`).

        Examples
        --------
        >>> p = PooledRejection()
        >>> p.add(np.array([0.9]), np.array([False]), np.array([True]), np.array([False]))
        >>> len(p.score)
        1
        """
        self.score.append(score)
        self.unknown.append(unknown)
        self.hit.append(hit)
        self.empty.append(empty)

    def curve(self) -> RejectionCurve:
        """Return the trade-off curve of every object added.

        Examples
        --------
        >>> p = PooledRejection()
        >>> p.add(np.array([0.9, 0.1]), np.array([False, True]), np.array([True, False]),
        ...       np.array([False, False]))
        >>> p.curve().auroc
        1.0
        """
        parts = (self.score, self.unknown, self.hit, self.empty)
        return rejection_curve(*(np.concatenate(p) for p in parts))


def thin_curve(values: np.ndarray, n: int = 200) -> list[float]:
    """At most ``n`` evenly spaced points of a curve, as floats (for JSON and plots).

    Examples
    --------
    >>> thin_curve(np.arange(10.0), 3)
    [0.0, 4.0, 9.0]
    """
    index = np.unique(np.linspace(0, len(values) - 1, min(n, len(values))).round().astype(int))
    return [float(v) for v in np.asarray(values)[index]]
