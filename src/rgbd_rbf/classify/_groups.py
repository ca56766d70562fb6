"""Feature groups: which columns of X each class's networks see (paper §V-B)."""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["SIGNATURE_GROUPS", "resolve_groups"]

# The four 3-column blocks of the 12-number signature (paper §IV), same names and order as
# rgbd_rbf.features.FEATURE_GROUPS; repeated here so that the classifier does not need the
# feature extraction stage.
SIGNATURE_GROUPS: dict[str, tuple[int, ...]] = {
    "size": (0, 1, 2),
    "mass": (3, 4, 5),
    "colour_mean": (6, 7, 8),
    "colour_var": (9, 10, 11),
}


def _check_columns(name: str, columns: Any, n_features: int) -> np.ndarray:
    """Return one group's column indices as int64, checking each is a valid column."""
    if isinstance(columns, str | bytes) or not isinstance(columns, Sequence | np.ndarray):
        raise InputError(
            f"group {name!r} must be a list of column indices; got {type(columns).__name__}"
        )
    cols = list(columns)
    if not cols:
        raise InputError(f"group {name!r} is empty; every group needs at least one column")
    for col in cols:
        if isinstance(col, bool) or not isinstance(col, numbers.Integral):
            raise InputError(f"group {name!r} holds {col!r}; column indices must be integers")
        if not 0 <= int(col) < n_features:
            raise InputError(
                f"group {name!r} holds column {col}; X has {n_features} columns (0 to "
                f"{n_features - 1})"
            )
    return np.asarray(cols, dtype=np.int64)


def _check_cover(groups: list[np.ndarray], n_features: int) -> None:
    """Raise unless the groups use every column of X exactly once."""
    counts = np.bincount(np.concatenate(groups), minlength=n_features)
    repeated = np.flatnonzero(counts > 1)
    missing = np.flatnonzero(counts == 0)
    if len(repeated):
        raise InputError(
            f"groups must use every column of X exactly once; column(s) {repeated.tolist()} "
            "appear in more than one group"
        )
    if len(missing):
        raise InputError(
            f"groups must cover every column of X exactly once; column(s) {missing.tolist()} "
            f"of the {n_features} are in no group"
        )


def resolve_groups(groups: Any, n_features: int) -> tuple[list[np.ndarray], list[str]]:
    """Turn a ``groups`` parameter into column index arrays and names.

    Parameters
    ----------
    groups : "auto", list of lists of int, or dict name -> list of int
        ``"auto"``: the four signature blocks (`SIGNATURE_GROUPS`) when X has 12 columns,
        else one group ``"all"`` of every column. A list gives groups named ``"group0"``,
        ``"group1"``, …; a dict gives them its keys as names. Every column must be used
        exactly once.
    n_features : int
        Number of columns of X.

    Returns
    -------
    groups : list of (n_columns_g,) int64 arrays
    names : list of str

    Examples
    --------
    >>> cols, names = resolve_groups({"shape": [0, 1], "colour": [2]}, 3)
    >>> [c.tolist() for c in cols], names
    ([[0, 1], [2]], ['shape', 'colour'])
    """
    if isinstance(groups, str):
        if groups != "auto":
            raise InputError(f"groups must be 'auto', a list or a dict; got {groups!r}")
        groups = SIGNATURE_GROUPS if n_features == 12 else {"all": list(range(n_features))}
    if isinstance(groups, Mapping):
        items = [(str(name), cols) for name, cols in groups.items()]
    elif isinstance(groups, Sequence):
        items = [(f"group{i}", cols) for i, cols in enumerate(groups)]
    else:
        raise InputError(f"groups must be 'auto', a list or a dict; got {type(groups).__name__}")
    if not items:
        raise InputError("groups is empty; give at least one group of columns")
    columns = [_check_columns(name, cols, n_features) for name, cols in items]
    _check_cover(columns, n_features)
    return columns, [name for name, _ in items]
