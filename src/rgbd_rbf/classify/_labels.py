"""Checks on class labels: one kind (strings or numbers), no empty or repeated classes."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["check_label_kinds", "label_kind", "new_classes"]


def label_kind(labels: np.ndarray) -> str:
    """``"str"`` for string labels, ``"number"`` for numeric ones (bool counts as a number)."""
    if labels.dtype.kind in "US":
        return "str"
    if labels.dtype.kind == "O" and len(labels) and isinstance(labels.flat[0], str):
        return "str"
    return "number"


def check_label_kinds(y: Any, name: str = "y") -> None:
    """Raise if the labels mix strings and numbers (before numpy turns them all into strings).

    Examples
    --------
    >>> check_label_kinds(["cup", "box"])
    >>> try:
    ...     check_label_kinds(["cup", 3])
    ... except ValueError as err:
    ...     print(type(err).__name__)
    InputError
    """
    if isinstance(y, np.ndarray) and y.dtype != object:
        return  # a typed array holds one kind by construction
    values = np.asarray(y, dtype=object).ravel()
    first_str = next((v for v in values if isinstance(v, str)), None)
    first_num = next((v for v in values if isinstance(v, numbers.Number)), None)
    if first_str is not None and first_num is not None:
        raise InputError(
            f"{name} mixes string labels (e.g. {first_str!r}) with numbers (e.g. {first_num!r}); "
            "use one kind of label for every class"
        )


def new_classes(y: np.ndarray, classes: Any, known: np.ndarray | None) -> np.ndarray:
    """Return the classes a (partial) fit trains, checked to have samples and to be of one kind.

    Parameters
    ----------
    y : (n_samples,) labels of this call
    classes : array-like or None
        Labels to train (default: those of ``y``); each needs samples in ``y``.
    known : array or None
        ``classes_`` of an already fitted model; the new labels must be of the same kind.

    Returns
    -------
    (n_new,) sorted array of labels
    """
    present = np.unique(y)
    if classes is None:
        wanted = present
    else:
        check_label_kinds(classes, "classes")
        wanted = np.unique(np.asarray(classes))
        stray = np.setdiff1d(present, wanted)
        if len(stray):
            raise InputError(f"y holds label(s) {stray.tolist()} that are not in classes")
        empty = np.setdiff1d(wanted, present)
        if len(empty):
            raise InputError(
                f"class(es) {empty.tolist()} have no training samples in y (an empty class); "
                "each class needs at least one sample"
            )
    if known is not None:
        _check_same_kind(wanted, known)
    return wanted


def _check_same_kind(wanted: np.ndarray, known: np.ndarray) -> None:
    """Raise if new labels are of another kind (string / number) than the known ones."""
    if label_kind(wanted) != label_kind(known):
        raise InputError(
            f"the model's classes are {label_kind(known)} labels; the new ones "
            f"{wanted.tolist()} are {label_kind(wanted)} labels; use one kind of label"
        )
