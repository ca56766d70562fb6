"""From a model file's checked header to the classifier's state (private; see `persistence`).

`persistence` reads the file and checks its format entries; this module checks the JSON type
of every other header entry before anything becomes an array (a wrong type is refused by
name, never caught as a TypeError), then rebuilds the options, the layout and the
`rgbd_rbf.classify.ClassifierState` without scikit-learn.
"""

from __future__ import annotations

import re
from os import PathLike
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.errors import ModelFileError

if TYPE_CHECKING:  # the classifier is imported when a model is read
    from rgbd_rbf.classify import ClassifierState, Options, StateLayout

__all__ = ["build_state"]

# what save_model writes for label arrays: numpy's dtype.str of bool, int, uint, float, str
_LABEL_DTYPE = re.compile(r"[<>|=]?[biufU][0-9]{1,4}")


def build_state(
    path: str | PathLike[str], header: dict[str, Any], arrays: dict[str, np.ndarray]
) -> tuple[ClassifierState, Options]:
    """Rebuild the learned state and its options from a checked header (no scikit-learn)."""
    from rgbd_rbf.classify import ClassifierState, Options, StateError

    if header["estimator"] != "RBFSetClassifier":
        raise ModelFileError(path, f"holds a {header['estimator']!r}, not an RBFSetClassifier")
    _check_header_types(path, header)
    try:
        # the estimator's defaults are the Options' (a test checks they agree)
        params = _params(header["params"], Options().params())
        # Options documents ValueError (our InputError, the parameter rules' or a
        # combination's); numpy's array conversions in _layout ValueError / OverflowError
        # (the header's types are checked above, so nothing else can reach them)
        options = Options.from_params(params)
        layout = _layout(header, options)
        layout.check(options)
    except (ValueError, OverflowError) as err:
        raise ModelFileError(path, f"inconsistent header ({err})") from err
    try:
        state = ClassifierState.from_arrays(arrays, layout, options, header["format_version"])
    except StateError as err:
        raise ModelFileError(path, str(err)) from err
    return state, options


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_label(value: Any) -> bool:
    return isinstance(value, str | int | float)  # JSON scalars (bool is an int)


def _is_str(value: Any) -> bool:
    return isinstance(value, str)


def _nested(value: Any, leaf: Any, depth: int) -> bool:
    """Whether ``value`` is a list nested ``depth`` deep whose leaves pass ``leaf``."""
    if depth == 0:
        return bool(leaf(value))
    return isinstance(value, list) and all(_nested(v, leaf, depth - 1) for v in value)


# the JSON shape each header entry must have before it is turned into arrays:
# (what it must be, leaf check, list depth; depth 0 = the value itself)
_HEADER_TYPES: dict[str, tuple[str, Any, int]] = {
    "params": ("a JSON object", lambda v: isinstance(v, dict), 0),
    "classes": ("a list of labels", _is_label, 1),
    "classes_dtype": ("a string", _is_str, 0),
    "groups": ("a list of column lists", _is_int, 2),
    "group_names": ("a list of strings", _is_str, 1),
    "n_features_in": ("an integer", _is_int, 0),
    "sigma": ("a list of number lists", _is_number, 2),
    "n_nodes": ("a list of integer lists", _is_int, 2),
}


def _check_header_types(path: str | PathLike[str], header: dict[str, Any]) -> None:
    """Refuse a header entry of the wrong JSON type (checked, not caught as TypeError)."""
    for key, (what, leaf, depth) in _HEADER_TYPES.items():
        if not _nested(header[key], leaf, depth):
            raise ModelFileError(path, f"inconsistent header ({key!r} is not {what})")


def _params(saved: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    """Return the saved estimator parameters over the defaults; refuse unknown names."""
    unknown = sorted(set(saved) - set(defaults))
    if unknown:
        raise ValueError(f"unknown estimator parameters {unknown}")
    return {**defaults, **saved}


def _layout(header: dict[str, Any], options: Options) -> StateLayout:
    """Return the `StateLayout` the header records (its own checks come after).

    The header's ``n_features_in`` counts the input columns; the model columns are those
    and, with ``form_cues`` (format 6), the seven form cues appended to them.
    """
    from rgbd_rbf.classify import FORM_CUE_NAMES, StateLayout

    cues = len(FORM_CUE_NAMES) if options.form_cues else 0

    return StateLayout(
        classes=_classes(header["classes"], header["classes_dtype"]),
        groups=header["groups"],
        group_names=header["group_names"],
        n_features=header["n_features_in"] + cues,
        sigma=np.array(header["sigma"], dtype=np.float64),
        n_nodes=np.array(header["n_nodes"], dtype=np.int64),
    )


def _classes(values: list[Any], dtype: str) -> np.ndarray:
    """Return the labels with their saved numpy dtype (strings, integers, floats, booleans)."""
    if dtype == "object":
        classes = np.empty(len(values), dtype=object)
        classes[:] = values
    elif not isinstance(dtype, str) or not _LABEL_DTYPE.fullmatch(dtype):
        # checked before numpy parses it: np.dtype() evaluates parts of the string
        raise ValueError(f"classes dtype {dtype!r} is not a label dtype")
    elif np.dtype(dtype).kind in "biufU":
        classes = np.array(values, dtype=np.dtype(dtype))
    else:
        raise ValueError(f"classes dtype {dtype!r} is not a label dtype")
    if classes.ndim != 1 or len(classes) == 0 or len(np.unique(classes)) != len(classes):
        raise ValueError("classes must be a non-empty list of distinct labels")
    return classes
