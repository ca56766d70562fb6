"""Save and load a trained `RBFSetClassifier` without pickle: one ``.npz`` file.

The file is a plain numpy ``.npz`` (a zip of ``.npy`` arrays, each with a CRC-32) holding

* ``header``: a JSON document stored as a ``uint8`` array: ``format`` ("rgbd-rbf-model"),
  ``format_version`` (1), ``library_version``, ``estimator`` ("RBFSetClassifier"),
  ``params`` (``get_params()``), ``classes`` with their ``classes_dtype``, ``groups``,
  ``group_names``, ``n_features_in``, ``sigma`` and ``n_nodes`` (n_classes × n_groups);
* ``centers_{k}_{g}`` ``(n_nodes, n_columns_g)`` float64 and ``weights_{k}_{g}``
  ``(n_nodes,)`` float64: the nodes of the network of class ``k`` and group ``g``;
* since format version 2, the learned state of the options beyond the paper (issue 6):
  ``learned_input_shift`` / ``learned_input_scale`` ``(n_features,)`` float64 (the frozen
  global scaling), ``learned_log_columns`` ``(m,)`` int64, ``learned_pooled`` ``(2,)``
  float64 (pooled conformal threshold, NaN if uncalibrated, and 1.0/0.0 for its exactness),
  and one ``learned_<name>`` per per-class array of
  ``rgbd_rbf.classify._robust.LEARNED_ARRAYS`` (``class_shift``, ``class_scale``,
  ``group_weights``, ``thresholds``, ``calibration_scale``, ``coverage_exact``,
  ``n_calibration``). Version 1 files (no such entries: paper-faithful models) still load,
  with the neutral values of those arrays;
* since format version 3: ``learned_relative_margin`` ``(1,)`` float64, the margin of the
  relative rule (``inf`` when off, else ``>= 1``). Version 1 and 2 files load with the rule
  off, which is what they were written with.

Loading checks everything against the header, so a truncated, tampered or newer-format file
gives a `ModelFileError` naming the file instead of a wrong model. It reads the zip members
itself with numpy's ``.npy`` header parser rather than ``numpy.load``, so that sizes are
checked before anything is inflated or allocated (the members' declared sizes against the
file's, each array's shape against its member's size): a header that lies, a zip bomb or an
object array (which would need unpickling) is refused unread. Nothing is ever unpickled.
"""

from __future__ import annotations

import json
import os
import re
import struct
import tokenize
import zipfile
import zlib
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ._version import __version__
from .errors import InputError, ModelFileError

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "load_model",
    "load_model_and_metadata",
    "read_model_metadata",
    "save_model",
]

FORMAT_NAME = "rgbd-rbf-model"
FORMAT_VERSION = 3
# What zipfile, numpy's .npy reader and json raise on damaged bytes (a flipped bit can land
# in a size, a compression-method or a flags field as well as in the data, caught by CRC-32).
# numpy parses an .npy header dict with the tokenizer: a damaged one raises TokenError or
# SyntaxError (found by atheris).
_CORRUPT_FILE_ERRORS = (
    OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, NotImplementedError,
    RuntimeError, struct.error, zlib.error, OverflowError, tokenize.TokenError, SyntaxError,
    MemoryError,
)  # fmt: skip
# A model's members unpack to about the file's size (np.savez stores them); compressed
# arrays of real nodes shrink a little. More than this is a damaged size or a zip bomb.
_MAX_INFLATION = 16
_INFLATION_SLACK = 4 << 20
# what save_model writes for label arrays: numpy's dtype.str of bool, int, uint, float, str
_LABEL_DTYPE = re.compile(r"[<>|=]?[biufU][0-9]{1,4}")
_HEADER_KEYS = {
    "format", "format_version", "library_version", "estimator", "params", "classes",
    "classes_dtype", "groups", "group_names", "n_features_in", "sigma", "n_nodes",
}  # fmt: skip


def _json_value(value: Any, name: str) -> Any:
    """Return ``value`` as plain JSON types, or raise for what JSON cannot hold exactly."""
    if isinstance(value, dict):
        return {str(k): _json_value(v, name) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_json_value(v, name) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise InputError(
        f"parameter {name!r} holds {type(value).__name__}, which a model file cannot store; "
        "use None, numbers, strings or lists (e.g. an int random_state)"
    )


def _header(model: Any) -> dict[str, Any]:
    """Return the JSON header of a fitted model."""
    params = {k: _json_value(v, k) for k, v in model.get_params(deep=False).items()}
    classes = model.classes_
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "library_version": __version__,
        "estimator": type(model).__name__,
        "params": params,
        "classes": _json_value(classes.tolist(), "classes"),
        "classes_dtype": "object" if classes.dtype == object else classes.dtype.str,
        "groups": [g.tolist() for g in model.groups_],
        "group_names": list(model.group_names_),
        "n_features_in": int(model.n_features_in_),
        "sigma": model.sigma_.tolist(),
        "n_nodes": model.n_nodes_.tolist(),
    }


