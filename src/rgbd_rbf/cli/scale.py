"""``--workers N`` / ``--dask local|tcp://HOST:PORT`` for ``features`` and ``train``.

No subcommand of its own (so not in ``_COMMAND_MODULES``): the options, the Dask client and
the ``n_jobs=`` / ``client=`` of the one feature path that ``cli/data.py`` and
``cli/models.py`` use (``--workers 1`` without ``--dask`` runs in this process).
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any

from . import _common as c


def add_scale_options(p: argparse.ArgumentParser) -> None:
    """``--workers N`` (joblib processes) and ``--dask local|tcp://HOST:PORT``."""
    p.add_argument(
        "--workers",
        type=_workers,
        default=1,
        metavar="N",
        help="worker processes (joblib; -1: one per CPU; at most one per CPU)",
    )
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on Dask: 'local' (a LocalCluster of --workers processes) or tcp://HOST:PORT",
    )


def _workers(text: str) -> int:
    """``--workers``: a count ≥ 1 or -1 (every CPU), capped at the CPU count with a note."""
    import os
    import sys

    try:
        count = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer; got {text!r}") from None
    if count == 0 or count < -1:
        raise argparse.ArgumentTypeError(f"must be ≥ 1, or -1 for one per CPU; got {count}")
    cores = os.cpu_count() or 1
    if count > cores:
        print(
            f"{c.PROG}: note: --workers {count}: this machine has {cores} CPU(s); using {cores}",
            file=sys.stderr,
        )
        return cores
    return count


def parallel(args: argparse.Namespace) -> bool:
    """Whether the command line asks for workers or Dask."""
    return bool(getattr(args, "dask", None)) or getattr(args, "workers", 1) != 1


@contextlib.contextmanager
def client(args: argparse.Namespace) -> Iterator[Any]:
    """Yield the Dask client of ``--dask`` (None without it)."""
    if not getattr(args, "dask", None):
        yield None
        return
    from rgbd_rbf.models.parallel import dask_client

    workers = args.workers if args.workers > 1 else None
    with dask_client(args.dask, n_workers=workers) as dask:
        yield dask


def features(args: argparse.Namespace, manifest: str, dask: Any = None) -> Any:
    """Feature table of ``manifest`` on ``--workers`` processes or the ``--dask`` client."""
    return c.features(args, manifest, n_jobs=args.workers, client=dask)
