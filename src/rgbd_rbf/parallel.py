"""Scale-out: a manifest's signatures and the per-class networks on several cores or a cluster.

Two back ends, one interface:

* **joblib** (installed with scikit-learn): ``n_jobs`` worker processes on this machine;
* **Dask** (optional extra ``rgbd-rbf[dask]``): a ``distributed.Client`` — a
  ``LocalCluster`` (``dask_client("local")``) or a running scheduler
  (``dask_client("tcp://HOST:PORT")``). Workers must see the manifest's files at the same
  paths (a shared file system) and have rgbd-rbf installed.

Both give results identical to the serial functions: signatures are computed row by row with
:func:`rgbd_rbf.datasets.cache.row_signature` (the same code as
:func:`~rgbd_rbf.datasets.compute_features`), and the paper's networks are independent per
class (§V-B: each class's networks see only that class's samples), so one class per task and a
merge of the fitted classes gives back the serial model exactly.
"""

from __future__ import annotations

import contextlib
import copy
import os
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .classify._robust import LEARNED_ARRAYS
from .datasets.cache import (
    DEFAULT_SETTINGS,
    FeatureCache,
    FeatureSettings,
    FeatureTable,
    cache_key,
    row_signature,
)
from .datasets.manifest import Manifest, ManifestReport, ManifestRow, RowProblem, load_manifest
from .errors import InputError

__all__ = [
    "compute_features_parallel",
    "coupled_options",
    "dask_client",
    "fit_parallel",
    "merge_class_models",
]

# fitted attributes of RBFSetClassifier with one row per class (the rest is shared): the
# networks and their sizes, and the classifier's own list of learned per-class arrays, so
# that a new per-class attribute there is merged here too
_PER_CLASS = ("classes_", "networks_", "sigma_", "n_nodes_", *LEARNED_ARRAYS)


# ----------------------------------------------------------------------------- back ends


@contextlib.contextmanager
def dask_client(address: str, n_workers: int | None = None) -> Iterator[Any]:
    """Open a ``distributed.Client``: ``"local"`` starts a LocalCluster, else connect.

    Parameters
    ----------
    address : str
        ``"local"``, or a scheduler address ``"tcp://HOST:PORT"``.
    n_workers : int, optional
        Workers of the local cluster (one thread each; default: the number of cores).

    Raises
    ------
    ImportError
        Dask is not installed (names the extra).

    Examples
    --------
    >>> with dask_client("local", n_workers=1) as client:  # doctest: +SKIP
    ...     client.submit(sum, [1, 2]).result()
    3
    """
    try:
        from distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "--dask needs the optional extra 'dask': pip install 'rgbd-rbf[dask]'"
        ) from err
    if address == "local":
        cluster = LocalCluster(
            n_workers=n_workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        with cluster, Client(cluster) as client:
            yield client
        return
    if not address.startswith(("tcp://", "tls://", "ucx://", "inproc://")):
        raise InputError(
            f"--dask must be 'local' or a scheduler address tcp://HOST:PORT; got {address!r}"
        )
    with Client(address) as client:
        yield client


def _check_jobs(n_jobs: int) -> int:
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int | np.integer) or n_jobs == 0:
        raise InputError(
            f"n_jobs must be a positive number of workers (or -1: all cores); got {n_jobs!r}"
        )
    return int(os.cpu_count() or 1) if n_jobs < 0 else int(n_jobs)


def _map(
    func: Callable[..., Any],
    items: Sequence[Any],
    shared: tuple[Any, ...],
    n_jobs: int,
    client: Any,
    on_done: Callable[[], None] = lambda: None,
) -> list[Any]:
    """``[func(item, *shared) for item in items]`` on joblib processes or a Dask client."""
    if client is not None:
        scattered = client.scatter(list(shared), broadcast=True) if shared else []
        futures = client.map(func, list(items), *[[s] * len(items) for s in scattered], pure=False)
        from distributed import as_completed

        for _ in as_completed(futures):
            on_done()
        return client.gather(futures)
    if n_jobs == 1:
        out = []
        for item in items:
            out.append(func(item, *shared))
            on_done()
        return out
    from joblib import Parallel, delayed

    results = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(func)(item, *shared) for item in items
    )
    out = []
    for r in results:
        out.append(r)
        on_done()
    return out