def _learned_arrays(model: Any, version: int = FORMAT_VERSION) -> dict[str, np.ndarray]:
    """Return the state beyond the networks (format version >= 2), by entry name."""
    from .classify._robust import LEARNED_ARRAYS

    arrays = {
        "learned_input_shift": np.asarray(model.input_shift_, dtype=np.float64),
        "learned_input_scale": np.asarray(model.input_scale_, dtype=np.float64),
        "learned_log_columns": np.asarray(model.log_columns_, dtype=np.int64),
        "learned_pooled": np.array(
            [model.pooled_threshold_, float(model.pooled_exact_)], dtype=np.float64
        ),
    }
    for name in LEARNED_ARRAYS:
        value = getattr(model, name)
        kind = np.int64 if name == "n_calibration_" else np.float64
        arrays["learned_" + name.rstrip("_")] = np.asarray(value, dtype=kind)
    if version >= 3:
        margin = getattr(model, "relative_margin_", np.inf)
        arrays["learned_relative_margin"] = np.array([margin], dtype=np.float64)
    return arrays


def _arrays(model: Any) -> dict[str, np.ndarray]:
    """Every network's nodes, by entry name."""
    arrays = _learned_arrays(model)
    for k, row in enumerate(model.networks_):
        for g, net in enumerate(row):
            arrays[f"centers_{k}_{g}"] = np.ascontiguousarray(net.centers_, dtype=np.float64)
            arrays[f"weights_{k}_{g}"] = np.ascontiguousarray(net.weights_, dtype=np.float64)
    return arrays


def save_model(
    model: Any, path: str | PathLike[str], *, metadata: dict[str, Any] | None = None
) -> Path:
    """Write a fitted `RBFSetClassifier` to one ``.npz`` file, atomically, without pickle.

    The file is written to a temporary file in the same folder, flushed to disk and renamed
    over ``path``, so ``path`` always holds either the old complete file or the new one.

    Parameters
    ----------
    model : RBFSetClassifier
        A fitted model; its parameters must be JSON values (e.g. an int ``random_state``).
    path : str or path-like
        Destination, written exactly as given (no suffix is added).
    metadata : dict or None
        JSON values stored beside the model (say, the signature settings it was trained
        on, so that ``classify`` computes the same signature); read back with
        `read_model_metadata`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rgbd_rbf import RBFSetClassifier, load_model, save_model
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0], [5.0], [6.0]], ["a", "a", "b", "b"])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_model(clf, pathlib.Path(tmp) / "model.npz")
    ...     load_model(path).predict([[5.5]]).tolist()
    ['b']
    """
    from sklearn.utils.validation import check_is_fitted

    check_is_fitted(model)
    path = Path(path)
    header_doc = _header(model)
    if metadata is not None:
        if not isinstance(metadata, dict):
            raise InputError(
                f"metadata must be a dict of JSON values; got {type(metadata).__name__}"
            )
        header_doc["metadata"] = _json_value(metadata, "metadata")
    header = json.dumps(header_doc).encode("utf-8")
    arrays = {"header": np.frombuffer(header, dtype=np.uint8), **_arrays(model)}
    from .io import atomic_write

    return atomic_write(path, lambda fh: np.savez(fh, allow_pickle=False, **arrays))


def load_model(path: str | PathLike[str]) -> Any:
    """Read a model written by `save_model`, checking it whole.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    RBFSetClassifier
        Fitted, with the same predictions as the saved model.

    Raises
    ------
    ModelFileError
        The file is missing, truncated, corrupted, tampered with (missing, extra or
        inconsistent entries, non-finite or non-float64 arrays), of another format, or
        written by a newer format version.

    Examples
    --------
    >>> from rgbd_rbf import load_model
    >>> try:
    ...     load_model("no-such-model.npz")
    ... except OSError as err:
    ...     print(type(err).__name__)
    ModelFileError
    """
    header, arrays = _read_file(path)
    return _build_model(path, header, arrays)


