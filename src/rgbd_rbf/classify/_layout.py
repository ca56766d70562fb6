"""A state in a model file's arrays: writing them, reading them back, and the checks on each entry.

Every check raises `StateError` with a message naming the entry; `rgbd_rbf.models.persistence`
reports it as a `ModelFileError` naming the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ..rbf import GaussianRBFNetwork
from ._class_model import CLASS_VALUES, ClassModel, ClassValue, StateError
from ._cues import FORM_CUE_NAMES, model_groups
from ._groups import resolve_groups
from ._params import Options
from ._transform import log_columns

if TYPE_CHECKING:
    from ._state import ClassifierState

__all__ = [
    "StateLayout",
    "check_learned",
    "in_format",
    "read_exemplars",
    "read_network",
    "read_state_arrays",
    "saved_margin",
    "saved_novelty",
    "set_class_value",
    "state_arrays",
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


def state_arrays(state: ClassifierState, version: int) -> dict[str, np.ndarray]:
    """Return a state's learned arrays by model-file entry name (`ClassifierState.to_arrays`)."""
    arrays = {
        "learned_input_shift": np.asarray(state.input_shift, dtype=np.float64),
        "learned_input_scale": np.asarray(state.input_scale, dtype=np.float64),
        "learned_log_columns": np.asarray(state.log_columns, dtype=np.int64),
        "learned_pooled": np.array(
            [state.pooled_threshold, float(state.pooled_exact)], dtype=np.float64
        ),
    }
    for value in in_format(version):
        arrays["learned_" + value.name] = state.stacked(value.field).astype(value.file_dtype)
    if version >= 3:
        arrays["learned_relative_margin"] = np.array([state.relative_margin], np.float64)
    if version >= 4:
        arrays["learned_novelty"] = np.array([state.novelty_threshold], np.float64)
    for k, model in enumerate(state.models):
        for g, net in enumerate(model.networks):
            arrays[f"centers_{k}_{g}"] = np.ascontiguousarray(net.centers_, np.float64)
            arrays[f"weights_{k}_{g}"] = np.ascontiguousarray(net.weights_, np.float64)
        if version >= 5:
            kept = np.asarray(model.exemplars, np.float64).reshape(-1, state.n_features)
            arrays[f"exemplars_{k}"] = np.ascontiguousarray(kept)
    return arrays


def read_state_arrays(
    state: ClassifierState,
    arrays: dict[str, np.ndarray],
    layout: StateLayout,
    options: Options,
    version: int,
) -> None:
    """Fill a neutral ``state`` from a model file's ``arrays`` (`ClassifierState.from_arrays`).

    Raises
    ------
    StateError
        An entry missing or unexpected, of another dtype or shape than ``layout`` implies,
        or holding values no fit gives.
    """
    n_classes, n_groups = len(layout.classes), len(layout.groups)
    nodes = {f"{kind}_{k}_{g}" for kind in ("centers", "weights")
             for k in range(n_classes) for g in range(n_groups)}  # fmt: skip
    nodes |= {f"exemplars_{k}" for k in range(n_classes)} if version >= 5 else set()
    expected = nodes | (set(state_arrays(state, version)) - nodes if version >= 2 else set())
    if set(arrays) != expected:
        problems = sorted(set(arrays) ^ expected)
        raise StateError(f"network arrays missing or unexpected: {problems}")
    if version >= 2:
        _read_learned(state, arrays, options, version)
    for k, model in enumerate(state.models):
        model.networks = [
            read_network(arrays, k, g, layout, options, state.rng)
            for g in range(len(layout.groups))
        ]
        if version >= 5:
            model.exemplars = read_exemplars(arrays, k, layout, options)
    if version < 5 and options.exemplars is not None:
        raise StateError(
            f"exemplars={options.exemplars!r} but a format-{version} file holds no "
            "exemplars (they came with format 5)"
        )
    if version < 6 and (options.form_cues or options.exemplars == "all"):
        raise StateError(
            f"form_cues={options.form_cues!r}, exemplars={options.exemplars!r} in a "
            f"format-{version} file (form cues and exemplars='all' came with format 6)"
        )
    if version < 7 and options.novelty_accept is not None:
        raise StateError(
            f"novelty_accept={options.novelty_accept!r} in a format-{version} file (the "
            "novelty bound came with format 7)"
        )
    if version < 8 and (options.novelty_scale is not None or options.group_scale is not None):
        raise StateError(
            f"novelty_scale={options.novelty_scale!r}, group_scale={options.group_scale!r} in "
            f"a format-{version} file (they came with format 8)"
        )
    if version < 9 and options.novelty_metric != "sum":
        raise StateError(
            f"novelty_metric={options.novelty_metric!r} in a format-{version} file (it came "
            "with format 9)"
        )


def _read_learned(
    state: ClassifierState, arrays: dict[str, np.ndarray], options: Options, version: int
) -> None:
    """Set the version-2/3 values from their entries, checked against the neutral ones."""
    for name, like in state_arrays(state, version).items():
        if name.startswith("learned_"):
            check_learned(name, arrays[name], like)
    columns = arrays["learned_log_columns"]
    if ((columns < 0) | (columns >= state.n_features)).any():
        raise StateError(f"learned_log_columns holds columns outside 0..{state.n_features - 1}")
    if (arrays["learned_input_scale"] <= 0).any() or (arrays["learned_class_scale"] <= 0).any():
        raise StateError("a learned scale is not > 0")
    state.input_shift = arrays["learned_input_shift"]
    state.input_scale = arrays["learned_input_scale"]
    state.log_columns = columns
    state.pooled_threshold = float(arrays["learned_pooled"][0])
    state.pooled_exact = bool(arrays["learned_pooled"][1])
    for k, model in enumerate(state.models):
        for value in in_format(version):
            set_class_value(model, value, arrays["learned_" + value.name][k])
    if version >= 3:
        state.relative_margin = saved_margin(arrays["learned_relative_margin"], options)
    if version >= 4:
        state.novelty_threshold = saved_novelty(arrays["learned_novelty"], options)
    elif options.novelty is not None:
        raise StateError(
            f"novelty={options.novelty!r} but a format-{version} file holds no novelty "
            "threshold (it came with format 4)"
        )


def in_format(version: int) -> list[ClassValue]:
    """Return the per-class values a model file of format ``version`` holds."""
    return [value for value in CLASS_VALUES if value.since <= version]