# ---------------------------------------------------------------------------- signatures


def _signature_chunk(
    rows: list[ManifestRow], settings: FeatureSettings, base: Path, cache: str | None
) -> list[tuple[np.ndarray | None, str | None]]:
    """Signatures of some rows (from/to the cache): ``(value, None)`` or ``(None, error)``."""
    store = FeatureCache(cache) if cache is not None else None
    out: list[tuple[np.ndarray | None, str | None]] = []
    for row in rows:
        try:
            key = cache_key(row, settings, base) if store is not None else ""
            value = store.get(key) if store is not None else None
            if value is None:
                value = row_signature(row, settings, base)
                if store is not None:
                    store.put(key, value)
            out.append((value, None))
        except (InputError, OSError) as err:
            out.append((None, str(err)))
    return out


def _cache_folder(cache: bool | str | os.PathLike[str] | FeatureCache | None) -> str | None:
    if cache is None or cache is False:
        return None
    if cache is True:
        return str(FeatureCache().folder)
    return str(cache.folder if isinstance(cache, FeatureCache) else cache)


def _chunks(rows: list[ManifestRow], n_chunks: int) -> list[list[ManifestRow]]:
    size = max(1, -(-len(rows) // max(1, n_chunks)))
    return [rows[i : i + size] for i in range(0, len(rows), size)]


def compute_features_parallel(
    manifest: Manifest | str | os.PathLike[str],
    *,
    n_jobs: int = 2,
    client: Any = None,
    settings: FeatureSettings = DEFAULT_SETTINGS,
    cache: bool | str | os.PathLike[str] | FeatureCache | None = True,
    progress: bool = True,
    strict: bool = False,
    chunks_per_worker: int = 4,
) -> FeatureTable:
    """:func:`~rgbd_rbf.datasets.compute_features` on ``n_jobs`` processes or a Dask cluster.

    Rows are cut into ``chunks_per_worker × workers`` chunks, each computed by one task (cache
    read and written by the workers; entries are written atomically, so workers never clash).
    The table is the serial one: same rows, same order, same numbers, same skipped rows.

    Parameters
    ----------
    manifest : Manifest or path-like
    n_jobs : int, default 2
        joblib worker processes (-1: every core; 1: in this process). Ignored with ``client``.
    client : distributed.Client, optional
        Run the tasks on this Dask cluster (see :func:`dask_client`).
    settings, cache, progress, strict
        As in :func:`~rgbd_rbf.datasets.compute_features`.
    chunks_per_worker : int, default 4
        More chunks balance the load better, fewer cost less overhead.

    Returns
    -------
    FeatureTable

    Raises
    ------
    InputError
        ``strict`` and a bad row (manifest and line named), a bad manifest, bad ``n_jobs``.

    Examples
    --------
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> m = load_sample_manifest()
    >>> table = compute_features_parallel(m, n_jobs=1, cache=False, progress=False)
    >>> bool((table.X == compute_features(m, cache=False, progress=False).X).all())
    True
    """
    workers = (
        _check_jobs(n_jobs) if client is None else max(1, len(client.scheduler_info()["workers"]))
    )
    if not isinstance(manifest, Manifest):
        manifest = load_manifest(manifest, strict=strict)
    base = manifest.path.parent
    chunks = _chunks(list(manifest.rows), workers * chunks_per_worker)
    with _progress(len(chunks), progress) as bar:
        parts = _map(
            _signature_chunk, chunks, (settings, base, _cache_folder(cache)), workers, client,
            lambda: bar.update(1),
        )  # fmt: skip
    results = [r for part in parts for r in part]
    return _table(manifest, results, settings, strict)


def _progress(total: int, enabled: bool) -> Any:
    import sys

    from tqdm.auto import tqdm

    return tqdm(
        total=total, desc="signatures (chunks)", disable=not (enabled and sys.stderr.isatty()),
        leave=False,
    )  # fmt: skip


def _table(
    manifest: Manifest,
    results: list[tuple[np.ndarray | None, str | None]],
    settings: FeatureSettings,
    strict: bool,
) -> FeatureTable:
    """Build the table of the rows that gave a signature; report (or raise) the others."""
    base = manifest.path.parent
    report = ManifestReport(
        manifest.report.path, manifest.report.n_rows, list(manifest.report.problems)
    )
    kept, values = [], []
    for row, (value, error) in zip(manifest.rows, results, strict=True):
        if error is not None:
            if strict:
                raise InputError(f"{manifest.path}: line {row.line}: {error}")
            report.problems.append(RowProblem(row.line, error))
            continue
        kept.append(row)
        values.append(value)

    def column(get: Callable[[ManifestRow], Any]) -> np.ndarray:
        return np.array([get(r) for r in kept], dtype=str)

    return FeatureTable(
        np.array(values, dtype=np.float64).reshape(-1, 12),
        column(lambda r: r.label),
        column(lambda r: r.object),
        column(lambda r: r.view),
        column(lambda r: r.split),
        column(lambda r: r.cells(base)["path"]),
        np.array([r.line for r in kept], dtype=np.int64),
        report,
        settings,
    )


# ------------------------------------------------------------------------------ training


def _fit_class(label: Any, X: np.ndarray, y: np.ndarray, params: dict[str, Any]) -> Any:
    """Train one class's networks alone (what a serial fit does for that class)."""
    from .classify import RBFSetClassifier

    mask = y == label
    return RBFSetClassifier(**params).fit(X[mask], y[mask])


def coupled_options(params: dict[str, Any]) -> list[str]:
    """Name the `RBFSetClassifier` parameters that make classes depend on each other.

    With none of them, each class trains alone and `fit_parallel` gives the serial model.

    Examples
    --------
    >>> coupled_options({"sigma_coef": 1.0}), coupled_options({"coverage": 0.9})
    ([], ['coverage'])
    """
    coupled = {
        "shuffle": params.get("shuffle", False) is not False,
        "coverage": params.get("coverage") is not None,
        "scaling": params.get("scaling") == "standard",
    }
    return [k for k, v in coupled.items() if v]


def _check_parallel_params(params: dict[str, Any]) -> None:
    """Refuse the options whose serial result depends on several classes at once."""
    names = coupled_options(params)
    if names:
        raise InputError(
            f"fit_parallel trains each class alone, but {names} couple the classes (shuffle "
            "draws one seed sequence for all networks; coverage pools every class's "
            "calibration scores; scaling='standard' uses all samples): use "
            "RBFSetClassifier(...).fit for these"
        )


def _degenerate(X: np.ndarray, y: np.ndarray, classes: np.ndarray, params: dict[str, Any]) -> bool:
    """Whether a class has one distinct sample, whose width eq. (5) pools over every class."""
    if params.get("sigma_single") is not None:
        return False
    return any(len(np.unique(X[y == label], axis=0)) < 2 for label in classes)


def fit_parallel(X: Any, y: Any, n_jobs: int = 2, *, client: Any = None, **params: Any) -> Any:
    """Fit an :class:`~rgbd_rbf.classify.RBFSetClassifier` with one class per worker.

    Each class's networks are trained alone (``RBFSetClassifier(**params).fit`` on that
    class's samples) by joblib processes or Dask tasks, then merged with
    :func:`merge_class_models`; the result equals ``RBFSetClassifier(**params).fit(X, y)``
    exactly (same nodes, weights, widths, outputs).

    Parameters
    ----------
    X : (n_samples, n_features) array-like of float
    y : (n_samples,) array-like of labels
    n_jobs : int, default 2
        joblib worker processes (-1: every core; 1: in this process). Ignored with ``client``.
    client : distributed.Client, optional
        Train on this Dask cluster.
    **params
        Parameters of ``RBFSetClassifier``.

    Returns
    -------
    RBFSetClassifier

    Raises
    ------
    InputError
        Options that couple the classes (``shuffle=True``, ``coverage``,
        ``scaling="standard"``), bad ``n_jobs``, or what ``RBFSetClassifier.fit`` raises.

    Notes
    -----
    A class with a single distinct sample gets its width from all the samples of the call
    (eq. (5) pooled, see ``sigma_single``); such data is fitted serially, to stay exact.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> X = np.array([[0.0], [0.2], [5.0], [5.3]])
    >>> y = ["cup", "cup", "box", "box"]
    >>> a = fit_parallel(X, y, n_jobs=1)
    >>> b = RBFSetClassifier().fit(X, y)
    >>> bool((a.decision_function(X) == b.decision_function(X)).all())
    True
    """
    from .classify import RBFSetClassifier

    _check_parallel_params(params)
    workers = _check_jobs(n_jobs) if client is None else 0
    X_arr = np.asarray(X, dtype=np.float64)
    y_arr = np.asarray(y)
    if X_arr.ndim != 2 or y_arr.ndim != 1 or len(X_arr) != len(y_arr):
        return RBFSetClassifier(**params).fit(X, y)  # let fit explain the shapes
    classes = np.unique(y_arr)
    if _degenerate(X_arr, y_arr, classes, params):
        return RBFSetClassifier(**params).fit(X_arr, y_arr)
    parts = _map(_fit_class, list(classes), (X_arr, y_arr, params), workers, client)
    return merge_class_models(parts)


def merge_class_models(parts: Sequence[Any]) -> Any:
    """Merge fitted ``RBFSetClassifier`` models of disjoint classes into one model.

    Every model must have the same parameters and feature groups; the per-class rows
    (networks, widths, per-class arrays) are joined in the order of the sorted classes, and
    what is shared (groups, feature count) must be identical in every part.

    Raises
    ------
    InputError
        No parts, a class in two parts, different parameters, or a shared fitted attribute
        that differs between parts (such a model cannot be merged class by class).

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> a = RBFSetClassifier().fit([[0.0], [0.1]], ["cup", "cup"])
    >>> b = RBFSetClassifier().fit([[5.0], [5.1]], ["box", "box"])
    >>> merge_class_models([a, b]).classes_.tolist()
    ['box', 'cup']
    """
    if not parts:
        raise InputError("merge_class_models needs at least one fitted model")
    first = parts[0]
    for other in parts[1:]:
        if other.get_params() != first.get_params():
            raise InputError("merge_class_models: the models have different parameters")
    classes = np.concatenate([np.asarray(p.classes_) for p in parts])
    if len(np.unique(classes)) != len(classes):
        raise InputError(f"merge_class_models: a class is in several models: {classes.tolist()}")
    merged = copy.deepcopy(first)
    order = np.argsort(classes, kind="stable")
    for name, value in vars(first).items():
        if not name.endswith("_") or name.startswith("_"):
            continue
        if name in _PER_CLASS:
            setattr(merged, name, _join([getattr(p, name) for p in parts], value, order))
        else:
            _check_shared(name, [getattr(p, name) for p in parts])
    return merged


def _join(values: list[Any], sample: Any, order: np.ndarray) -> Any:
    if isinstance(sample, list):
        rows = [row for v in values for row in copy.deepcopy(v)]
        return [rows[k] for k in order]
    return np.concatenate([np.asarray(v) for v in values])[order]


def _check_shared(name: str, values: list[Any]) -> None:
    ref = values[0]
    for v in values[1:]:
        same = (
            np.array_equal(
                np.asarray(ref), np.asarray(v), equal_nan=np.asarray(ref).dtype.kind == "f"
            )
            if isinstance(ref, np.ndarray | float | int | np.generic)
            else _same_objects(ref, v)
        )
        if not same:
            raise InputError(
                f"merge_class_models: fitted attribute {name!r} differs between the models; "
                "it depends on several classes, so they cannot be merged class by class"
            )


def _same_objects(a: Any, b: Any) -> bool:
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(
            np.array_equal(np.asarray(x), np.asarray(y)) for x, y in zip(a, b, strict=True)
        )
    return bool(a == b)