def _read_file(path: str | PathLike[str]) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read and check the header, then every array of a model file."""
    try:
        with open(path, "rb") as fh:  # opened here so that it is closed whatever happens
            size = os.fstat(fh.fileno()).st_size
            if size >= 4 and fh.read(4) != b"PK\x03\x04":
                raise ModelFileError(path, "not an .npz archive: not an rgbd-rbf model file")
            fh.seek(0)
            with zipfile.ZipFile(fh) as zf:
                return _read_entries(path, zf, size)
    except ModelFileError:
        raise
    except _CORRUPT_FILE_ERRORS as err:
        raise ModelFileError(path, f"cannot be read as a model file ({err!r})") from err


def _read_entries(
    path: str | PathLike[str], zf: zipfile.ZipFile, file_size: int
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read the header and every array of an open ``.npz`` zip, sizes checked first.

    Nothing is inflated or allocated beyond what the file can hold: the members' declared
    sizes are bounded by the file's size before reading (a zip bomb is refused unread), and
    each array's ``.npy`` header is checked against its member's size before its data is
    read. Object arrays are refused: nothing is ever unpickled.
    """
    infos = {info.filename: info for info in zf.infolist()}
    if len(infos) != len(zf.infolist()) or not all(n.endswith(".npy") for n in infos):
        raise ModelFileError(path, "not an .npz archive of distinct .npy members")
    declared = sum(info.file_size for info in infos.values())
    if declared > _MAX_INFLATION * file_size + _INFLATION_SLACK:
        raise ModelFileError(
            path,
            f"its members claim {declared} bytes unpacked from a {file_size}-byte file: "
            "refused unread (damaged, or a zip bomb)",
        )
    if "header.npy" not in infos:
        raise ModelFileError(path, "no 'header' entry: not an rgbd-rbf model file")
    header = _read_header(path, _read_npy(zf, infos["header.npy"]))
    arrays = {
        name[: -len(".npy")]: _read_npy(zf, info)
        for name, info in infos.items()
        if name != "header.npy"
    }
    return header, arrays


