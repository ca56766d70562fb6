"""Scale-out: the per-class networks on several cores or a cluster (and the feature alias).

Two back ends, one interface (`rgbd_rbf._runtime.workers`, shared with
:func:`rgbd_rbf.datasets.compute_features`, which takes ``n_jobs=`` / ``client=`` itself):

* **joblib** (installed with scikit-learn): ``n_jobs`` worker processes on this machine;
* **Dask** (optional extra ``rgbd-rbf[dask]``): a ``distributed.Client`` — a
  ``LocalCluster`` (``dask_client("local")``) or a running scheduler
  (``dask_client("tcp://HOST:PORT")``). Workers must see the manifest's files at the same
  paths (a shared file system) and have rgbd-rbf installed.

Both give results identical to the serial functions: the paper's networks are independent per
class (§V-B: each class's networks see only that class's samples), so one class per task and a
merge of the fitted classes gives back the serial model exactly.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from rgbd_rbf._runtime.workers import check_jobs as _check_jobs
from rgbd_rbf._runtime.workers import dask_client
from rgbd_rbf._runtime.workers import map_tasks as _map
from rgbd_rbf.classify import ClassifierState, Options
from rgbd_rbf.datasets.cache import FeatureTable, compute_features
from rgbd_rbf.datasets.manifest import Manifest
from rgbd_rbf.errors import InputError

__all__ = [
    "compute_features_parallel",
    "coupled_options",
    "dask_client",
    "fit_parallel",
    "merge_class_models",
]


# ---------------------------------------------------------------------------- signatures


def compute_features_parallel(
    manifest: Manifest | str | os.PathLike[str],
    *,
    n_jobs: int = 2,
    client: Any = None,
    **options: Any,
) -> FeatureTable:
    """Compute a feature table: a deprecated alias of `compute_features` with ``n_jobs=2``.

    Call ``rgbd_rbf.datasets.compute_features(manifest, n_jobs=..., client=...)``: the one
    path for feature tables takes both itself. This alias forwards ``options``
    (``settings``, ``cache``, ``progress``, ``strict``) to it and will be removed in a later
    release.

    Examples
    --------
    >>> import warnings
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> m = load_sample_manifest()
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore", FutureWarning)
    ...     table = compute_features_parallel(m, n_jobs=1, cache=False, progress=False)
    >>> bool((table.X == compute_features(m, cache=False, progress=False).X).all())
    True
    """
    warnings.warn(
        "rgbd_rbf.models.parallel.compute_features_parallel is deprecated; use "
        "rgbd_rbf.datasets.compute_features(manifest, n_jobs=..., client=...)",
        FutureWarning,
        stacklevel=2,
    )
    return compute_features(manifest, n_jobs=n_jobs, client=client, **options)


# ------------------------------------------------------------------------------ training


def _fit_class(label: Any, X: np.ndarray, y: np.ndarray, params: dict[str, Any]) -> Any:
    """Train one class's networks alone (what a serial fit does for that class)."""
    from rgbd_rbf.classify import RBFSetClassifier

    mask = y == label
    return RBFSetClassifier(**params).fit(X[mask], y[mask])


def coupled_options(params: dict[str, Any]) -> list[str]:
    """Name the `RBFSetClassifier` parameters that make classes depend on each other.

    With none of them, each class trains alone and `fit_parallel` gives the serial model
    (the rule is `rgbd_rbf.classify.Options.coupled`).

    Examples
    --------
    >>> coupled_options({"sigma_coef": 1.0}), coupled_options({"coverage": 0.9})
    ([], ['coverage'])
    """
    return Options(**params).coupled()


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
    from rgbd_rbf.classify import RBFSetClassifier

    Options(**params).check_independent("fit_parallel")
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
    from rgbd_rbf.classify import RBFSetClassifier

    if not parts:
        raise InputError("merge_class_models needs at least one fitted model")
    first = parts[0]
    for other in parts[1:]:
        if other.get_params() != first.get_params():
            raise InputError("merge_class_models: the models have different parameters")
    classes = np.concatenate([np.asarray(p.classes_) for p in parts])
    if len(np.unique(classes)) != len(classes):
        raise InputError(f"merge_class_models: a class is in several models: {classes.tolist()}")
    for other in parts[1:]:
        differ = ["n_features_in_"] if other.n_features_in_ != first.n_features_in_ else []
        differ += [name + "_" for name in first.state_.shared_differences(other.state_)]
        if differ:
            raise InputError(
                f"merge_class_models: fitted attribute {differ[0]!r} differs between the "
                "models; it depends on several classes, so they cannot be merged class by class"
            )
    state = ClassifierState.merge([p.state_ for p in parts])
    return RBFSetClassifier.from_state(state, **first.get_params(deep=False))
