"""The ``rgbd-rbf`` command (also ``python -m rgbd_rbf``).

Each subcommand parses its arguments and calls library functions; its module only reads and
writes files around them. A subcommand module has one ``register(subparsers)`` function; the
modules are listed in ``_COMMAND_MODULES``. User mistakes (a missing file, a bad option, a
corrupt model) end with one line ``rgbd-rbf: error: <file>: <problem>`` on stderr and exit
code 2, never a traceback; failures of a valid command (the system refuses a write, a missing
optional extra, out of memory) with one such line and exit code 1 (``EXIT_CODES``).

Examples
--------
>>> main(["--version"]) == 0  # doctest: +ELLIPSIS
rgbd-rbf ...
True
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings
from collections.abc import Sequence
from typing import TextIO

from rgbd_rbf._version import __version__
from rgbd_rbf.errors import BuildError, MissingExtraError, RGBDRBFError

from ._common import EXIT_CODES, EXIT_FAILURE, EXIT_USAGE, PROG, Parser, add_common, printable
from ._paths import check_paths

__all__ = ["EXIT_CODES", "build_parser", "main"]

# one module per group of subcommands, in the order of `rgbd-rbf --help`
_COMMAND_MODULES = (
    "frames", "data", "models", "experiment", "stream", "watch", "ros", "kernels",
)  # fmt: skip
_ROS_ARGS = "--ros-args"


def build_parser() -> argparse.ArgumentParser:
    """Return the argument parser of ``rgbd-rbf`` (one subparser per subcommand)."""
    parser = Parser(prog=PROG, description="Object recognition with RBF label sets (RGB-D).")
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name in _COMMAND_MODULES:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    for action in sub.choices.values():
        add_common(action)
    return parser


# the project's errors, bad values, a path that names nothing or the wrong kind of thing
_BAD_INPUT = (RGBDRBFError, ValueError, FileNotFoundError, IsADirectoryError, NotADirectoryError)


def _exit_code(err: BaseException) -> int:
    """2 for bad input (the project's errors, bad values, wrong paths), 1 for runtime failures."""
    if isinstance(err, MissingExtraError | BuildError | MemoryError):
        return EXIT_FAILURE
    if isinstance(err, _BAD_INPUT):
        return EXIT_USAGE
    return EXIT_FAILURE  # any other OSError: permission denied, disk full, I/O error


def _error_line(err: BaseException) -> str:
    if isinstance(err, MemoryError):
        return f"out of memory{f' ({err})' if str(err) else ''}"
    if isinstance(err, OSError) and not isinstance(err, RGBDRBFError) and err.filename:
        return f"{err.filename}: {err.strerror or err}"
    return str(err)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rgbd-rbf`` with ``argv`` (default ``sys.argv[1:]``); return the exit code.

    The exit code is 0 on success, 2 for a usage error or bad input, 1 for a runtime failure
    and 130 when interrupted (`EXIT_CODES`).

    Examples
    --------
    >>> main(["manifest"])  # missing arguments: one line on stderr, exit code 2
    2
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = argv[argv.index(_ROS_ARGS) + 1 :] if _ROS_ARGS in argv else []
    argv = argv[: argv.index(_ROS_ARGS)] if _ROS_ARGS in argv else argv
    try:
        args = parser.parse_args(argv)
    except SystemExit as exit_:
        return int(exit_.code or 0)
    args.ros_args = ros_args  # what follows --ros-args goes to ROS as it is (the live nodes)
    try:
        with warnings.catch_warnings():  # the filters stay; a warning shows as one line
            warnings.showwarning = _one_line_warning
            check_paths(args)  # no output replaces an input, before anything is written
            code = int(args.func(args))
    except BrokenPipeError:  # `rgbd-rbf ... | head`: the reader has what it wanted
        _stdout_to_null()
        return EXIT_FAILURE
    except (RGBDRBFError, OSError, ValueError, MemoryError) as err:
        print(f"{PROG}: error: {printable(_error_line(err))}", file=sys.stderr)
        return _exit_code(err)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    if code == 0 and args.command != "compile":
        _compile_kernels_later()
    return code


def _stdout_to_null() -> None:
    """Point standard output at the null device, its reader gone.

    The interpreter flushes stdout once more on exit: into the closed pipe, that would print a
    second error (as the Python documentation of SIGPIPE advises).
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)


def _one_line_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Show a warning as ``rgbd-rbf: warning: <message>`` (not file, line and source)."""
    print(f"{PROG}: warning: {printable(str(message))}", file=file or sys.stderr)


def _compile_kernels_later() -> None:
    """After a command that ran kernels just in time, build the compiled module (background)."""
    if "rgbd_rbf._runtime.kernels" not in sys.modules:  # ran no kernel: nothing to speed up
        return
    from rgbd_rbf._runtime.autocompile import build_in_background

    if build_in_background():
        print(
            f"{PROG}: note: compiling the kernels in the background, once (about a minute, "
            f"'{PROG} compile --check'): later commands start without numba",
            file=sys.stderr,
        )
