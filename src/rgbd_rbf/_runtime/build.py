"""Building the compiled kernels' module with ``numba.pycc`` (``rgbd-rbf compile``).

Its own module because only a build needs it: numba, pycc and setuptools are imported here,
and a command that runs the compiled kernels never imports this file (see
`rgbd_rbf._runtime.kernels`).
"""

from __future__ import annotations

import contextlib
import importlib.machinery
import os
import shutil
import signal
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any, cast

from rgbd_rbf._runtime.kernels import (
    _KERNELS,
    _digest,
    _digest_path,
    _import_kernel_modules,
    _Kernel,
    _module_name,
    _start_numba,
    compiled_path,
    numba_syntax,
    up_to_date,
)

__all__ = ["compile_kernels"]


def compile_kernels(*, force: bool = False, verbose: bool = False) -> tuple[Path, bool]:
    """Compile every entry kernel ahead of time into this installation's module.

    Needs numba's ``pycc`` (with setuptools) and a C compiler and linker; takes a minute or
    two. The module is written to a temporary name and moved into place, so a running process
    never sees half a file; of the modules of other keys (other installations, or stale) the
    newest seven of this Python are kept.

    Parameters
    ----------
    force : bool, default False
        Rebuild even when the module of this key exists.
    verbose : bool, default False
        Let ``pycc`` print the compiler's commands.

    Returns
    -------
    (Path, bool)
        The module's path, and whether it was built now (False: it was already there).

    Raises
    ------
    rgbd_rbf.errors.MissingExtraError
        When numba's ``pycc`` cannot be imported (it needs setuptools: the ``compile`` extra).
    rgbd_rbf.errors.BuildError
        When the C compiler or the linker is missing or fails.
    """
    from rgbd_rbf.errors import BuildError, MissingExtraError

    target = compiled_path()
    if not force and up_to_date():
        return target, False
    _import_kernel_modules()
    _start_numba()
    try:
        import llvmlite.binding as llvm
        from numba.core.errors import NumbaPendingDeprecationWarning

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
            from numba.pycc import cc as pycc
        from setuptools.errors import CCompilerError, CompileError, LinkError
    except ImportError:
        raise MissingExtraError("compiling kernels ahead of time (numba.pycc)", "compile") from None
    target.parent.mkdir(parents=True, exist_ok=True)
    with (
        tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-") as tmp,
        _interrupt_ends_build(tmp),
    ):
        cc: Any = cast(Any, pycc).CC(_module_name())
        cc.output_dir = tmp
        cc.target_cpu = llvm.get_host_cpu_name()
        cc.verbose = verbose
        for record in _KERNELS:
            for name, signature in zip(record.export_names, record.signatures, strict=True):
                cc.export(name, _full_signature(record, signature))(record.py_func)
        try:
            with warnings.catch_warnings(), _host_features():
                warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
                cc.compile()
        except (OSError, CCompilerError, CompileError, LinkError) as exc:
            raise BuildError(
                f"compiling kernels failed (is a C compiler installed?): {exc}"
            ) from None
        built = Path(tmp) / target.name
        if not built.is_file():
            raise BuildError(f"compiling kernels wrote no {target.name} in {tmp}")
        digest = Path(tmp) / "digest"
        digest.write_text(_digest(built.read_bytes()) + "\n")
        os.replace(digest, _digest_path(target))  # the digest first: no module goes unchecked
        os.replace(built, target)
    _prune(target)
    return target, True


@contextlib.contextmanager
def _interrupt_ends_build(tmp: str) -> Iterator[None]:
    """Make Ctrl-C end the build at once: temporary folder removed, exit code 130.

    numba and LLVM call back into Python while they compile; a KeyboardInterrupt raised in
    such a callback is printed as "Exception ignored …" and swallowed, and the build went on
    to exit 0. So while the build runs SIGINT does not raise: it removes the build's folder
    (nothing was moved into place yet) and ends the process, as the command line does.
    """
    if threading.current_thread() is not threading.main_thread():  # no signals there
        yield
        return

    def stop(_signum: int, _frame: Any) -> None:
        shutil.rmtree(tmp, ignore_errors=True)
        print("rgbd-rbf: interrupted", file=sys.stderr, flush=True)
        os._exit(130)

    previous = signal.signal(signal.SIGINT, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


_KEPT_MODULES = 8  # per Python: other installations (venvs, versions) share the cache folder


def _prune(target: Path) -> None:
    """Remove all but the newest few modules of other keys (by modification time).

    Another key's module may be another installation's, in use (a second virtual environment,
    another release): removing every other one would make two installations rebuild in turn.
    """
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    others = [p for p in target.parent.glob(f"_rgbd_rbf_kernels_*{suffix}") if p != target]
    others.sort(key=lambda p: p.stat().st_mtime, reverse=True)
    for old in others[_KEPT_MODULES - 1 :]:
        old.unlink(missing_ok=True)
        _digest_path(old).unlink(missing_ok=True)


@contextlib.contextmanager
def _host_features() -> Iterator[None]:
    """Compile for the CPU's own features, as numba's just-in-time code is.

    pycc gives LLVM only a CPU model name, whose implied features can differ from what the
    CPU (or the virtual machine's view of it) has: more would be illegal instructions, fewer
    slower code. numba's AOT code generator takes its feature string from one method; it
    returns the host's features for the duration of the build.
    """
    from numba.core import codegen

    aot: Any = getattr(codegen, "AOTCPUCodegen", None)
    if aot is None or not hasattr(aot, "_customize_tm_features"):  # another numba: its default
        yield
        return
    original = aot._customize_tm_features
    features: Any = codegen.get_host_cpu_features
    aot._customize_tm_features = lambda self: features()
    try:
        yield
    finally:
        aot._customize_tm_features = original


def _full_signature(record: _Kernel, signature: str) -> Any:
    """Numba's signature with the return type numba infers for the declared arguments."""
    from numba.core import sigutils

    args, _ = cast(Any, sigutils).normalize_signature(f"({numba_syntax(signature)},)")
    record.dispatcher.compile(args)
    return record.dispatcher.overloads[args].signature
