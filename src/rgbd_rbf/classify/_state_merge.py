"""Joining the states of disjoint classes trained apart into one (parallel training).

Each class's `ClassModel` depends on its own samples only, so classes trained in separate
processes join into one `ClassifierState` by sorting their models together; what the classes
share (the feature groups, the frozen input transform, the pooled threshold, the relative
margin, the novelty threshold, the form cues) must then be equal in every part.
`ClassifierState.merge` and `ClassifierState.shared_differences` are these two functions.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from ._state import ClassifierState

__all__ = ["merge_states", "shared_differences"]

# the state's shared values beside its groups: equal in every part of a merge
_SHARED_ARRAYS = (
    "log_columns", "input_shift", "input_scale", "pooled_threshold", "pooled_exact",
    "relative_margin", "novelty_threshold", "form_cues",
)  # fmt: skip


def shared_differences(state: ClassifierState, other: ClassifierState) -> list[str]:
    """Name the shared (not per-class) values of ``state`` that differ from ``other``'s.

    Examples
    --------
    >>> from rgbd_rbf.classify import ClassifierState, Options
    >>> signature = ClassifierState.empty(Options(), 12)
    >>> shared_differences(signature, ClassifierState.empty(Options(form_cues=True), 12))
    ['groups', 'group_names', 'input_shift', 'input_scale', 'form_cues']
    """
    out = [] if _same_list(state.groups, other.groups) else ["groups"]
    if state.group_names != other.group_names:
        out.append("group_names")
    for name in _SHARED_ARRAYS:
        a, b = np.asarray(getattr(state, name)), np.asarray(getattr(other, name))
        if not np.array_equal(a, b, equal_nan=a.dtype.kind == "f"):
            out.append(name)
    return out


def merge_states(parts: list[ClassifierState]) -> ClassifierState:
    """Return `ClassifierState.merge` of ``parts`` (documented there): new, the parts copied.

    Examples
    --------
    >>> from rgbd_rbf.classify import ClassifierState, Options
    >>> two = ClassifierState.empty(Options(), 2)
    >>> merge_states([two, two]).classes.tolist()
    []
    >>> try:
    ...     merge_states([two, ClassifierState.empty(Options(), 3)])
    ... except ValueError as err:
    ...     print(err)
    the states differ in their shared values ['groups', 'input_shift', 'input_scale']
    """
    classes = np.concatenate([p.classes for p in parts])
    if len(np.unique(classes)) != len(classes):
        raise InputError(f"a class is in several states: {classes.tolist()}")
    for other in parts[1:]:
        differ = shared_differences(parts[0], other)
        if differ:
            raise InputError(f"the states differ in their shared values {differ}")
    merged = copy.deepcopy(parts[0])
    merged.classes, merged.models = merged.classes[:0], []
    for part in parts:
        merged.add(part.classes, copy.deepcopy(part.models))
    return merged


def _same_list(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
