"""Reading a state from a model file's arrays: its `StateLayout` and the checks on each entry.

Every check raises `StateError` with a message naming the entry; `rgbd_rbf.models.persistence`
reports it as a `ModelFileError` naming the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..rbf import GaussianRBFNetwork
from ._class_model import ClassModel, ClassValue, StateError
from ._cues import FORM_CUE_NAMES, model_groups
from ._groups import resolve_groups
from ._params import Options
from ._transform import log_columns

__all__ = [
    "StateLayout",
    "check_learned",
    "read_exemplars",
    "read_network",
    "saved_margin",
    "saved_novelty",
    "set_class_value",
]

# Values a learned entry may hold besides finite numbers: a threshold may be inf (a class
# that accepts everything), the pooled threshold is NaN when uncalibrated (checked apart)
_INFINITE_OK = ("learned_thresholds", "learned_pooled", "learned_relative_margin")


@dataclass(frozen=True, eq=False)
class StateLayout:
    """The shape of a state that a model file's header records (checked on reading).

    Attributes
    ----------
    classes : (K,) array
    groups : list of G lists of int
    group_names : list of G str
    n_features : int
    sigma : (K, G) float64
    n_nodes : (K, G) int64

    Examples
    --------
    >>> layout = StateLayout(np.array(["a"]), [[0]], ["all"], 1, np.ones((1, 1)), np.ones((1, 1)))
    >>> layout.check(Options())
    """

    classes: np.ndarray
    groups: list[list[int]]
    group_names: list[str]
    n_features: int
    sigma: np.ndarray
    n_nodes: np.ndarray

    def check(self, options: Options) -> None:
        """Raise ``ValueError`` unless the entries agree with each other and ``options``.

        Examples
        --------
        >>> wide = StateLayout(np.array(["a"]), [[0]], ["all"], 2, np.ones((1, 1)), np.ones((1, 1)))
        >>> try:
        ...     wide.check(Options())
        ... except ValueError as err:
        ...     print(err)
        the groups list 1 columns, not 2
        """
        n = self.n_features
        if not isinstance(n, int) or n < 1:
            raise ValueError(f"n_features_in is {n!r}")
        cues = len(FORM_CUE_NAMES) if options.form_cues else 0
        if not isinstance(self.groups, list) or not all(isinstance(g, list) for g in self.groups):
            raise ValueError("groups must be a list of column lists")
        if sum(len(g) for g in self.groups) != n:  # every column in exactly one group
            raise ValueError(f"the groups list {sum(len(g) for g in self.groups)} columns, not {n}")
        resolve_groups(self.groups, n)
        # the parameters must fit these columns too (what a fit with them would check)
        cols, names = model_groups(options, n - cues)
        if options.shape_transform in ("log", "log-var"):
            log_columns(cols, names, options.shape_transform)
        shape = (len(self.classes), len(self.groups))
        if len(self.group_names) != shape[1] or self.sigma.shape != shape:
            raise ValueError(f"{shape[0]} classes × {shape[1]} groups disagree with names/sigma")
        if self.n_nodes.shape != shape or (self.n_nodes < 0).any():
            raise ValueError(f"n_nodes must be {shape} counts >= 0")
        if not (np.isfinite(self.sigma).all() and (self.sigma > 0).all()):
            raise ValueError("sigma values must be finite and > 0")


def set_class_value(model: ClassModel, value: ClassValue, row: np.ndarray) -> None:
    """Set one class's value from its row of a stacked file entry (as a Python scalar)."""
    if value.dtype is np.bool_:
        setattr(model, value.field, bool(row))
    elif value.dtype is np.int64:
        setattr(model, value.field, int(row))
    elif row.ndim == 0:
        setattr(model, value.field, float(row))
    else:
        setattr(model, value.field, row)


