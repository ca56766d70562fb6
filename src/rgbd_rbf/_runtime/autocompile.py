"""The first command that runs kernels without a compiled module builds one, in the background.

numba compiles a kernel the first time it is called and keeps it in its cache; this does the
same for the ahead-of-time module (`rgbd_rbf._runtime.kernels`), so that an installation starts fast
from its second command on without anyone running ``rgbd-rbf compile``: after a command that
ran kernels just in time because no module of its key was there, the CLI starts one detached
``compile`` process at low priority (``nice`` 10) and says so in one line on stderr. The
command itself neither waits for it nor changes.

Not started when ``RGBD_RBF_KERNELS`` is ``manual`` (only ``rgbd-rbf compile`` builds; the
test suite runs so) or ``jit``; when setuptools or a C compiler is missing (``rgbd-rbf
compile`` says why); or while another build holds the lock file ``kernels/.building`` (a lock
older than 30 minutes is taken as left by a killed build). A build that fails leaves its one-line
error in ``kernels/last-build-error.txt`` (``rgbd-rbf compile --check`` shows it).
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import time
from pathlib import Path

from rgbd_rbf._runtime import kernels as _compiled
from rgbd_rbf._runtime.limits import check_readable

__all__ = ["BUILD_ERROR_FILE", "LOCK_FILE", "build_in_background", "last_build_error"]

LOCK_FILE = ".building"
BUILD_ERROR_FILE = "last-build-error.txt"
_STALE_LOCK_S = 1800.0
_CHILD = "import sys; from rgbd_rbf._runtime.autocompile import _build; _build(sys.argv[1])"


def _can_build() -> bool:
    if importlib.util.find_spec("setuptools") is None:
        return False
    command = (sysconfig.get_config_var("CC") or "cc").split()
    return bool(command) and shutil.which(command[0]) is not None


def _take_lock(lock: Path) -> bool:
    """Create the lock file; False when a live build holds it."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                age = time.time() - lock.stat().st_mtime
            except FileNotFoundError:  # the other build just finished
                continue
            if age < _STALE_LOCK_S:
                return False
            lock.unlink(missing_ok=True)
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        return True
    return False


def build_in_background() -> bool:
    """Start a detached build of the compiled module if this process ran kernels without one.

    Returns
    -------
    bool
        Whether a build was started.
    """
    mode = os.environ.get("RGBD_RBF_KERNELS", "auto")
    if mode != "auto" or not _compiled.ran_without_module() or not _can_build():
        return False
    folder = _compiled.compiled_path().parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not _take_lock(folder / LOCK_FILE):
            return False
        subprocess.Popen(  # our own interpreter and module, no shell
            [sys.executable, "-c", _CHILD, str(folder / LOCK_FILE)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    except OSError:  # a read-only cache folder: run just in time, as without a module
        return False
    return True


def _build(lock: str) -> None:
    """Run as the detached child: build, leave a failure's one line behind, release the lock."""
    from rgbd_rbf.errors import RGBDRBFError

    folder = Path(lock).parent
    os.nice(10)
    try:
        _compiled.compile_kernels()
        (folder / BUILD_ERROR_FILE).unlink(missing_ok=True)
    except (RGBDRBFError, OSError) as exc:
        (folder / BUILD_ERROR_FILE).write_text(f"{time.strftime('%Y-%m-%d %H:%M:%S')}: {exc}\n")
    finally:
        Path(lock).unlink(missing_ok=True)


def last_build_error() -> str | None:
    """Return the one line a failed automatic build left in the cache folder, if any."""
    path = _compiled.compiled_path().parent / BUILD_ERROR_FILE
    try:
        return check_readable(path).read_text(encoding="utf-8", errors="replace").strip() or None
    except OSError:
        return None
