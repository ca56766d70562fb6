"""Save and load a trained `RBFSetClassifier` without pickle: one ``.npz`` file.

The file is a plain numpy ``.npz`` (a zip of ``.npy`` arrays, each with a CRC-32) holding

* ``header``: a JSON document stored as a ``uint8`` array: ``format`` ("rgbd-rbf-model"),
  ``format_version`` (`FORMAT_VERSION`; older versions load, see below),
  ``library_version``, ``estimator`` ("RBFSetClassifier"), ``params`` (``get_params()``),
  ``classes`` with their ``classes_dtype``, ``groups``, ``group_names``, ``n_features_in``,
  ``sigma`` and ``n_nodes`` (n_classes × n_groups);
* ``centers_{k}_{g}`` ``(n_nodes, n_columns_g)`` float64 and ``weights_{k}_{g}``
  ``(n_nodes,)`` float64: the nodes of the network of class ``k`` and group ``g``;
* since format version 2, the learned state of the options beyond the paper:
  ``learned_input_shift`` / ``learned_input_scale`` ``(n_features,)`` float64 (the frozen
  global scaling), ``learned_log_columns`` ``(m,)`` int64, ``learned_pooled`` ``(2,)``
  float64 (pooled conformal threshold, NaN if uncalibrated, and 1.0/0.0 for its exactness),
  and one ``learned_<name>`` per per-class value of
  ``rgbd_rbf.classify.CLASS_VALUES`` (``class_shift``, ``class_scale``,
  ``group_weights``, ``thresholds``, ``calibration_scale``, ``coverage_exact``,
  ``n_calibration``), stacked over the classes. Version 1 files (no such entries:
  paper-faithful models) still load, with the neutral values of those arrays;
* since format version 3: ``learned_relative_margin`` ``(1,)`` float64, the margin of the
  relative rule (``inf`` when off, else ``>= 1``). Version 1 and 2 files load with the rule
  off, which is what they were written with;
* since format version 4: ``learned_novelty`` ``(1,)`` float64, the frozen threshold of the
  novelty score of ``novelty="nearest-node"`` (NaN when off). Older files load with it off;
* since format version 5: ``exemplars_{k}`` ``(m_k, n_features)`` float64, the training
  samples class ``k`` keeps beside its nodes (``exemplars=<m>``; ``m_k = 0`` when none are
  kept). Older files load with none kept, which is what they were written with;
* since format version 6 (same entries): the parameters ``form_cues`` (then the model's
  arrays have ``n_features_in + 7`` columns, the seven form cues appended, and a last
  group ``"form"``) and ``exemplars="all"``. Older files have neither, and answer as
  they did;
* since format version 7 (same entries): the parameter ``novelty_accept`` (the novelty
  threshold ``learned_novelty`` is then bounded by the unknown objects it accepts; the
  file stores the bounded threshold). Older files have none, and answer as they did.
* since format version 8 (same entries): the parameters ``novelty_scale`` (the novelty then
  divides each class's distance by its stored ``calibration_scale``; ``learned_novelty``
  is on that scale) and ``group_scale`` (its weights are folded into
  ``learned_input_scale``). Older files have neither, and answer as they did.
* since format version 9 (same entries): the parameter ``novelty_metric`` (``"euclidean"``:
  the novelty's exemplar distance is one norm over every column, and ``learned_novelty`` is
  in that norm). Older files have ``"sum"``, and answer as they did.

The arrays are those of `rgbd_rbf.classify.ClassifierState.to_arrays`, and loading rebuilds
the state with `~rgbd_rbf.classify.ClassifierState.from_arrays`: this module knows the file,
the classifier knows its state. Loading checks everything against the header, so a
truncated, tampered or newer-format file gives a `ModelFileError` naming the file instead of
a wrong model. It reads the zip members itself (`rgbd_rbf.models._archive`) with numpy's
``.npy`` header parser rather than ``numpy.load``, so that sizes are checked before anything
is inflated or allocated (the
members' declared sizes against the file's, each array's shape against its member's size): a
header that lies, a zip bomb or an object array (which would need unpickling) is refused
unread. Nothing is ever unpickled.
"""

from __future__ import annotations

import json
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf._runtime.limits import check_nesting
from rgbd_rbf._version import __version__
from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.models._archive import read_archive
from rgbd_rbf.models._header import build_state

if TYPE_CHECKING:  # the classifier is imported when a model is read or written
    from rgbd_rbf.classify import RBFSetClassifier, SetPredictor
    from rgbd_rbf.datasets.table import FeatureSettings

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "load_model",
    "load_model_and_metadata",
    "load_predictor",
    "load_predictor_and_metadata",
    "read_model_metadata",
    "save_model",
]

FORMAT_NAME = "rgbd-rbf-model"
FORMAT_VERSION = 9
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


