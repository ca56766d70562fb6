"""Prediction: class scores, label sets and consistent analog scores of a `ClassifierState`.

`decide` is the one place where sets are made, so that
``predict_set(X) == (decision_function(X) >= 0.5)`` holds in every configuration by
construction. Every function takes the learned state and the options it was fitted with;
a new scoring or acceptance rule is one more function here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._exemplars import membership
from ._labels import label_kind
from ._novelty import novelty_scores
from ._params import Options
from ._relative import normalised, relative_keep
from ._scores import class_components, combined_score, group_scores
from ._scores import nonconformity as combined_nonconformity
from ._state import ClassifierState

__all__ = [
    "cascade_labels",
    "class_scores",
    "decide",
    "exemplar_distances",
    "label_dtype",
    "label_sets",
    "novelty",
    "output_scores",
]

# Largest float64 below 0.5: the score of a class dropped by the relative margin.
_BELOW_HALF = float(np.nextafter(0.5, 0.0))


def _is_paper_path(state: ClassifierState, options: Options) -> bool:
    """Tell whether scores are Algorithm 2's minimum of eq. (1) on the raw columns."""
    return options.combine == "and" and options.scaling is None and not len(state.log_columns)


def output_scores(state: ClassifierState, options: Options, X: np.ndarray) -> np.ndarray:
    """Return the combined network outputs of every class (accept at ``>= 0.5``), ``(n, K)``.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"])
    >>> np.round(output_scores(clf.state_, Options(), np.array([[0.0]])), 3).tolist()
    [[1.034]]
    """
    if not _is_paper_path(state, options):
        return class_scores(state, options, X, nonconforming=False)
    scores = np.full((len(X), len(state.classes)), np.inf)
    for g, cols in enumerate(state.groups):
        nets = [model.networks[g] for model in state.models]
        np.minimum(scores, group_scores(X[:, cols], nets), out=scores)
    return scores


def class_scores(
    state: ClassifierState,
    options: Options,
    X: np.ndarray,
    *,
    nonconforming: bool,
    exemplar: np.ndarray | None = None,
) -> np.ndarray:
    """Each class's combined score (or nonconformity), ``(n, K)`` float64, X in raw units.

    Column ``k`` depends on the networks, exemplars and values of class ``k`` only. With
    ``membership`` other than ``"nodes"`` the nearest-exemplar distances enter (``exemplar``:
    those of `exemplar_distances`, when already computed).

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> opts = Options(combine="sum-centre-distance")
    >>> clf = RBFSetClassifier(combine="sum-centre-distance").fit([[0.0], [1.0]], [0, 0])
    >>> class_scores(clf.state_, opts, np.array([[3.0]]), nonconforming=True).tolist()
    [[2.0]]
    """
    if options.membership == "exemplars":  # the nodes do not enter: no need to score them
        near = state.exemplar_distances(state.model_space(X)) if exemplar is None else exemplar
        return near.copy() if nonconforming else -near
    Xm = state.model_space(X)
    out = np.empty((len(X), len(state.classes)))
    score = combined_nonconformity if nonconforming else combined_score
    for k, model in enumerate(state.models):
        Xk = Xm if options.scaling != "class" else model.in_frame(Xm)
        comp = class_components(Xk, model.networks, state.groups, options.combine)
        out[:, k] = score(comp, options.combine, model.group_weights)
    if options.membership != "nodes":  # a distance combine (checked): score = -distance
        near = state.exemplar_distances(Xm) if exemplar is None else exemplar
        nc = membership(out if nonconforming else -out, near, options.membership)
        out = nc if nonconforming else -nc
    return out


def exemplar_distances(
    state: ClassifierState, options: Options, X: np.ndarray
) -> np.ndarray | None:
    """Nearest-exemplar distances ``(n, K)`` of raw rows X, or None when no option reads them.

    Exact for every class: comparing each object with every exemplar costs no more than a
    search that stops at the thresholds (`rgbd_rbf.rbf.exemplars`), so the sets, the scores
    and the cascade all read the same distances.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier(exemplars=2, cascade=True).fit([[0.0], [5.0]], ["a", "b"])
    >>> exemplar_distances(clf.state_, clf._options(), np.array([[1.0]])).tolist()
    [[1.0, 4.0]]
    """
    reads = options.membership != "nodes" or options.novelty == "nearest-exemplar"
    if not (reads or options.cascade):
        return None
    return state.exemplar_distances(state.model_space(X))