def check_learned(name: str, array: np.ndarray, like: np.ndarray) -> None:
    """Raise unless ``array`` has the dtype and shape of ``like`` and no stray NaN/inf."""
    same_shape = array.shape == like.shape or (name == "learned_log_columns" and array.ndim == 1)
    if array.dtype != like.dtype or not same_shape:
        raise StateError(
            f"{name} is {array.dtype} {array.shape}; expected {like.dtype} {like.shape}"
        )
    if array.dtype.kind != "f":
        return
    if name == "learned_novelty":
        return  # NaN when off, checked against the parameter by `saved_novelty`
    values = array[1:] if name == "learned_pooled" else array
    if np.isnan(values).any() or (name not in _INFINITE_OK and not np.isfinite(values).all()):
        raise StateError(f"{name} holds NaN or infinite values")


def saved_margin(array: np.ndarray, options: Options) -> float:
    """Return the saved margin of the relative rule, checked against the parameter."""
    margin = float(array[0])
    param = options.relative_margin
    if np.isnan(margin) or margin < 1.0 or (param is None) != (margin == np.inf):
        raise StateError(
            f"learned_relative_margin is {margin!r}; expected inf for relative_margin=None, "
            f"else a number >= 1 (relative_margin={param!r})"
        )
    if param not in (None, "auto") and margin != float(param):
        raise StateError(f"learned_relative_margin is {margin!r} but relative_margin={param!r}")
    return margin


def saved_novelty(array: np.ndarray, options: Options) -> float:
    """Return the saved novelty threshold, checked against the ``novelty`` parameter.

    Examples
    --------
    >>> saved_novelty(np.array([np.nan]), Options())
    nan
    """
    threshold = float(array[0])
    on = options.novelty is not None
    if on != (np.isfinite(threshold) and threshold >= 0.0) or (not on and not np.isnan(threshold)):
        raise StateError(
            f"learned_novelty is {threshold!r}; expected NaN for novelty=None, else a finite "
            f"number >= 0 (novelty={options.novelty!r})"
        )
    return threshold


def read_network(
    arrays: dict[str, np.ndarray], k: int, g: int, layout: StateLayout, options: Options, rng: Any
) -> GaussianRBFNetwork:
    """Return the network of class ``k``, group ``g``, its arrays checked against the layout."""
    centers, weights = arrays[f"centers_{k}_{g}"], arrays[f"weights_{k}_{g}"]
    n_nodes, n_cols = int(layout.n_nodes[k, g]), len(layout.groups[g])
    for name, array, shape in (
        (f"centers_{k}_{g}", centers, (n_nodes, n_cols)),
        (f"weights_{k}_{g}", weights, (n_nodes,)),
    ):
        if array.dtype != np.float64 or array.shape != shape:
            raise StateError(
                f"{name} is {array.dtype} {array.shape}; the header says float64 {shape}"
            )
        if not np.isfinite(array).all():
            raise StateError(f"{name} holds NaN or infinite values")
    net = options.network(float(layout.sigma[k, g]), rng)
    net.centers_, net.weights_ = centers, weights
    return net


def _exemplar_limit(exemplars: int | str | None, array: np.ndarray) -> int:
    """Return the most exemplars a class may hold under the ``exemplars`` parameter."""
    if exemplars is None:
        return 0
    return max(len(array), 1) if exemplars == "all" else int(exemplars)


def read_exemplars(
    arrays: dict[str, np.ndarray], k: int, layout: StateLayout, options: Options
) -> np.ndarray:
    """Return class ``k``'s exemplars ``(m, F)``, checked: finite, ``m`` within the limit."""
    name = f"exemplars_{k}"
    array = arrays[name]
    limit = _exemplar_limit(options.exemplars, array)
    if array.dtype != np.float64 or array.ndim != 2 or array.shape[1] != layout.n_features:
        raise StateError(
            f"{name} is {array.dtype} {array.shape}; expected float64 (m, {layout.n_features})"
        )
    if len(array) > limit or (limit and not len(array)):
        raise StateError(
            f"{name} holds {len(array)} exemplars; exemplars={options.exemplars!r} keeps "
            f"1 to {limit} per class"
            if limit
            else f"{name} holds {len(array)} exemplars; exemplars=None keeps none"
        )
    if not np.isfinite(array).all():
        raise StateError(f"{name} holds NaN or infinite values")
    return array
