"""Fusion rules: several observations of one physical object → one label set.

The paper's robots "cross and merge" the label sets of several viewpoints to resolve the
ambiguity of one view (§I, §VI-A). Two families of rules are offered here:

* **set rules** work on the boolean label sets of :meth:`RBFSetClassifier.predict_set`
  (:func:`fuse_sets_intersection`). The intersection is the paper's "crossing": a label
  survives only if every view accepts it. It empties as soon as one view misses the true
  label, so a documented *fallback* decides what to answer then.
* **score rules** work on the analog outputs of :meth:`RBFSetClassifier.decision_function`
  (:func:`fuse_scores`): combine the per-view scores of each class (product, geometric mean,
  mean, minimum), then apply the paper's acceptance rule (score ≥ 0.5, Algorithm 2).

Every function accepts one group ``(n_views, n_classes)`` or many groups of equal size
``(n_groups, n_views, n_classes)``; :func:`fuse_groups` handles groups of unequal size given as
a group id per observation (what :func:`rgbd_rbf.fusion.associate` returns).

Which rule to use
-----------------
``intersection`` / ``min``
    Views are independent and each is trusted to contain the true label (high single-view
    coverage): the intersection shrinks the set fastest. One bad view (occlusion, a flying-pixel
    blob) can remove the true label, hence the fallback.
``product`` / ``geometric``
    The scores behave like likelihoods of independent views. ``geometric`` (the ``n``-th root
    of the product) keeps the meaning of one threshold whatever the number of views; the raw
    ``product`` is compared with ``threshold ** n_views`` instead, which accepts exactly the
    same labels. A single view scoring 0 vetoes the class.
``mean``
    Views are noisy and some are bad: a class is accepted when it scores ≥ threshold on
    average, so one outlying view cannot veto it. The most lenient of the score rules (higher
    coverage, larger sets).
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = [
    "FALLBACKS",
    "SCORE_RULES",
    "fuse_groups",
    "fuse_scores",
    "fuse_sets_intersection",
]

FALLBACKS: tuple[str, ...] = ("union", "majority", "best-score", "empty")
SCORE_RULES: tuple[str, ...] = ("product", "mean", "min", "geometric")


def _check_stack(values: np.ndarray, name: str, dtype: type | None = None) -> np.ndarray:
    """Return ``values`` as an array of shape ``(n_groups, n_views, n_classes)``."""
    arr = np.asarray(values, dtype=dtype)
    if arr.ndim not in (2, 3):
        raise InputError(
            f"{name} must have shape (n_views, n_classes) or (n_groups, n_views, n_classes); "
            f"got an array of shape {arr.shape}."
        )
    if arr.shape[-2] == 0 or arr.shape[-1] == 0:
        raise InputError(f"{name} needs at least one view and one class; got shape {arr.shape}.")
    if arr.dtype != bool and not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf; scores must be finite.")
    return arr if arr.ndim == 3 else arr[np.newaxis]


def _check_choice(value: str, choices: tuple[str, ...], name: str) -> str:
    if value not in choices:
        raise InputError(f"The {name!r} parameter must be one of {choices}; got {value!r}.")
    return value


def _check_threshold(threshold: float) -> float:
    threshold = float(threshold)
    if not np.isfinite(threshold) or threshold <= 0:
        raise InputError(f"threshold must be a finite number > 0; got {threshold!r}.")
    return threshold


def _fallback_sets(sets: np.ndarray, scores: np.ndarray | None, fallback: str) -> np.ndarray:
    """Label sets ``(n_groups, n_classes)`` to answer when the intersection is empty."""
    if fallback == "union":
        return np.asarray(sets.any(axis=1))
    if fallback == "majority":
        # Plurality vote: the labels accepted by the largest number of views (ties kept);
        # empty only when every view is empty.
        votes: np.ndarray = sets.sum(axis=1)
        top = votes.max(axis=1, keepdims=True)
        plurality: np.ndarray = (votes == top) & (top > 0)
        return plurality
    if fallback == "best-score":
        # The single class with the best mean analog score (the paper's analog mode, §V-B).
        assert scores is not None  # checked by fuse_sets_intersection
        best = scores.mean(axis=1).argmax(axis=1)
        out = np.zeros(sets.shape[::2], dtype=bool)
        out[np.arange(len(best)), best] = True
        return out
    return np.zeros(sets.shape[::2], dtype=bool)  # "empty": reject


def fuse_sets_intersection(
    sets: np.ndarray,
    scores: np.ndarray | None = None,
    *,
    fallback: str = "union",
) -> np.ndarray:
    """Intersect the label sets of several views of one object, with a fallback when empty.

    Parameters
    ----------
    sets : (n_views, n_classes) or (n_groups, n_views, n_classes) bool
        Label sets of each view (rows of :meth:`RBFSetClassifier.predict_set`), columns in the
        order of ``classes_``.
    scores : array of the same shape as ``sets``, float, optional
        Analog scores (:meth:`RBFSetClassifier.decision_function`) of the same views; needed
        only by ``fallback="best-score"``.
    fallback : {"union", "majority", "best-score", "empty"}, default "union"
        What to answer for a group whose intersection is empty (the views disagree):

        * ``"union"`` — every label some view accepted. The default, chosen by the committed
          nested rule of ``benchmarks/select_preset.py`` on groups of 3 views of the inner
          folds (worst-rotation loss 0.547 against majority's 0.572, with the novelty preset:
          its empty sets make disagreements common, and the union keeps the true label). It
          grows with the number of views (on the desk_1 sweep it took the sets from 1.04 to
          2.0 labels at 10 views): for many views prefer ``"majority"``;
        * ``"majority"`` — the labels accepted by the most views, ties kept (empty only when
          every view is empty): one stray view cannot add labels;
        * ``"best-score"`` — the single class with the highest mean score over the views;
        * ``"empty"`` — keep the empty set: treat disagreement as rejection.

    Returns
    -------
    fused : (n_classes,) or (n_groups, n_classes) bool
        The fused label set of each group.

    Raises
    ------
    InputError
        On a bad shape, an unknown fallback, or ``"best-score"`` without matching scores.

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.array([[1, 1, 0], [0, 1, 1]], dtype=bool)
    >>> fuse_sets_intersection(sets)
    array([False,  True, False])
    >>> disagree = np.array([[1, 0, 0], [0, 1, 0], [0, 1, 0]], dtype=bool)
    >>> fuse_sets_intersection(disagree)
    array([ True,  True, False])
    >>> fuse_sets_intersection(disagree, fallback="majority")
    array([False,  True, False])
    """
    _check_choice(fallback, FALLBACKS, "fallback")
    single = np.ndim(sets) == 2
    stack = _check_stack(sets, "sets", dtype=bool)
    score_stack = None
    if fallback == "best-score":
        if scores is None or np.shape(scores) != np.shape(sets):
            raise InputError(
                'fallback="best-score" needs scores of the same shape as sets '
                f"{np.shape(sets)}; got {None if scores is None else np.shape(scores)}."
            )
        score_stack = _check_stack(scores, "scores", dtype=float)
    fused = np.asarray(stack.all(axis=1))
    empty = ~np.asarray(fused.any(axis=1))
    if empty.any():
        sub_scores = None if score_stack is None else score_stack[empty]
        fused[empty] = _fallback_sets(stack[empty], sub_scores, fallback)
    return fused[0] if single else fused


def _combine(scores: np.ndarray, rule: str) -> np.ndarray:
    """Combine ``(n_groups, n_views, n_classes)`` scores over the views axis."""
    combined: np.ndarray  # (n_groups, n_classes)
    if rule == "mean":
        combined = scores.mean(axis=1)
    elif rule == "min":
        combined = scores.min(axis=1)
    else:
        # Raw RBF outputs can be slightly negative (eq. 4 lowers weights); a product or a root
        # of negative numbers has no meaning, so they count as 0 (the class is vetoed).
        clipped = np.clip(scores, 0.0, None)
        if rule == "product":
            combined = clipped.prod(axis=1)
        else:
            tiny = np.finfo(float).tiny
            combined = np.exp(np.log(clipped + tiny).mean(axis=1)) * (clipped > 0).all(axis=1)
    return np.asarray(combined)


def fuse_scores(
    scores: np.ndarray,
    rule: str = "product",
    threshold: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Combine the per-view analog scores of each class, then apply the acceptance rule.

    Parameters
    ----------
    scores : (n_views, n_classes) or (n_groups, n_views, n_classes) float
        Analog scores of each view (:meth:`RBFSetClassifier.decision_function`; ≥ 0.5 means
        the view accepts the class).
    rule : {"product", "mean", "min", "geometric"}
        How the views are combined (see the module docstring for when to use which). Negative
        scores count as 0 for ``"product"`` and ``"geometric"``.
    threshold : float, default 0.5
        Acceptance threshold *for one view*. The ``"product"`` rule compares the product with
        ``threshold ** n_views`` so that the threshold keeps its meaning (this accepts exactly
        what ``"geometric"`` accepts); the other rules compare their value with ``threshold``.

    Returns
    -------
    fused_scores : (n_classes,) or (n_groups, n_classes) float
        The combined score of each class.
    fused_set : (n_classes,) or (n_groups, n_classes) bool
        The classes accepted.

    Raises
    ------
    InputError
        On a bad shape, NaN/inf scores, an unknown rule or a threshold ≤ 0.

    Examples
    --------
    >>> import numpy as np
    >>> scores = np.array([[0.9, 0.6, 0.1], [0.8, 0.4, 0.7]])
    >>> fused, accepted = fuse_scores(scores, rule="product")
    >>> fused.round(2), accepted
    (array([0.72, 0.24, 0.07]), array([ True, False, False]))
    >>> fuse_scores(scores, rule="mean")[1]
    array([ True,  True, False])
    """
    _check_choice(rule, SCORE_RULES, "rule")
    threshold = _check_threshold(threshold)
    single = np.ndim(scores) == 2
    stack = _check_stack(scores, "scores", dtype=float)
    fused = _combine(stack, rule)
    cut = threshold ** stack.shape[1] if rule == "product" else threshold
    accepted = fused >= cut
    return (fused[0], accepted[0]) if single else (fused, accepted)