def label_sets(
    state: ClassifierState,
    options: Options,
    X: np.ndarray,
    *,
    scores: bool = False,
    near: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """Return the sets ``(n, K)`` bool, the normalised nonconformity ``r`` and raw scores.

    ``r`` is None in the paper's output test without a margin; the raw scores are None
    unless ``scores`` (or the output test, where they are the outputs themselves).
    ``near``: the rows' `exemplar_distances`, when already computed.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [0.2], [0.3]], [0, 0, 1, 1])
    >>> label_sets(clf.state_, Options(), np.array([[0.15]]))[0].tolist()
    [[True, True]]
    """
    margin = state.relative_margin
    r = out = None
    if near is None:
        near = exemplar_distances(state, options, X)
    if options.is_output_test:
        out = output_scores(state, options, X)
        sets = out >= 0.5
        if np.isfinite(margin):  # -log2(output): 1 at 0.5, as nonconformity / ln 2
            r = np.maximum(0.0, -np.log2(np.maximum(out, 1e-300)))
    else:
        nc = class_scores(state, options, X, nonconforming=True, exemplar=near)
        r = normalised(nc, state.stacked("threshold"))
        sets = r <= 1.0
        out = np.exp2(-r) if scores else None
    if r is not None and np.isfinite(margin):
        sets &= relative_keep(r, margin)
    if options.novelty is not None:  # beyond the novelty threshold: unknown, whatever the classes
        sets &= (novelty(state, options, X, near) <= state.novelty_threshold)[:, None]
    return sets, r, out


def novelty(
    state: ClassifierState, options: Options, X: np.ndarray, near: np.ndarray | None = None
) -> np.ndarray:
    """Novelty score ``(n,)`` of raw rows X: summed distance to any class's nearest node.

    With ``novelty="nearest-exemplar"``: the distance to the nearest exemplar of any class
    (``near``: the rows' `exemplar_distances`, when already computed); with
    ``novelty_scale="class"`` each class's distance divided by its ``calibration_scale``.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"])
    >>> novelty(clf.state_, Options(), np.array([[0.5], [9.0]])).tolist()
    [0.5, 4.0]
    """
    if options.novelty == "nearest-exemplar":
        if options.novelty_metric == "euclidean":  # one norm: `near` (summed) does not serve
            near = state.exemplar_distances(state.model_space(X), euclidean=True)
        elif near is None:
            near = state.exemplar_distances(state.model_space(X))
        if options.novelty_scale == "class":  # each class's distance in its own spread
            near = near / state.stacked("calibration_scale")
        out: np.ndarray = near.min(axis=1) if near.shape[1] else np.full(len(X), np.inf)
        return out
    return novelty_scores(state.model_space(X), state.models, state.groups)


def decide(
    state: ClassifierState, options: Options, X: np.ndarray, near: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Return the label sets ``(n, K)`` bool and consistent analog scores ``(n, K)``.

    The scores are ``>= 0.5`` exactly on the sets.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [0.2], [0.3]], [0, 0, 1, 1])
    >>> sets, scores = decide(clf.state_, Options(), np.array([[0.15], [9.0]]))
    >>> bool(((scores >= 0.5) == sets).all())
    True
    """
    sets, _, out = label_sets(state, options, X, scores=True, near=near)
    assert out is not None
    # the invariant by construction: >= 0.5 exactly on the sets
    return sets, np.where(sets, np.maximum(out, 0.5), np.minimum(out, _BELOW_HALF))


def cascade_labels(
    state: ClassifierState,
    options: Options,
    X: np.ndarray,
    sets: np.ndarray,
    near: np.ndarray | None = None,
) -> np.ndarray:
    """Column ``(n,)`` of the nearest exemplar's class among each set's labels (the cascade).

    An empty set gives the nearest exemplar's class over every class. ``near``: the rows'
    `exemplar_distances`, when already computed.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier(exemplars=2, cascade=True).fit([[0.0], [5.0]], ["a", "b"])
    >>> sets = np.array([[True, True], [False, True], [False, False]])
    >>> cascade_labels(clf.state_, clf._options(), np.array([[1.0], [1.0], [4.0]]), sets).tolist()
    [0, 1, 1]
    """
    if near is None:
        near = state.exemplar_distances(state.model_space(X))
    among = np.where(sets, near, np.inf)
    best: np.ndarray = np.where(sets.any(axis=1), np.argmin(among, axis=1), np.argmin(near, axis=1))
    return best


def label_dtype(classes: np.ndarray, outlier_label: Any) -> np.dtype:
    """Return a dtype that holds both the class labels and the outlier label without truncation.

    Examples
    --------
    >>> label_dtype(np.array(["cup"]), "unknown")
    dtype('<U7')
    """
    outlier = np.asarray(outlier_label)
    if label_kind(classes) != label_kind(outlier.reshape(1)) or classes.dtype == object:
        return np.dtype(object)  # numbers and a string: keep each label as it is
    return np.result_type(classes.dtype, outlier.dtype)
