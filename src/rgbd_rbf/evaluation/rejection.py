"""Rejection of objects of no known class, and adding a class without retraining the others.

The paper's conclusion (§VI-D) asks for analog outputs with "the possibility of a rejection for
those objects not belonging to any predefined classes". With independent networks per class
(no negative reinforcement, §V) an object is rejected when no class accepts it: its label set
is empty, i.e. its best analog score ``max_k decision_function[:, k]`` is below 0.5.

:func:`leave_one_class_out` measures this: each class in turn is left out of training, its
test objects become *unknown*, and we count how often they get the empty set, against how often
the test objects of the known classes are wrongly rejected (or lose their true label). The max
score gives a ROC (unknown = positive). :func:`add_class_check` trains on all classes but one,
adds it with ``partial_fit`` and checks that the other classes' outputs did not move.

Estimators are duck-typed: ``fit``, ``partial_fit``, ``predict_set``, ``decision_function``,
``classes_``, as :class:`rgbd_rbf.classify.RBFSetClassifier`; they are copied with
:func:`sklearn.base.clone`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.rejection_curve import RejectionCurve, rejection_curve

__all__ = [
    "RejectionCurve",  # from rgbd_rbf.evaluation.rejection_curve, importable here too
    "RejectionStudy",
    "add_class_check",
    "leave_one_class_out",
    "rejection_at_threshold",
    "rejection_curve",
    "rejection_table",
]


def _check_xy(
    X: np.ndarray, y: Sequence[Any] | np.ndarray, name: str
) -> tuple[np.ndarray, np.ndarray]:
    X = np.asarray(X, dtype=float)
    y = np.asarray(y).astype(str)
    if X.ndim != 2 or y.shape != (X.shape[0],) or X.shape[0] == 0:
        raise InputError(
            f"X_{name} must be (n, n_features) with one label per row in y_{name}; "
            f"got X_{name} {X.shape} and y_{name} {y.shape}."
        )
    return X, y


def _columns(classes: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """Column of each label of ``wanted`` in ``classes`` (-1 where absent)."""
    lookup = {str(c): i for i, c in enumerate(classes)}
    return np.array([lookup.get(str(w), -1) for w in wanted], dtype=np.intp)


@dataclass
class RejectionStudy:
    """Results of :func:`leave_one_class_out`.

    Attributes
    ----------
    folds : list of dict
        One row per held-out class: ``class``, ``n_unknown``, ``unknown_rejected`` (share of
        its test objects given the empty set), ``n_known``, ``known_coverage`` (share of the
        known test objects whose set holds their label), ``known_rejected`` (share given the
        empty set), ``auc`` (ROC AUC of the max score separating unknown from known).
    max_score : (n_pooled,) float
        Max over the classes of the analog score, every test object of every fold.
    is_unknown : (n_pooled,) bool
        Whether the object's class was left out of that fold's training.
    true_score : (n_pooled,) float
        The score of the object's own class (``-inf`` for unknown objects).
    threshold : float
        The rejection threshold on ``max_score`` the folds were counted at.
    summary : dict
        Pooled figures over the folds (filled by :func:`leave_one_class_out`).

    Examples
    --------
    >>> st = RejectionStudy([], np.array([0.2, 0.9, 0.7]), np.array([True, False, False]),
    ...                     np.array([-np.inf, 0.9, 0.7]))
    >>> st.auc()  # the unknown object has the lowest max score
    1.0
    """

    folds: list[dict[str, Any]]
    max_score: np.ndarray
    is_unknown: np.ndarray
    true_score: np.ndarray
    threshold: float = 0.5
    summary: dict[str, float] = field(default_factory=dict)

    def roc(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """ROC of rejecting on a low max score: ``(fpr, tpr, thresholds)``.

        ``tpr`` = share of unknown objects rejected, ``fpr`` = share of known objects rejected,
        when objects with ``max_score <= threshold`` are rejected; ``thresholds`` are on the
        score scale and increase (the first is ``-inf``: nothing rejected).

        Examples
        --------
        >>> st = RejectionStudy([], np.array([0.2, 0.9, 0.3, 0.6]),
        ...                     np.array([True, False, False, True]),
        ...                     np.array([-np.inf, 0.9, 0.3, -np.inf]))
        >>> fpr, tpr, thresholds = st.roc()
        >>> fpr.tolist(), tpr.tolist(), thresholds.tolist()
        ([0.0, 0.0, 0.5, 0.5, 1.0], [0.0, 0.5, 0.5, 1.0, 1.0], [-inf, 0.2, 0.3, 0.6, 0.9])
        """
        from sklearn.metrics import roc_curve

        fpr, tpr, neg_thresholds = roc_curve(self.is_unknown, -self.max_score)
        return fpr, tpr, -neg_thresholds

    def auc(self) -> float:
        """Pooled ROC AUC of ``-max_score`` for telling unknown from known objects.

        Examples
        --------
        >>> st = RejectionStudy([], np.array([0.2, 0.9, 0.3, 0.6]),
        ...                     np.array([True, False, False, True]),
        ...                     np.array([-np.inf, 0.9, 0.3, -np.inf]))
        >>> st.auc()  # known 0.3 scores below unknown 0.6: one pair in four misordered
        0.75
        """
        from sklearn.metrics import roc_auc_score

        return float(roc_auc_score(self.is_unknown, -self.max_score))


def rejection_at_threshold(
    max_score: np.ndarray, is_unknown: np.ndarray, true_score: np.ndarray, threshold: float
) -> dict[str, float]:
    """Rejection and known coverage when objects with ``max_score < threshold`` are rejected.

    An object is rejected when its best score is below ``threshold``; a known object is
    covered when it is not rejected and its own class scores ≥ 0.5 (the acceptance rule). At
    ``threshold = 0.5`` this is exactly "the label set is empty".

    Parameters
    ----------
    max_score, true_score : (n,) float
        Best score and own-class score of each object (see :class:`RejectionStudy`).
    is_unknown : (n,) bool
        Whether the object's class is unknown to its model.
    threshold : float
        Rejection threshold on the max score.

    Returns
    -------
    dict
        ``threshold``, ``unknown_rejected``, ``known_rejected``, ``known_coverage``.

    Examples
    --------
    >>> import numpy as np
    >>> r = rejection_at_threshold(np.array([0.2, 0.9, 0.7]), np.array([True, False, False]),
    ...                            np.array([-np.inf, 0.9, 0.4]), 0.5)
    >>> r["unknown_rejected"], r["known_coverage"]
    (1.0, 0.5)
    """
    rejected = np.asarray(max_score < threshold)
    known = ~is_unknown
    covered = np.asarray(~rejected & (true_score >= 0.5))
    return {
        "threshold": float(threshold),
        "unknown_rejected": float(rejected[is_unknown].mean()) if is_unknown.any() else np.nan,
        "known_rejected": float(rejected[known].mean()) if known.any() else np.nan,
        "known_coverage": float(covered[known].mean()) if known.any() else np.nan,
    }


def _fold(
    estimator: Any,
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_test: np.ndarray,
    y_test: np.ndarray,
    left_out: Any,
) -> tuple[Any, ...]:
    """Train without ``left_out``; return the fold's row and its pooled arrays."""
    from sklearn.base import clone
    from sklearn.metrics import roc_auc_score

    model = clone(estimator).fit(X_train[y_train != left_out], y_train[y_train != left_out])
    scores = np.asarray(model.decision_function(X_test), dtype=float)
    sets = np.asarray(model.predict_set(X_test), dtype=bool)
    cols = _columns(model.classes_, y_test)
    unknown = cols < 0
    true_score = np.where(unknown, -np.inf, scores[np.arange(len(cols)), np.maximum(cols, 0)])
    max_score = scores.max(axis=1)
    empty = ~np.asarray(sets.any(axis=1))
    hit = ~unknown & sets[np.arange(len(cols)), np.maximum(cols, 0)]
    row = {
        "class": str(left_out),
        "n_unknown": int(unknown.sum()),
        "unknown_rejected": float(empty[unknown].mean()),
        "n_known": int((~unknown).sum()),
        "known_coverage": float(hit[~unknown].mean()),
        "known_rejected": float(empty[~unknown].mean()),
        "auc": float(roc_auc_score(unknown, -max_score)) if 0 < unknown.sum() < len(cols) else None,
    }
    return row, max_score, unknown, true_score