def fuse_groups(
    group_ids: np.ndarray,
    *,
    sets: np.ndarray | None = None,
    scores: np.ndarray | None = None,
    rule: str = "intersection",
    fallback: str = "union",
    threshold: float = 0.5,
) -> tuple[np.ndarray, np.ndarray]:
    """Fuse observations grouped by id, groups of any size (one fused set per group).

    Parameters
    ----------
    group_ids : (n_observations,) int
        The physical object of each observation (e.g. from :func:`associate`).
    sets : (n_observations, n_classes) bool, optional
        Per-observation label sets; required by ``rule="intersection"``.
    scores : (n_observations, n_classes) float, optional
        Per-observation analog scores; required by the score rules and by
        ``fallback="best-score"``.
    rule : {"intersection", "product", "mean", "min", "geometric"}
        ``"intersection"`` calls :func:`fuse_sets_intersection`, the others :func:`fuse_scores`.
    fallback : str
        Fallback of the intersection rule.
    threshold : float
        Per-view acceptance threshold of the score rules.

    Returns
    -------
    groups : (n_groups,) int
        The sorted distinct group ids; row ``g`` of ``fused`` belongs to ``groups[g]``.
    fused : (n_groups, n_classes) bool
        The fused label set of each group.

    Raises
    ------
    InputError
        When the inputs needed by ``rule`` are missing or their lengths differ.

    Examples
    --------
    >>> import numpy as np
    >>> sets = np.array([[1, 1], [0, 1], [1, 0]], dtype=bool)
    >>> groups, fused = fuse_groups(np.array([0, 0, 1]), sets=sets)
    >>> groups, fused
    (array([0, 1]), array([[False,  True],
           [ True, False]]))
    """
    group_ids = np.asarray(group_ids)
    needed = sets if rule == "intersection" else scores
    if needed is None:
        kind = "sets" if rule == "intersection" else "scores"
        raise InputError(f"rule={rule!r} needs {kind}; got None.")
    for name, arr in (("sets", sets), ("scores", scores)):
        if arr is not None and (np.ndim(arr) != 2 or len(arr) != len(group_ids)):
            raise InputError(
                f"{name} must have shape (n_observations, n_classes) with n_observations = "
                f"len(group_ids) = {len(group_ids)}; got shape {np.shape(arr)}."
            )
    groups = np.unique(group_ids)
    rows = [_fuse_one(group_ids == g, sets, scores, rule, fallback, threshold) for g in groups]
    n_classes = np.shape(needed)[1]
    return groups, np.array(rows, dtype=bool).reshape(len(groups), n_classes)


def _fuse_one(
    member: np.ndarray,
    sets: np.ndarray | None,
    scores: np.ndarray | None,
    rule: str,
    fallback: str,
    threshold: float,
) -> np.ndarray:
    """Fuse the observations selected by the boolean mask ``member``."""
    if rule == "intersection":
        sub_scores = None if scores is None else np.asarray(scores)[member]
        return fuse_sets_intersection(np.asarray(sets)[member], sub_scores, fallback=fallback)
    return fuse_scores(np.asarray(scores)[member], rule=rule, threshold=threshold)[1]
