"""Small file functions shared by the readers and writers of :mod:`rgbd_rbf.io`."""

from __future__ import annotations

import os
import secrets
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import BinaryIO

from .._runtime.limits import check_readable
from ..errors import RGBDRBFError

# check_readable is rgbd_rbf._runtime.limits's, offered here to the readers
__all__ = ["atomic_write", "check_readable", "same_file"]


def atomic_write(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> Path:
    """Write a file through ``write(handle)`` into a temporary file, then rename it.

    A reader never sees a half-written file: the temporary file lives in the target's folder
    (so :func:`os.replace` is an atomic rename), is flushed to disk before the rename, and is
    removed if ``write`` fails. A process killed mid-write leaves only a ``.<name>.*.tmp``.
    The file gets the permissions of any file the user creates (``0o666`` less the umask:
    ``0o644`` under umask 022), not :func:`tempfile.mkstemp`'s private ``0o600``.

    Parameters
    ----------
    path : str or path-like
        Destination file.
    write : callable
        Called with a binary file handle open for writing.

    Returns
    -------
    pathlib.Path
        The destination path.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "hello.txt"
    >>> _ = atomic_write(target, lambda f: f.write(b"hi"))
    >>> target.read_bytes()
    b'hi'
    """
    target = Path(path)
    try:
        fd, tmp_name = _create_temporary(target)
    except OSError as err:
        raise _naming(err, target) from err
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            # on disk before the rename: after a power cut the name holds old or new bytes
            os.fsync(handle.fileno())
        os.replace(tmp_name, target)
    except BaseException as err:
        Path(tmp_name).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise _naming(err, target) from err
        raise
    return target


def same_file(path: str | os.PathLike[str], candidates: Iterable[Path]) -> Path | None:
    """Return the first of ``candidates`` that is the file ``path`` names on disk, else None.

    Compared by device and inode, so a symbolic link, a hard link or another spelling of the
    same path is found too. A ``path`` that does not exist is none of them (a writer that
    creates it replaces nothing).

    Parameters
    ----------
    path : str or path-like
        The file about to be written.
    candidates : iterable of Path
        Files something reads; those that do not exist are skipped.

    Returns
    -------
    pathlib.Path or None
        The candidate that is ``path``'s file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (folder / "frame.pcd").write_bytes(b"")
    >>> same_file(folder / "." / "frame.pcd", [folder / "frame.pcd"]).name
    'frame.pcd'
    >>> same_file(folder / "new.csv", [folder / "frame.pcd"]) is None
    True
    """
    try:
        target = os.stat(path)
    except FileNotFoundError:
        return None
    for candidate in candidates:
        try:
            st = candidate.stat()
        except FileNotFoundError:
            continue
        if (st.st_dev, st.st_ino) == (target.st_dev, target.st_ino):
            return candidate
    return None


def _naming(err: OSError, target: Path) -> OSError:
    """Return the system's refusal (disk full, permission denied, a folder) naming ``target``.

    Not its temporary file, which is gone, and which the user never named. The errno is kept,
    and with it the exception's class (``IsADirectoryError``, ...); the project's own errors,
    and those without an errno, pass unchanged.
    """
    if isinstance(err, RGBDRBFError) or err.errno is None:
        return err
    reason = err.strerror or str(err)
    return OSError(
        err.errno, f"not written ({reason}); any previous file is unchanged", str(target)
    )


def _create_temporary(target: Path) -> tuple[int, str]:
    """Create ``.<name>.<random>.tmp`` beside ``target``, exclusively; return (fd, its path).

    As :func:`tempfile.mkstemp` (``O_EXCL``, a fresh random name on a collision), but with mode
    ``0o666`` so that the kernel applies the umask (and a default ACL) as for any new file.
    Reading the umask instead (``os.umask`` sets it to read it) would race other threads.
    """
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    for _ in range(100):
        name = str(target.parent / f".{target.name}.{secrets.token_hex(6)}.tmp")
        try:
            return os.open(name, flags, 0o666), name
        except FileExistsError:
            continue
    raise FileExistsError(f"{target.parent}: no free temporary name for {target.name}")
