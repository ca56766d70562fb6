"""``compile``: build the numba kernels ahead of time, so that commands start without numba."""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

from ._paths import PathRoles


def register(sub: Any) -> None:
    """Add the ``compile`` subcommand."""
    p = sub.add_parser(
        "compile",
        help="compile the kernels ahead of time (once per install; needs a C compiler)",
        description=(
            "Compile every entry kernel with numba.pycc into one extension module in the cache "
            "folder ($RGBD_RBF_CACHE, else ~/.cache/rgbd-rbf), keyed by the kernel sources, "
            "NumPy, Python and the CPU. Commands that find it never import numba: `classify` "
            "of one frame starts in well under a second instead of about two. Without it, "
            "the kernels run just in time as before, with the same results."
        ),
    )
    p.add_argument("--force", action="store_true", help="rebuild even when it is up to date")
    p.add_argument("--check", action="store_true", help="only say whether it is up to date")
    p.set_defaults(func=cmd_compile, paths=PathRoles())  # writes only into the cache folder


def cmd_compile(args: argparse.Namespace) -> int:
    """``compile [--force] [--check]``: the module's path and whether it was built now.

    ``--check`` exits 0 when the module of this installation's key is there, 1 when not.
    """
    from rgbd_rbf._runtime.kernels import compile_kernels, compiled_path, up_to_date

    if args.check:
        ready = up_to_date()
        print(f"{compiled_path()}: {'up to date' if ready else _why_not()}")
        return 0 if ready else 1
    if not args.quiet:
        print("compiling the kernels (a minute or two) ...", file=sys.stderr)
    start = time.perf_counter()
    path, built = compile_kernels(force=args.force)
    took = f" in {time.perf_counter() - start:.0f} s" if built else ""
    print(f"{path}: {'compiled' + took if built else 'up to date'}")
    return 0


def _why_not() -> str:
    from rgbd_rbf._runtime.autocompile import LOCK_FILE, last_build_error
    from rgbd_rbf._runtime.kernels import compiled_path

    if (compiled_path().parent / LOCK_FILE).exists():
        return "not compiled (a build is running)"
    if os.path.lexists(compiled_path()):  # there, but not whole: its digest does not match
        return "damaged (unreadable, or not the file its digest describes): compile --force"
    error = last_build_error()
    return f"not compiled (the last automatic build failed: {error})" if error else "not compiled"