def leave_one_class_out(
    estimator: Any,
    X_train: np.ndarray,
    y_train: Sequence[Any] | np.ndarray,
    X_test: np.ndarray,
    y_test: Sequence[Any] | np.ndarray,
    *,
    classes_out: Sequence[Any] | None = None,
) -> RejectionStudy:
    """Leave each class out of training in turn and measure the rejection of its objects.

    Parameters
    ----------
    estimator : unfitted set classifier
        Cloned for every fold (e.g. ``RBFSetClassifier()``).
    X_train, X_test : (n, n_features) float
        Signatures of the training and test objects.
    y_train, y_test : (n,) labels
        Their classes (compared as strings).
    classes_out : sequence of labels, optional
        Classes to leave out, one fold each; default every class of ``y_train`` that has test
        objects.

    Returns
    -------
    RejectionStudy
        Per-fold rows, the pooled scores for the ROC, and ``summary`` (pooled rates at the
        acceptance threshold 0.5 and the pooled AUC).

    Raises
    ------
    InputError
        On mismatched shapes, a class to leave out absent from training or test, or fewer than
        two training classes.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> X = np.array([[0.0], [0.1], [5.0], [5.1], [10.0], [10.1]])
    >>> y = ["a", "a", "b", "b", "c", "c"]
    >>> study = leave_one_class_out(RBFSetClassifier(), X, y, X, y)
    >>> study.summary["unknown_rejected"], study.summary["known_coverage"]
    (1.0, 1.0)
    """
    X_train, y_train = _check_xy(X_train, y_train, "train")
    X_test, y_test = _check_xy(X_test, y_test, "test")
    train_classes = np.unique(y_train)
    if len(train_classes) < 2:
        raise InputError(f"leave-one-class-out needs >= 2 training classes; got {train_classes}.")
    held = np.intersect1d(train_classes, y_test) if classes_out is None else classes_out
    held = np.asarray(held).astype(str)
    for c in held:
        if c not in train_classes or c not in y_test:
            raise InputError(f"class {str(c)!r} to leave out must be in y_train and y_test.")
    parts = [_fold(estimator, X_train, y_train, X_test, y_test, c) for c in held]
    study = RejectionStudy(
        folds=[p[0] for p in parts],
        max_score=np.concatenate([p[1] for p in parts]),
        is_unknown=np.concatenate([p[2] for p in parts]),
        true_score=np.concatenate([p[3] for p in parts]),
    )
    pooled = rejection_at_threshold(study.max_score, study.is_unknown, study.true_score, 0.5)
    study.summary = pooled | {"auc": study.auc()}
    return study


