"""What each subcommand reads and writes, checked once before it runs.

Every subcommand declares its paths in its parser's defaults (``paths=PathRoles(...)``):
``inputs`` names the arguments that are files it reads, ``folders`` the arguments that are
folders whose files it reads (a bag folder, a folder of frames), and ``outputs`` is a function
of the parsed arguments returning every file or folder it will write. `check_paths` runs before
the subcommand and refuses, with one line and exit code 2 and before anything is written:

* an output that is, or resolves to (symbolic or hard link), one of the inputs;
* an output that two inputs map to (``segment a/frame.pcd b/frame.pcd`` → one ``frame.*``);
* an output of the wrong kind: a file to write that is a folder, a folder to write into that
  is a file, a new bag folder that exists.

An existing output file is replaced (the subcommands' ``--help`` says so); outputs are written
atomically, so a run that fails leaves the previous file whole.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

from rgbd_rbf.errors import InputError

__all__ = ["Output", "PathRoles", "check_not_read", "check_paths"]


@dataclass(frozen=True)
class Output:
    """One path a subcommand writes.

    Attributes
    ----------
    path : Path
    option : str
        The option it comes from, for messages (``-o/--output``).
    kind : {"file", "dir", "new"}
        ``"file"``: written (replaced when it exists); ``"dir"``: a folder written into,
        created when missing; ``"new"``: a folder created by the subcommand, which must not
        exist (a ``--record`` bag).
    source : str or None
        The input it is written for, when there is one per input (``segment``).
    """

    path: Path
    option: str
    kind: str = "file"
    source: str | None = None


@dataclass(frozen=True)
class PathRoles:
    """The paths of one subcommand: arguments read, arguments listing folders read, outputs.

    ``inputs`` and ``folders`` are ``dest`` names of the parser (a value may be None, a string
    or a list of strings; a value that names no existing file, such as an intrinsics preset,
    is not a path and is skipped). ``outputs`` returns the paths written, given the arguments.
    """

    inputs: tuple[str, ...] = ()
    folders: tuple[str, ...] = ()
    outputs: Callable[[argparse.Namespace], list[Output]] | None = None


def check_paths(args: argparse.Namespace) -> None:
    """Refuse the outputs of ``args`` that would replace an input or each other.

    Raises
    ------
    InputError
        Naming the output and the problem.

    Examples
    --------
    >>> import tempfile
    >>> manifest = Path(tempfile.mkdtemp()) / "a.csv"
    >>> _ = manifest.write_text("path,label")
    >>> roles = PathRoles(inputs=("manifest",),
    ...                   outputs=lambda a: [Output(Path(a.output), "-o/--output")])
    >>> args = argparse.Namespace(manifest=str(manifest), output=str(manifest), paths=roles)
    >>> check_paths(args)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: .../a.csv: -o/--output is the input MANIFEST ...
    """
    roles = getattr(args, "paths", None)
    if roles is None or roles.outputs is None:
        return
    outputs = roles.outputs(args)
    if not outputs:
        return
    inputs = _inputs(args, roles)
    written: dict[tuple[object, ...], Output] = {}
    for out in outputs:
        _check_kind(out)
        key = _identity(out.path)
        if key in inputs:
            raise InputError(
                f"{out.path}: {out.option} is the input {inputs[key]}; the command would "
                "replace what it reads: write to another path"
            )
        if key in written and not _same_source(written[key], out):
            raise InputError(
                f"{out.path}: {out.option} would be written for both {written[key].source} and "
                f"{out.source} (same file name): run them with separate outputs"
            )
        written[key] = out


def check_not_read(out: Output, files: Iterable[Path], what: str) -> None:
    """Refuse ``out`` when it is one of ``files``: those a command lists before it writes.

    For the inputs known only once the command has looked (the frames and index a data
    layout holds); `check_paths` has checked the rest. A new file is none of them.

    Raises
    ------
    InputError
        Naming the output, what reads it and the file it is.

    Examples
    --------
    >>> import tempfile
    >>> frame = Path(tempfile.mkdtemp()) / "frame.pcd"
    >>> _ = frame.write_bytes(b"")
    >>> check_not_read(Output(frame.with_name("new.csv"), "-o"), [frame], "the layout")
    >>> check_not_read(Output(frame, "-o"), [frame], "the layout")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: .../frame.pcd: -o is a file the layout reads; ...
    """
    from rgbd_rbf.io import same_file  # here: building the parser imports no numpy

    path = same_file(out.path, files)
    if path is not None:
        same = "" if os.path.abspath(path) == os.path.abspath(out.path) else f" ({path})"
        raise InputError(
            f"{out.path}: {out.option} is a file {what} reads{same}; the command would "
            "replace what it reads: write to another path"
        )


def _same_source(a: Output, b: Output) -> bool:
    """Whether two outputs come from the same input (the same frame given twice)."""
    if a.source is None or b.source is None:
        return a.source == b.source
    return _identity(Path(a.source)) == _identity(Path(b.source))


def _inputs(args: argparse.Namespace, roles: PathRoles) -> dict[tuple[object, ...], str]:
    """Identity of every input file (and of each file directly in an input folder) → its name."""
    found: dict[tuple[object, ...], str] = {}
    for dest, expand in [(d, False) for d in roles.inputs] + [(d, True) for d in roles.folders]:
        metavar = dest.upper()
        for value in _values(getattr(args, dest, None)):
            path = Path(value)
            if not os.path.lexists(path):
                continue
            found.setdefault(_identity(path), f"{metavar} {path}")
            if expand and path.is_dir():
                for inner in _files_in(path):
                    found.setdefault(_identity(inner), f"{metavar} {path} (its file {inner.name})")
    return found


def _values(value: object) -> Iterator[str]:
    if value is None:
        return
    if isinstance(value, list | tuple):
        yield from (os.fspath(v) for v in value)
    elif isinstance(value, str | os.PathLike):
        yield os.fspath(value)


def _files_in(folder: Path) -> Iterator[Path]:
    """Yield the files directly in ``folder`` (a bag folder, a folder of frames): not recursive."""
    try:
        entries = list(os.scandir(folder))
    except OSError:  # unreadable: the subcommand itself says so when it reads the folder
        return
    for entry in entries:
        if entry.is_file():
            yield Path(entry.path)


def _identity(path: Path) -> tuple[object, ...]:
    """Return one key per file: device and inode when it exists, else its real path."""
    try:
        st = path.stat()
    except OSError:
        return ("path", os.path.normcase(os.path.realpath(path)))
    return ("inode", st.st_dev, st.st_ino)


def _check_kind(out: Output) -> None:
    """Refuse a file to write that is a folder, a folder to write into that is a file, etc."""
    path = out.path
    if out.kind == "new" and os.path.lexists(path):
        raise InputError(f"{path}: exists; {out.option} writes a new folder (give a new name)")
    if out.kind == "dir" and path.exists() and not path.is_dir():
        raise InputError(f"{path}: is not a folder; {out.option} names the folder to write into")
    if out.kind == "file" and path.is_dir():
        raise InputError(f"{path}: is a folder; {out.option} names the file to write")
    parent = _existing_parent(path)
    if parent is not None and not parent.is_dir():
        raise InputError(
            f"{path}: {parent} is not a folder; {out.option} must be a path inside a folder"
        )


def _existing_parent(path: Path) -> Path | None:
    """Return the nearest ancestor of ``path`` that exists (None when none does)."""
    for parent in path.absolute().parents:
        if os.path.lexists(parent):
            return parent
    return None
