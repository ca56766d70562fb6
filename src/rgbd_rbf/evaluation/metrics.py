"""Set-prediction metrics: how often the true label is in the set, and how big the sets are.

The paper (section VI-D, Table IV) counts, per class, the objects whose label set holds the true
label ("correct recognition", CR) and, among those, the ones with extra labels ("false positive",
FP: the set is right but not a singleton). Here the same counts are named ``correct`` and
``multi_labelled``, beside the set-prediction metrics used by conformal prediction (coverage,
mean set size, empty rate, singleton rate).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["SetMetrics", "SetReport", "UnknownMetrics", "set_metrics", "top1_accuracy"]


@dataclass(frozen=True)
class SetMetrics:
    """Counts and rates of label sets over a group of objects whose label the model knows.

    Attributes
    ----------
    n : int
        Objects in the group.
    correct : int
        Objects whose set holds the true label (the paper's CR).
    multi_labelled : int
        Correct objects whose set has more than one label (the paper's FP).
    false_negatives : int
        ``n - correct``: the true label is missing (the paper's false negative).
    empty : int
        Objects with an empty set (rejected: a known object emptied).
    wrong : int
        Objects with a non-empty set without the true label (a known object given a wrong
        set); ``false_negatives = empty + wrong``.
    singleton_correct : int
        Objects whose set is exactly the true label.
    coverage : float or None
        ``correct / n``; None when ``n == 0``.
    mean_labels : float or None
        Mean set size; None when ``n == 0``.

    Examples
    --------
    >>> m = SetMetrics.from_sets(np.array([[True, True], [False, True]]), np.array([0, 0]))
    >>> m.correct, m.multi_labelled, m.coverage
    (1, 1, 0.5)
    """

    n: int
    correct: int
    multi_labelled: int
    false_negatives: int
    empty: int
    wrong: int
    singleton_correct: int
    coverage: float | None
    mean_labels: float | None

    @classmethod
    def from_sets(cls, sets: np.ndarray, true_index: np.ndarray) -> SetMetrics:
        """Count from ``sets (n, K) bool`` and the column of each true label ``(n,) int``.

        Examples
        --------
        >>> sets = np.array([[True, False], [False, False], [True, True]])
        >>> m = SetMetrics.from_sets(sets, np.array([0, 1, 1]))
        >>> m.n, m.correct, m.empty, m.wrong, m.singleton_correct, m.mean_labels
        (3, 2, 1, 0, 1, 1.0)
        """
        n = int(sets.shape[0])
        sizes = sets.sum(axis=1)
        hit = sets[np.arange(n), true_index] if n else np.zeros(0, dtype=bool)
        correct = int(hit.sum())
        return cls(
            n=n,
            correct=correct,
            multi_labelled=int((hit & (sizes > 1)).sum()),
            false_negatives=n - correct,
            empty=int((sizes == 0).sum()),
            wrong=int((~hit & (sizes > 0)).sum()),
            singleton_correct=int((hit & (sizes == 1)).sum()),
            coverage=correct / n if n else None,
            mean_labels=float(sizes.mean()) if n else None,
        )

    @property
    def singleton_rate(self) -> float | None:
        """``singleton_correct / n``: the set is exactly the true label; None when ``n == 0``.

        Examples
        --------
        >>> sets = np.array([[True, False], [True, True]])
        >>> SetMetrics.from_sets(sets, np.array([0, 0])).singleton_rate
        0.5
        """
        return self.singleton_correct / self.n if self.n else None

    @property
    def empty_rate(self) -> float | None:
        """``empty / n``: share of objects rejected (empty set); None when ``n == 0``.

        Examples
        --------
        >>> sets = np.array([[False, False], [True, True]])
        >>> SetMetrics.from_sets(sets, np.array([0, 0])).empty_rate
        0.5
        """
        return self.empty / self.n if self.n else None

    @property
    def multi_label_share(self) -> float | None:
        """``multi_labelled / correct``: the paper's "65 % / 89 % of them have several labels"."""
        return self.multi_labelled / self.correct if self.correct else None

    def to_dict(self) -> dict[str, float | int | None]:
        """Return the JSON form (the keys of ``rgbd-rbf evaluate --json``).

        Examples
        --------
        >>> d = SetMetrics.from_sets(np.array([[True, True]]), np.array([1])).to_dict()
        >>> d["correct"], d["multi_labelled"], d["coverage"]
        (1, 1, 1.0)
        """
        return asdict(self)


@dataclass(frozen=True)
class UnknownMetrics:
    """Objects whose true label the model was never taught: they measure rejection.

    Attributes
    ----------
    n : int
        Such objects.
    empty : int
        Those given an empty set (correctly rejected).
    mean_labels : float or None
        Mean set size; None when ``n == 0``.

    Examples
    --------
    >>> UnknownMetrics.from_sets(np.array([[False, False], [True, False]])).empty
    1
    """

    n: int
    empty: int
    mean_labels: float | None

    @classmethod
    def from_sets(cls, sets: np.ndarray) -> UnknownMetrics:
        """Count from ``sets (n, K) bool``.

        Examples
        --------
        >>> m = UnknownMetrics.from_sets(np.array([[False, False], [True, True]]))
        >>> m.n, m.empty, m.mean_labels
        (2, 1, 1.0)
        """
        sizes = sets.sum(axis=1)
        n = int(sets.shape[0])
        return cls(
            n=n, empty=int((sizes == 0).sum()), mean_labels=float(sizes.mean()) if n else None
        )

    def to_dict(self) -> dict[str, float | int | None]:
        """Return the JSON form.

        Examples
        --------
        >>> UnknownMetrics.from_sets(np.array([[False, False]])).to_dict()
        {'n': 1, 'empty': 1, 'mean_labels': 0.0}
        """
        return asdict(self)


@dataclass(frozen=True)
class SetReport:
    """Set metrics overall, per class (in the order of ``classes_``) and for unknown labels.

    Examples
    --------
    >>> r = set_metrics(np.array([[True, False]]), ["cup"], ["cup", "box"])
    >>> sorted(r.to_dict())
    ['overall', 'per_class', 'unknown']
    """

    overall: SetMetrics
    per_class: dict[str, SetMetrics]
    unknown: UnknownMetrics

    def worst_class(self) -> tuple[str, SetMetrics] | None:
        """Return the class with the lowest coverage (first in ``classes_`` order on ties).

        Returns
        -------
        (name, SetMetrics) or None
            None when no class has an object.

        Examples
        --------
        >>> sets = np.array([[True, False], [True, False]])
        >>> r = set_metrics(sets, ["cup", "box"], ["cup", "box"])
        >>> r.worst_class()[0], r.worst_class()[1].coverage
        ('box', 0.0)
        """
        if not self.per_class:
            return None
        name = min(self.per_class, key=lambda k: self.per_class[k].coverage or 0.0)
        return str(name), self.per_class[name]

    def to_dict(self) -> dict[str, object]:
        """Return the JSON form: ``overall``, ``per_class`` (name → counts) and ``unknown``.

        Examples
        --------
        >>> r = set_metrics(np.array([[True, False], [False, False]]), ["cup", "?"], ["cup", "box"])
        >>> d = r.to_dict()
        >>> d["per_class"]["cup"]["correct"], d["unknown"]["n"], d["unknown"]["empty"]
        (1, 1, 1)
        """
        return {
            "overall": self.overall.to_dict(),
            "per_class": {name: m.to_dict() for name, m in self.per_class.items()},
            "unknown": self.unknown.to_dict(),
        }


def _check_sets(sets: object, n_true: int, n_classes: int) -> np.ndarray:
    arr = np.asarray(sets)
    if arr.ndim != 2 or arr.shape != (n_true, n_classes):
        raise InputError(
            f"label sets must be a boolean array of shape (n_objects, n_classes) = "
            f"({n_true}, {n_classes}); got shape {arr.shape}"
        )
    if arr.dtype != bool:
        raise InputError(f"label sets must be a boolean array; got dtype {arr.dtype}")
    return arr


def set_metrics(
    sets: np.ndarray, y_true: Sequence[Any] | np.ndarray, classes: Sequence[Any] | np.ndarray
) -> SetReport:
    """Count correct, multi-labelled, empty … sets overall and per class.

    Parameters
    ----------
    sets : (n, K) bool
        Label sets, columns in the order of ``classes`` (``RBFSetClassifier.predict_set``).
    y_true : (n,) labels
        True label of each object; labels not in ``classes`` go to ``unknown``.
    classes : (K,) labels
        The model's ``classes_``.

    Returns
    -------
    SetReport
        ``overall`` and ``per_class`` over known labels (classes with no object are left out),
        ``unknown`` over the rest.

    Raises
    ------
    InputError
        If ``sets`` is not boolean of shape ``(len(y_true), len(classes))``.

    Examples
    --------
    >>> sets = np.array([[True, False], [True, True], [False, False], [False, True]])
    >>> r = set_metrics(sets, ["cup", "box", "box", "ball"], ["cup", "box"])
    >>> r.overall.n, r.overall.correct, r.overall.multi_labelled, r.overall.empty
    (3, 2, 1, 1)
    >>> r.unknown.n, r.unknown.empty
    (1, 0)
    """
    y = np.asarray(y_true).astype(str)
    names = np.asarray(classes).astype(str)
    arr = _check_sets(sets, y.shape[0], names.shape[0])
    lookup = {name: k for k, name in enumerate(names)}
    true_index = np.array([lookup.get(label, -1) for label in y], dtype=np.intp)
    known = true_index >= 0
    per_class = {
        name: SetMetrics.from_sets(arr[true_index == k], true_index[true_index == k])
        for k, name in enumerate(names)
        if np.any(true_index == k)
    }
    return SetReport(
        overall=SetMetrics.from_sets(arr[known], true_index[known]),
        per_class=per_class,
        unknown=UnknownMetrics.from_sets(arr[~known]),
    )


def top1_accuracy(y_pred: Sequence[Any] | np.ndarray, y_true: Sequence[Any] | np.ndarray) -> float:
    """Fraction of point predictions equal to the true label.

    Parameters
    ----------
    y_pred, y_true : (n,) labels
        Compared as strings, so ``1`` and ``"1"`` match.

    Raises
    ------
    InputError
        If the lengths differ or are zero.

    Examples
    --------
    >>> top1_accuracy(["cup", "box", "box"], ["cup", "box", "cup"])
    0.6666666666666666
    """
    pred = np.asarray(y_pred).astype(str)
    true = np.asarray(y_true).astype(str)
    if pred.shape != true.shape or pred.ndim != 1 or pred.size == 0:
        raise InputError(
            f"y_pred and y_true must be non-empty 1-D arrays of the same length; "
            f"got shapes {pred.shape} and {true.shape}"
        )
    return float(np.mean(pred == true))