def rejection_table(study: RejectionStudy) -> str:
    """Format the folds and the pooled summary of a study as a Markdown table (percent).

    Examples
    --------
    >>> import numpy as np
    >>> s = RejectionStudy([{"class": "a", "n_unknown": 2, "unknown_rejected": 1.0,
    ...     "n_known": 4, "known_coverage": 0.75, "known_rejected": 0.0, "auc": 1.0}],
    ...     np.zeros(0), np.zeros(0, bool), np.zeros(0), summary={"unknown_rejected": 1.0,
    ...     "known_coverage": 0.75, "known_rejected": 0.0, "auc": 1.0})
    >>> print(rejection_table(s).splitlines()[2])
    | a | 2 | 100.0 | 4 | 75.0 | 0.0 | 1.000 |
    """
    head = "| left out | n unknown | unknown rejected % | n known | known coverage % | "
    head += "known rejected % | AUC |"
    lines = [head, "|---|---|---|---|---|---|---|"]
    for row in [*study.folds, {"class": "**pooled**", "n_unknown": "", "n_known": ""}]:
        vals = row if row["class"] != "**pooled**" else row | study.summary
        auc = "–" if vals.get("auc") is None else f"{vals['auc']:.3f}"
        lines.append(
            f"| {vals['class']} | {vals['n_unknown']} | {100 * vals['unknown_rejected']:.1f} | "
            f"{vals['n_known']} | {100 * vals['known_coverage']:.1f} | "
            f"{100 * vals['known_rejected']:.1f} | {auc} |"
        )
    return "\n".join(lines)


