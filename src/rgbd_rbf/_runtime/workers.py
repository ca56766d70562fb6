"""Where work runs: this process, joblib worker processes, or a Dask cluster.

The package's one back end for ``n_jobs=`` / ``client=`` (scikit-learn's idiom), used by
`rgbd_rbf.datasets.compute_features` and `rgbd_rbf.models.parallel.fit_parallel`:

* ``n_jobs=None`` or ``1``: in this process, in order;
* ``n_jobs=N`` (``-1``: every core): joblib (installed with scikit-learn) worker processes;
* ``client=``: a ``distributed.Client`` (optional extra ``rgbd-rbf[dask]``), made with
  `dask_client` — a ``LocalCluster`` (``"local"``) or a running scheduler
  (``"tcp://HOST:PORT"``). Workers must see the same files at the same paths.
"""

from __future__ import annotations

import contextlib
import importlib
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError, MissingExtraError

__all__ = ["check_jobs", "dask_client", "map_tasks", "n_workers"]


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
    MissingExtraError
        Dask is not installed (an ImportError naming the extra).

    Examples
    --------
    >>> with dask_client("local", n_workers=1) as client:  # doctest: +SKIP
    ...     client.submit(sum, [1, 2]).result()
    3
    """
    distributed = _distributed()
    if address == "local":
        cluster = distributed.LocalCluster(
            n_workers=n_workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port: two clusters never collide
        )
        with cluster, distributed.Client(cluster) as client:
            yield client
        return
    if not address.startswith(("tcp://", "tls://", "ucx://", "inproc://")):
        raise InputError(
            f"--dask must be 'local' or a scheduler address tcp://HOST:PORT; got {address!r}"
        )
    with distributed.Client(address) as client:
        yield client


def _distributed() -> Any:
    """Import ``distributed`` (the extra ``dask``), untyped: its API is called through Any."""
    try:
        return importlib.import_module("distributed")
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise MissingExtraError("--dask", "dask") from err


def check_jobs(n_jobs: int) -> int:
    """Return the number of worker processes ``n_jobs`` asks for (``-1``: every core).

    At most the CPU count: more processes than cores only compete for them (and each holds
    its own copy of the data and a few semaphores).

    Examples
    --------
    >>> check_jobs(1)
    1
    >>> check_jobs(100_000) == (os.cpu_count() or 1)
    True
    >>> check_jobs(0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: n_jobs must be a positive number of workers (...); got 0
    """
    if isinstance(n_jobs, bool) or not isinstance(n_jobs, int | np.integer) or n_jobs == 0:
        raise InputError(
            f"n_jobs must be a positive number of workers (or -1: all cores); got {n_jobs!r}"
        )
    cores = int(os.cpu_count() or 1)
    return cores if n_jobs < 0 else min(int(n_jobs), cores)


def n_workers(n_jobs: int | None, client: Any) -> int:
    """Workers that will run the tasks: the Dask cluster's, else `check_jobs` (None: 1).

    Examples
    --------
    >>> n_workers(None, None), n_workers(-1, None) == (os.cpu_count() or 1)
    (1, True)
    """
    if client is not None:
        return max(1, len(client.scheduler_info()["workers"]))
    return 1 if n_jobs is None else check_jobs(n_jobs)


def map_tasks(
    func: Callable[..., Any],
    items: Sequence[Any],
    shared: tuple[Any, ...],
    n_jobs: int,
    client: Any,
    on_done: Callable[[Any], None] = lambda result: None,
) -> list[Any]:
    """``[func(item, *shared) for item in items]`` here, on joblib processes or on Dask.

    ``on_done(result)`` is called as each task finishes (in completion order on Dask); the
    list returned is always in the order of ``items``.

    Examples
    --------
    >>> seen = []
    >>> map_tasks(divmod, [7, 9], (4,), 1, None, seen.append), seen
    ([(1, 3), (2, 1)], [(1, 3), (2, 1)])
    """
    if client is not None:
        scattered = client.scatter(list(shared), broadcast=True) if shared else []
        futures = client.map(func, list(items), *[[s] * len(items) for s in scattered], pure=False)
        for _, result in _distributed().as_completed(futures, with_results=True):
            on_done(result)
        return list(client.gather(futures))
    if n_jobs == 1:
        out = []
        for item in items:
            out.append(func(item, *shared))
            on_done(out[-1])
        return out
    from joblib import Parallel, delayed

    results = Parallel(n_jobs=n_jobs, return_as="generator")(
        delayed(func)(item, *shared) for item in items
    )
    out = []
    for r in results:
        out.append(r)
        on_done(r)
    return out
