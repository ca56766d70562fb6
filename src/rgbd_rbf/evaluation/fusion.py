"""How much do several fused views of one object help? Set metrics against the number of views.

For each physical object of the test split, groups of ``k`` distinct views are drawn (seeded,
non-overlapping: each view is used by at most one group of a given ``k``), their label sets or
scores are fused with a rule of :mod:`rgbd_rbf.fusion.rules`, and the fused sets are scored with
the set metrics of :mod:`rgbd_rbf.evaluation.metrics` — one fused group counts as one object.
An object with fewer than ``k`` views gives no group of size ``k`` (it is counted as skipped).

Also here: :func:`association_report`, which scores a grouping of observations
(:func:`rgbd_rbf.fusion.associate`) against the ground-truth object ids.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.metrics import set_metrics
from rgbd_rbf.fusion.rules import fuse_scores, fuse_sets_intersection

__all__ = [
    "FUSION_COLUMNS",
    "association_report",
    "draw_view_groups",
    "evaluate_fused",
    "fuse_view_groups",
    "fusion_curve",
    "fusion_table",
]

FUSION_COLUMNS = (
    "rule",
    "k",
    "n_groups",
    "objects_skipped",
    "coverage",
    "mean_labels",
    "singleton_correct_rate",
    "empty_rate",
)


def _check_k(k: int) -> int:
    if int(k) != k or k < 1:
        raise InputError(f"k (views fused per group) must be an integer >= 1; got {k!r}.")
    return int(k)


def draw_view_groups(
    object_ids: Sequence[Any] | np.ndarray, k: int, *, random_state: int | None = 0
) -> tuple[np.ndarray, int]:
    """Draw non-overlapping groups of ``k`` views of the same object.

    Parameters
    ----------
    object_ids : (n,) labels
        Physical object of each observation (the manifest's ``object`` column).
    k : int
        Views per group.
    random_state : int or None
        Seed of the shuffle of each object's views.

    Returns
    -------
    groups : (n_groups, k) intp
        Row indices into ``object_ids``; every row holds ``k`` views of one object and no row
        index appears twice. Objects come in sorted order.
    skipped : int
        Objects with fewer than ``k`` views (no group drawn).

    Raises
    ------
    InputError
        If ``k`` is not an integer ≥ 1.

    Examples
    --------
    >>> groups, skipped = draw_view_groups(["a", "a", "a", "a", "b"], 2)
    >>> groups.shape, skipped
    ((2, 2), 1)
    """
    k = _check_k(k)
    ids = np.asarray(object_ids).astype(str)
    rng = np.random.default_rng(random_state)
    rows, skipped = [], 0
    for obj in np.unique(ids):
        members = rng.permutation(np.flatnonzero(ids == obj))
        n_groups = len(members) // k
        skipped += n_groups == 0
        rows.append(members[: n_groups * k].reshape(n_groups, k))
    groups = np.concatenate(rows) if rows else np.zeros((0, k), dtype=np.intp)
    return groups.astype(np.intp), int(skipped)


def fuse_view_groups(
    groups: np.ndarray,
    *,
    sets: np.ndarray | None = None,
    scores: np.ndarray | None = None,
    rule: str = "intersection",
    fallback: str = "union",
    threshold: float = 0.5,
) -> np.ndarray:
    """Fuse the views of each group (rows of ``groups``) into one label set.

    Parameters
    ----------
    groups : (n_groups, k) int
        Row indices of the views of each group (:func:`draw_view_groups`).
    sets : (n, n_classes) bool, optional
        Per-view label sets; required by ``rule="intersection"``.
    scores : (n, n_classes) float, optional
        Per-view analog scores; required by the score rules and ``fallback="best-score"``.
    rule, fallback, threshold
        As in :func:`~rgbd_rbf.fusion.fuse_sets_intersection` and
        :func:`~rgbd_rbf.fusion.fuse_scores`.

    Returns
    -------
    fused : (n_groups, n_classes) bool

    Raises
    ------
    InputError
        When the array the rule needs is missing.

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.array([[1, 1], [1, 0], [0, 1]], dtype=bool)
    >>> fuse_view_groups(np.array([[0, 1], [0, 2]]), sets=sets)
    array([[ True, False],
           [False,  True]])
    """
    groups = np.asarray(groups, dtype=np.intp)
    if rule == "intersection":
        if sets is None:
            raise InputError('rule="intersection" needs sets; got None.')
        sub_scores = None if scores is None else np.asarray(scores)[groups]
        return fuse_sets_intersection(np.asarray(sets)[groups], sub_scores, fallback=fallback)
    if scores is None:
        raise InputError(f"rule={rule!r} needs scores; got None.")
    return fuse_scores(np.asarray(scores)[groups], rule=rule, threshold=threshold)[1]


def _rates(sets: np.ndarray, y_true: np.ndarray, classes: Sequence[Any]) -> dict[str, float | None]:
    overall = set_metrics(sets, y_true, classes).overall
    n = overall.n
    return {
        "coverage": overall.coverage,
        "mean_labels": overall.mean_labels,
        "singleton_correct_rate": overall.singleton_correct / n if n else None,
        "empty_rate": overall.empty / n if n else None,
    }


def fusion_curve(
    sets: np.ndarray,
    scores: np.ndarray,
    y_true: Sequence[Any] | np.ndarray,
    object_ids: Sequence[Any] | np.ndarray,
    classes: Sequence[Any],
    *,
    ks: Sequence[int] = (1, 2, 3, 5, 10),
    rules: Sequence[str] = ("intersection", "product", "mean"),
    fallback: str = "union",
    threshold: float = 0.5,
    random_state: int | None = 0,
) -> list[dict[str, Any]]:
    """Coverage, mean labels and singleton-correct rate of fused sets against ``k``.

    Parameters
    ----------
    sets : (n, n_classes) bool
        Per-view label sets of the test views (``predict_set``).
    scores : (n, n_classes) float
        Per-view analog scores (``decision_function``).
    y_true : (n,) labels
        True class of each view.
    object_ids : (n,) labels
        Physical object of each view; only views of one object are fused together.
    classes : (n_classes,) labels
        The model's ``classes_`` (column order of ``sets`` and ``scores``).
    ks : sequence of int
        Numbers of fused views.
    rules : sequence of str
        Fusion rules to compare.
    fallback, threshold
        Passed to the rules.
    random_state : int or None
        Seed of the group draws; the same groups are used for every rule.

    Returns
    -------
    rows : list of dict
        One row per (rule, k), keys :data:`FUSION_COLUMNS`; rates are None when no group exists.

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.array([[1, 1], [1, 0]], dtype=bool)
    >>> rows = fusion_curve(sets, sets * 1.0, ["a"] * 2, ["o"] * 2, ["a", "b"],
    ...                     ks=(1, 2), rules=("intersection",))
    >>> [(r["k"], r["singleton_correct_rate"]) for r in rows]
    [(1, 0.5), (2, 1.0)]
    """
    y = np.asarray(y_true)
    rows = []
    for k in ks:
        groups, skipped = draw_view_groups(object_ids, k, random_state=random_state)
        # All views of a group share the object, hence the class: take the first one's.
        y_groups = y[groups[:, 0]] if len(groups) else y[:0]
        for rule in rules:
            fused = fuse_view_groups(
                groups, sets=sets, scores=scores, rule=rule, fallback=fallback, threshold=threshold
            )
            rates = _rates(fused, y_groups, classes)
            rows.append(
                {"rule": rule, "k": int(k), "n_groups": len(groups), "objects_skipped": skipped}
                | rates
            )
    return rows


def fusion_table(rows: Sequence[dict[str, Any]]) -> str:
    """Format :func:`fusion_curve` rows as a Markdown table (rates in percent).

    Examples
    --------
    >>> print(fusion_table([{"rule": "mean", "k": 3, "n_groups": 4, "objects_skipped": 0,
    ...     "coverage": 1.0, "mean_labels": 1.5, "singleton_correct_rate": 0.5,
    ...     "empty_rate": 0.0}]).splitlines()[2])
    | mean | 3 | 4 | 0 | 100.0 | 1.50 | 50.0 | 0.0 |
    """
    head = "| " + " | ".join(FUSION_COLUMNS) + " |"
    lines = [head, "|" + "---|" * len(FUSION_COLUMNS)]
    for row in rows:
        cells = [_cell(name, row[name]) for name in FUSION_COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _cell(name: str, value: Any) -> str:
    if value is None:
        return "–"
    if name == "mean_labels":
        return f"{value:.2f}"
    if name.endswith("rate") or name == "coverage":
        return f"{100 * value:.1f}"
    return str(value)


def evaluate_fused(
    model: Any,
    X: np.ndarray,
    y: Sequence[Any] | np.ndarray,
    object_ids: Sequence[Any] | np.ndarray,
    k: int,
    *,
    rule: str = "intersection",
    fallback: str = "union",
    threshold: float = 0.5,
    random_state: int | None = 0,
) -> dict[str, Any]:
    """Evaluate a fitted model on fused groups of ``k`` views: the JSON of ``evaluate``.

    Parameters
    ----------
    model : fitted RBFSetClassifier (or anything with ``predict_set``,
        ``decision_function`` and ``classes_``)
    X : (n, n_features) float
        Signatures of the test views.
    y : (n,) labels
        True labels; labels the model does not know go to ``unknown``.
    object_ids : (n,) labels
        Physical object of each view.
    k : int
        Views per fused group.
    rule, fallback, threshold, random_state
        As in :func:`fusion_curve`.

    Returns
    -------
    report : dict
        ``overall``, ``per_class`` and ``unknown`` as in ``rgbd-rbf evaluate --json``, where
        one entry is one fused group, plus ``parameters`` (k, rule, fallback, threshold,
        random_state, n_groups, objects_skipped).

    Examples
    --------
    >>> import numpy as np
    >>> class Stub:
    ...     classes_ = np.array(["a", "b"])
    ...     def decision_function(self, X):
    ...         return np.column_stack([X[:, 0], 1 - X[:, 0]])
    ...     def predict_set(self, X):
    ...         return self.decision_function(X) >= 0.5
    >>> X = np.array([[0.9], [0.6], [0.2], [0.3]])
    >>> r = evaluate_fused(Stub(), X, ["a", "a", "b", "b"], [1, 1, 2, 2], 2)
    >>> r["overall"]["n"], r["overall"]["singleton_correct"]
    (2, 2)
    """
    groups, skipped = draw_view_groups(object_ids, k, random_state=random_state)
    sets, scores = model.predict_set(X), model.decision_function(X)
    fused = fuse_view_groups(
        groups, sets=sets, scores=scores, rule=rule, fallback=fallback, threshold=threshold
    )
    y_arr = np.asarray(y)
    report = set_metrics(fused, y_arr[groups[:, 0]] if len(groups) else y_arr[:0], model.classes_)
    parameters = {
        "fuse_views": int(k),
        "rule": rule,
        "fallback": fallback,
        "threshold": float(threshold),
        "random_state": random_state,
        "n_groups": len(groups),
        "objects_skipped": skipped,
    }
    return report.to_dict() | {"parameters": parameters}


def association_report(
    group_ids: Sequence[Any] | np.ndarray, true_object_ids: Sequence[Any] | np.ndarray
) -> dict[str, float | int]:
    """Score a grouping of observations against the true physical objects.

    Parameters
    ----------
    group_ids : (n,) labels
        Predicted group of each observation (:func:`rgbd_rbf.fusion.associate`).
    true_object_ids : (n,) labels
        True object of each observation.

    Returns
    -------
    report : dict
        ``n``, ``n_groups``, ``n_objects``, ``purity`` (share of observations whose group's
        majority object is theirs), ``homogeneity``, ``completeness`` (scikit-learn's
        V-measure parts: 1 = no group mixes objects / no object is split) and
        ``adjusted_rand``.

    Raises
    ------
    InputError
        If the lengths differ or are zero.

    Examples
    --------
    >>> r = association_report([0, 0, 1, 1], ["mug", "mug", "can", "can"])
    >>> r["purity"], r["adjusted_rand"]
    (1.0, 1.0)
    """
    from sklearn.metrics import adjusted_rand_score, homogeneity_completeness_v_measure

    pred = np.asarray(group_ids).astype(str)
    true = np.asarray(true_object_ids).astype(str)
    if pred.shape != true.shape or pred.ndim != 1 or pred.size == 0:
        raise InputError(
            "group_ids and true_object_ids must be non-empty 1-D arrays of the same length; "
            f"got shapes {pred.shape} and {true.shape}."
        )
    homogeneity, completeness, _ = homogeneity_completeness_v_measure(true, pred)
    majority = sum(np.unique(true[pred == g], return_counts=True)[1].max() for g in set(pred))
    return {
        "n": int(pred.size),
        "n_groups": len(set(pred)),
        "n_objects": len(set(true)),
        "purity": float(majority / pred.size),
        "homogeneity": float(homogeneity),
        "completeness": float(completeness),
        "adjusted_rand": float(adjusted_rand_score(true, pred)),
    }