def add_class_check(
    estimator: Any,
    X_train: np.ndarray,
    y_train: Sequence[Any] | np.ndarray,
    X_test: np.ndarray,
    y_test: Sequence[Any] | np.ndarray,
    new_class: Any,
) -> dict[str, Any]:
    """Train without ``new_class``, add it with ``partial_fit``, compare the other outputs.

    Parameters
    ----------
    estimator : unfitted set classifier
        Cloned, fitted on every class but ``new_class``, then ``partial_fit`` on the
        ``new_class`` training rows only.
    X_train, y_train, X_test, y_test
        As in :func:`leave_one_class_out`.
    new_class : label
        The class added afterwards.

    Returns
    -------
    dict
        ``new_class``; ``scores_identical`` / ``sets_identical`` (the old classes' columns of
        ``decision_function`` / ``predict_set`` on the test set, before vs after, compared
        bit for bit); ``max_abs_score_change``; ``networks_identical`` (every old class's
        network centres, weights and sigma unchanged bit for bit; None when the model has no
        ``networks_``); ``n_new_class`` and ``new_class_coverage``
        (its own test objects); ``n_other`` test objects of other classes, ``gained_new_label``
        (how many of them now also carry the new label), ``lost_singleton`` (how many were
        exactly right before and are no longer singletons), ``gained_per_class``.

    Raises
    ------
    InputError
        If ``new_class`` has no training rows or is the only class.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> X = np.array([[0.0], [0.1], [5.0], [5.1], [5.5]])
    >>> y = ["a", "a", "b", "b", "b"]
    >>> r = add_class_check(RBFSetClassifier(), X, y, X, y, "b")
    >>> r["networks_identical"], r["sets_identical"], r["new_class_coverage"]
    (True, True, 1.0)
    >>> r["max_abs_score_change"] < 1e-12
    True
    """
    from sklearn.base import clone

    X_train, y_train = _check_xy(X_train, y_train, "train")
    X_test, y_test = _check_xy(X_test, y_test, "test")
    new = str(new_class)
    if new not in y_train or np.all(y_train == new):
        raise InputError(f"new_class {new!r} must be one of several classes in y_train.")
    model = clone(estimator).fit(X_train[y_train != new], y_train[y_train != new])
    old_classes = np.asarray(model.classes_).astype(str)
    before_scores = np.asarray(model.decision_function(X_test)).copy()
    before_sets = np.asarray(model.predict_set(X_test)).copy()
    before_params = _network_parameters(model)
    model.partial_fit(X_train[y_train == new], y_train[y_train == new])
    after_classes = np.asarray(model.classes_).astype(str)
    old_cols, new_col = (
        _columns(after_classes, old_classes),
        _columns(after_classes, np.array([new]))[0],
    )
    after_scores = np.asarray(model.decision_function(X_test))
    after_sets = np.asarray(model.predict_set(X_test))
    return {
        "new_class": new,
        "scores_identical": bool(np.array_equal(after_scores[:, old_cols], before_scores)),
        "sets_identical": bool(np.array_equal(after_sets[:, old_cols], before_sets)),
        "max_abs_score_change": float(np.max(np.abs(after_scores[:, old_cols] - before_scores))),
        "networks_identical": _same_parameters(before_params, _network_parameters(model)),
        **_new_label_effect(before_sets, after_sets, old_classes, new_col, y_test, new),
    }


def _network_parameters(model: Any) -> dict[str, list[np.ndarray]] | None:
    """Copy every class's network parameters (``networks_`` of RBFSetClassifier), by label."""
    if not hasattr(model, "networks_"):
        return None
    return {
        str(label): [
            np.array(a, copy=True) for net in row for a in (net.centers_, net.weights_, net.sigma)
        ]
        for label, row in zip(model.classes_, model.networks_, strict=True)
    }


def _same_parameters(before: dict[str, Any] | None, after: dict[str, Any] | None) -> bool | None:
    """Whether the classes of ``before`` kept bit-identical parameters (None: not inspectable)."""
    if before is None or after is None:
        return None
    return all(
        all(np.array_equal(a, b) for a, b in zip(arrays, after[label], strict=True))
        for label, arrays in before.items()
    )


def _new_label_effect(
    before_sets: np.ndarray,
    after_sets: np.ndarray,
    old_classes: np.ndarray,
    new_col: int,
    y_test: np.ndarray,
    new: str,
) -> dict[str, Any]:
    """Count what the new class's column does to the test objects of the other classes."""
    is_new = y_test == new
    gains = after_sets[:, new_col] & ~is_new
    cols = _columns(old_classes, y_test)
    rows = np.arange(len(y_test))
    known = cols >= 0
    exact_before = known & (before_sets.sum(axis=1) == 1)
    exact_before &= before_sets[rows, np.maximum(cols, 0)]
    return {
        "n_new_class": int(is_new.sum()),
        "new_class_coverage": float(after_sets[is_new, new_col].mean()) if is_new.any() else None,
        "n_other": int((~is_new).sum()),
        "gained_new_label": int(gains.sum()),
        "lost_singleton": int((exact_before & gains).sum()),
        "gained_per_class": {
            str(c): int(gains[y_test == c].sum()) for c in np.unique(y_test[~is_new])
        },
    }