def _read_npy(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """One ``.npy`` member: header parsed, size checked, data read (CRC checked at the end)."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)  # ValueError without the .npy magic
        read_header = (
            np.lib.format.read_array_header_1_0
            if version == (1, 0)
            else np.lib.format.read_array_header_2_0
        )
        shape, fortran, dtype = read_header(fh)
        if dtype.hasobject:
            raise ValueError(
                f"member {info.filename!r} holds Python objects, which are never unpickled "
                "(allow_pickle=False)"
            )
        n_bytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
        if n_bytes > info.file_size:
            raise ValueError(
                f"member {info.filename!r} claims {n_bytes} bytes of data but holds at most "
                f"{info.file_size}"
            )
        data = fh.read(n_bytes)
        if len(data) != n_bytes or fh.read(1):  # also reaches EOF, where the CRC is checked
            raise ValueError(f"member {info.filename!r} does not hold exactly its array")
    array = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    return array.copy()


def _read_header(path: str | PathLike[str], raw: np.ndarray) -> dict[str, Any]:
    """Decode and check the header's format entries."""
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise ModelFileError(path, "the 'header' entry is not a uint8 JSON string")
    header = json.loads(raw.tobytes().decode("utf-8"))
    if not isinstance(header, dict) or header.get("format") != FORMAT_NAME:
        raise ModelFileError(path, f"not an rgbd-rbf model file (format is not {FORMAT_NAME!r})")
    version = header.get("format_version")
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise ModelFileError(path, f"bad format_version {version!r} in the header")
    if version > FORMAT_VERSION:
        raise ModelFileError(
            path,
            f"written with model format version {version} (library "
            f"{header.get('library_version')}); this rgbd-rbf {__version__} reads version "
            f"{FORMAT_VERSION}: upgrade rgbd-rbf",
        )
    if set(header) - {"metadata"} != _HEADER_KEYS:
        problems = sorted((set(header) - {"metadata"}) ^ _HEADER_KEYS)
        raise ModelFileError(path, f"header entries missing or unexpected: {problems}")
    if not isinstance(header.get("metadata", {}), dict):
        raise ModelFileError(path, "the header's 'metadata' entry is not a JSON object")
    return header


def read_model_metadata(path: str | PathLike[str]) -> dict[str, Any]:
    """Return the metadata stored by ``save_model(..., metadata=...)`` (``{}`` when none).

    The whole file is checked as by `load_model` first, so a damaged file is refused.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    dict

    Raises
    ------
    ModelFileError
        As `load_model`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rgbd_rbf import RBFSetClassifier, save_model
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_model(clf, pathlib.Path(tmp) / "m.npz", metadata={"units": "si"})
    ...     read_model_metadata(path)
    {'units': 'si'}
    """
    return load_model_and_metadata(path)[1]


def load_model_and_metadata(path: str | PathLike[str]) -> tuple[Any, dict[str, Any]]:
    """Read a model and its metadata in one pass (`load_model` + `read_model_metadata`).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    (RBFSetClassifier, dict)

    Raises
    ------
    ModelFileError
        As `load_model`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rgbd_rbf import RBFSetClassifier, save_model
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_model(clf, pathlib.Path(tmp) / "m.npz", metadata={"units": "si"})
    ...     model, meta = load_model_and_metadata(path)
    >>> model.classes_.tolist(), meta
    (['a'], {'units': 'si'})
    """
    header, arrays = _read_file(path)
    return _build_model(path, header, arrays), dict(header.get("metadata", {}))


def _build_model(path: str | PathLike[str], header: dict[str, Any], arrays: dict) -> Any:
    """Rebuild the estimator from a checked header and its arrays."""
    from .classify import RBFSetClassifier

    if header["estimator"] != RBFSetClassifier.__name__:
        raise ModelFileError(path, f"holds a {header['estimator']!r}, not an RBFSetClassifier")
    try:
        model = RBFSetClassifier(**header["params"])
        model._validate_params()
        _set_learned(model, header)
    except (TypeError, ValueError, KeyError, SyntaxError, OverflowError) as err:
        raise ModelFileError(path, f"inconsistent header ({err})") from err
    expected = {f"{kind}_{k}_{g}" for kind in ("centers", "weights")
                for k in range(len(model.classes_)) for g in range(len(model.groups_))}  # fmt: skip
    if header["format_version"] >= 2:
        expected |= set(_learned_arrays(model, header["format_version"]))
    if set(arrays) != expected:
        problems = sorted(set(arrays) ^ expected)
        raise ModelFileError(path, f"network arrays missing or unexpected: {problems}")
    if header["format_version"] >= 2:
        _set_learned_arrays(path, model, arrays, header["format_version"])
    model.networks_ = [
        [_network(path, model, arrays, k, g) for g in range(len(model.groups_))]
        for k in range(len(model.classes_))
    ]
    return model


def _set_learned(model: Any, header: dict[str, Any]) -> None:
    """Set ``classes_``, groups, ``sigma_`` and ``n_nodes_`` from the header, checking them."""
    from .classify._groups import resolve_groups

    n_features = header["n_features_in"]
    if not isinstance(n_features, int) or n_features < 1:
        raise ValueError(f"n_features_in is {n_features!r}")
    groups = header["groups"]
    if not isinstance(groups, list) or not all(isinstance(g, list) for g in groups):
        raise ValueError("groups must be a list of column lists")
    if sum(len(g) for g in groups) != n_features:  # every column in exactly one group
        raise ValueError(f"the groups list {sum(len(g) for g in groups)} columns, not {n_features}")
    model._start(n_features)
    model.n_features_in_ = n_features
    _neutral_state(model, len(header["classes"]), len(header["groups"]), n_features)
    model.groups_, _ = resolve_groups([list(g) for g in header["groups"]], n_features)
    model.group_names_ = [str(name) for name in header["group_names"]]
    model.classes_ = _classes(header["classes"], header["classes_dtype"])
    shape = (len(model.classes_), len(model.groups_))
    model.sigma_ = np.array(header["sigma"], dtype=np.float64)
    model.n_nodes_ = np.array(header["n_nodes"], dtype=np.int64)
    if len(model.group_names_) != shape[1] or model.sigma_.shape != shape:
        raise ValueError(f"{shape[0]} classes × {shape[1]} groups disagree with names/sigma")
    if model.n_nodes_.shape != shape or (model.n_nodes_ < 0).any():
        raise ValueError(f"n_nodes must be {shape} counts >= 0")
    if not (np.isfinite(model.sigma_).all() and (model.sigma_ > 0).all()):
        raise ValueError("sigma values must be finite and > 0")


def _neutral_state(model: Any, n_classes: int, n_groups: int, n_features: int) -> None:
    """State of a paper-faithful model (all a version-1 file implies), shapes of the header."""
    import math

    model.pooled_threshold_, model.pooled_exact_ = math.nan, False
    model.relative_margin_ = math.inf
    model.class_shift_ = np.zeros((n_classes, n_features))
    model.class_scale_ = np.ones((n_classes, n_features))
    model.group_weights_ = np.ones((n_classes, n_groups))
    model.thresholds_ = np.full(n_classes, math.log(2.0))
    model.calibration_scale_ = np.ones(n_classes)
    model.coverage_exact_ = np.zeros(n_classes, dtype=bool)
    model.n_calibration_ = np.zeros(n_classes, dtype=np.int64)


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


def _network(path: str | PathLike[str], model: Any, arrays: dict, k: int, g: int) -> Any:
    """Return the network of class ``k``, group ``g``, its arrays checked against the header."""
    centers, weights = arrays[f"centers_{k}_{g}"], arrays[f"weights_{k}_{g}"]
    n_nodes, n_cols = int(model.n_nodes_[k, g]), len(model.groups_[g])
    for name, array, shape in (
        (f"centers_{k}_{g}", centers, (n_nodes, n_cols)),
        (f"weights_{k}_{g}", weights, (n_nodes,)),
    ):
        if array.dtype != np.float64 or array.shape != shape:
            raise ModelFileError(
                path, f"{name} is {array.dtype} {array.shape}; the header says float64 {shape}"
            )
        if not np.isfinite(array).all():
            raise ModelFileError(path, f"{name} holds NaN or infinite values")
    net = model._network(float(model.sigma_[k, g]))
    net.centers_, net.weights_ = centers, weights
    return net


def _set_learned_arrays(path: str | PathLike[str], model: Any, arrays: dict, version: int) -> None:
    """Set the version-2/3 state from its arrays, checking shapes, dtypes and values."""
    neutral = _learned_arrays(model, version)  # the arrays of the model as _start left it
    for name, like in neutral.items():
        _check_learned(path, name, arrays[name], like)
    n_features = len(model.input_shift_)
    columns = arrays["learned_log_columns"]
    if ((columns < 0) | (columns >= n_features)).any():
        raise ModelFileError(path, f"learned_log_columns holds columns outside 0..{n_features - 1}")
    if (arrays["learned_input_scale"] <= 0).any() or (arrays["learned_class_scale"] <= 0).any():
        raise ModelFileError(path, "a learned scale is not > 0")
    model.input_shift_ = arrays["learned_input_shift"]
    model.input_scale_ = arrays["learned_input_scale"]
    model.log_columns_ = columns
    model.pooled_threshold_ = float(arrays["learned_pooled"][0])
    model.pooled_exact_ = bool(arrays["learned_pooled"][1])
    from .classify._robust import LEARNED_ARRAYS

    for name in LEARNED_ARRAYS:
        value = arrays["learned_" + name.rstrip("_")]
        setattr(model, name, value.astype(bool) if name == "coverage_exact_" else value)
    if version >= 3:
        model.relative_margin_ = _relative_margin(path, model, arrays["learned_relative_margin"])


def _relative_margin(path: str | PathLike[str], model: Any, array: np.ndarray) -> float:
    """Return the saved margin of the relative rule, checked against the parameter."""
    margin = float(array[0])
    param = model.relative_margin
    if np.isnan(margin) or margin < 1.0 or (param is None) != (margin == np.inf):
        raise ModelFileError(
            path,
            f"learned_relative_margin is {margin!r}; expected inf for relative_margin=None, "
            f"else a number >= 1 (relative_margin={param!r})",
        )
    if param not in (None, "auto") and margin != float(param):
        raise ModelFileError(
            path, f"learned_relative_margin is {margin!r} but relative_margin={param!r}"
        )
    return margin


def _check_learned(
    path: str | PathLike[str], name: str, array: np.ndarray, like: np.ndarray
) -> None:
    """Raise unless ``array`` has the dtype and shape of ``like`` and no stray NaN/inf."""
    same_shape = array.shape == like.shape or (name == "learned_log_columns" and array.ndim == 1)
    if array.dtype != like.dtype or not same_shape:
        raise ModelFileError(
            path, f"{name} is {array.dtype} {array.shape}; expected {like.dtype} {like.shape}"
        )
    if array.dtype.kind != "f":
        return
    # thresholds may be inf (a class that accepts everything); the pooled threshold is NaN
    # for an uncalibrated model
    values = array[1:] if name == "learned_pooled" else array
    infinite_ok = name in ("learned_thresholds", "learned_pooled", "learned_relative_margin")
    if np.isnan(values).any() or (not infinite_ok and not np.isfinite(values).all()):
        raise ModelFileError(path, f"{name} holds NaN or infinite values")