def _header(model: RBFSetClassifier) -> dict[str, Any]:
    """Return the JSON header of a fitted model."""
    params = {k: _json_value(v, k) for k, v in model.get_params(deep=False).items()}
    state = model.state_
    classes = state.classes
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "library_version": __version__,
        "estimator": type(model).__name__,
        "params": params,
        "classes": _json_value(classes.tolist(), "classes"),
        "classes_dtype": "object" if classes.dtype == object else classes.dtype.str,
        "groups": [g.tolist() for g in state.groups],
        "group_names": list(state.group_names),
        "n_features_in": int(model.n_features_in_),
        "sigma": state.sigma.tolist(),
        "n_nodes": state.n_nodes.tolist(),
    }


def save_model(
    model: RBFSetClassifier,
    path: str | PathLike[str],
    *,
    settings: FeatureSettings | None = None,
    metadata: dict[str, Any] | None = None,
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
    settings : FeatureSettings or None
        The signature settings the model was trained on, recorded as the metadata's
        ``features`` entry: `rgbd_rbf.models.TrainedModel.load` and the command line apply
        the model with them. A file saved without them (and without a ``features`` entry in
        ``metadata``) records no signature: the command line refuses it, saying so, rather
        than guess.
    metadata : dict or None
        JSON values stored beside the model (the preset, the manifest, …); read back with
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
    if metadata is not None and not isinstance(metadata, dict):
        raise InputError(f"metadata must be a dict of JSON values; got {type(metadata).__name__}")
    if settings is not None:
        metadata = {"features": _settings_entry(settings), **(metadata or {})}
    if metadata is not None:
        header_doc["metadata"] = _json_value(metadata, "metadata")
    header = json.dumps(header_doc).encode("utf-8")
    arrays = {
        "header": np.frombuffer(header, dtype=np.uint8),
        **model.state_.to_arrays(FORMAT_VERSION),
    }
    from rgbd_rbf.io import atomic_write

    return atomic_write(path, lambda fh: np.savez(fh, allow_pickle=False, **arrays))


def _settings_entry(settings: FeatureSettings) -> dict[str, Any]:
    """Return the ``features`` metadata entry of signature settings (clean, units, colour).

    ``surface`` is recorded only when on: a file of the twelve-number signature stays
    readable by versions of the library from before the surface cues, and a file with them
    is refused by those versions with their message about an unknown setting.
    """
    from rgbd_rbf.datasets.table import FeatureSettings

    if not isinstance(settings, FeatureSettings):
        raise InputError(
            f"settings must be a rgbd_rbf.datasets.FeatureSettings; got {type(settings).__name__}"
        )
    return settings.entry()


def load_model(path: str | PathLike[str]) -> RBFSetClassifier:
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
    header, arrays = read_archive(path, _read_header)
    return _build_model(path, header, arrays)


def _read_header(path: str | PathLike[str], raw: np.ndarray) -> dict[str, Any]:
    """Decode and check the header's format entries."""
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise ModelFileError(path, "the 'header' entry is not a uint8 JSON string")
    text = raw.tobytes().decode("utf-8")
    check_nesting(text, path, error=ModelFileError)  # json recurses once per level
    header = json.loads(text)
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


def load_model_and_metadata(
    path: str | PathLike[str],
) -> tuple[RBFSetClassifier, dict[str, Any]]:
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
    header, arrays = read_archive(path, _read_header)
    return _build_model(path, header, arrays), dict(header.get("metadata", {}))


def _build_model(
    path: str | PathLike[str], header: dict[str, Any], arrays: dict[str, np.ndarray]
) -> RBFSetClassifier:
    """Rebuild the estimator from a checked header and its arrays."""
    from rgbd_rbf.classify import RBFSetClassifier

    state, options = build_state(path, header, arrays)
    return RBFSetClassifier.from_state(state, **options.params())


def load_predictor(path: str | PathLike[str]) -> SetPredictor:
    """Read a model written by `save_model` for prediction only, without scikit-learn.

    The file is checked whole as by `load_model`; the `SetPredictor` answers exactly as
    the `RBFSetClassifier` that `load_model` returns (same label sets, scores and labels),
    but reading it imports neither scikit-learn nor SciPy: what ``rgbd-rbf classify`` uses,
    so that the command starts fast. Use `load_model` to train further or for scikit-learn.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    SetPredictor

    Raises
    ------
    ModelFileError
        As `load_model`.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from rgbd_rbf import RBFSetClassifier, save_model
    >>> clf = RBFSetClassifier().fit([[0.0], [1.0], [5.0], [6.0]], ["a", "a", "b", "b"])
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     path = save_model(clf, pathlib.Path(tmp) / "model.npz")
    ...     load_predictor(path).predict_set([[5.5]]).tolist()
    [[False, True]]
    """
    return load_predictor_and_metadata(path)[0]


def load_predictor_and_metadata(
    path: str | PathLike[str],
) -> tuple[SetPredictor, dict[str, Any]]:
    """Read a model for prediction and its metadata in one pass (`load_predictor`).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    (SetPredictor, dict)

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
    ...     predictor, meta = load_predictor_and_metadata(path)
    >>> predictor.classes_.tolist(), meta
    (['a'], {'units': 'si'})
    """
    from rgbd_rbf.classify import SetPredictor

    header, arrays = read_archive(path, _read_header)
    state, options = build_state(path, header, arrays)
    return SetPredictor(state, options), dict(header.get("metadata", {}))
