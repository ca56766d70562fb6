"""The one place that bounds what the package accepts: files, document nesting, numbers.

Every reader opens only what `check_readable` lets through: a regular file, within a size
when it is read whole (a named pipe waits forever for a writer, ``/dev/zero`` never ends). A
JSON or YAML document nested thousands deep makes a recursive parser exhaust the stack
(``RecursionError``): `check_nesting` refuses it before parsing. A number far outside what a
camera or a scene can be (a focal length of 1e308 pixels, a pairing tolerance of 1e300
seconds, a region gap of 1e300 metres) overflows later, silently or with a numpy warning:
`check_range` refuses it by the `RANGES` table (``CameraIntrinsics``, the bag reader and the
command line's options use it).
"""

from __future__ import annotations

import math
import numbers
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path

from rgbd_rbf.errors import FileFormatError, InputError

__all__ = ["MAX_NESTING", "RANGES", "Range", "check_nesting", "check_range", "check_readable"]

#: The deepest JSON or YAML document read. The package's own are 2 to 6 levels deep
#: (intrinsics, camera rigs, a rosbag2 ``metadata.yaml``); CPython's and ruamel's parsers
#: recurse once or more per level and stop near a thousand.
MAX_NESTING = 100

# a JSON string (escapes included) or one bracket: what the depth scan steps over
_JSON_TOKENS = re.compile(r'"(?:[^"\\]|\\.)*"|[\[\]{}]')
# YAML flow brackets outside quoted scalars and comments
_YAML_TOKENS = re.compile(r"\"(?:[^\"\\]|\\.)*\"|'(?:[^']|'')*'|#[^\n]*|[\[\]{}]")
# the indicators that open a block collection on a line: "- ", "? ", "key: " nested in place
_YAML_INDICATORS = re.compile(r"(?:[-?](?:[ \t]+|$))+")


@dataclass(frozen=True)
class Range:
    """Bounds of one kind of number: ``low ≤ value ≤ high`` (``> low`` when ``open_low``)."""

    low: float
    high: float
    unit: str
    open_low: bool = False
    integer: bool = False

    def holds(self, value: float) -> bool:
        """Tell whether ``value`` lies in the range (NaN never does)."""
        above = value > self.low if self.open_low else value >= self.low
        return bool(above and value <= self.high)

    def text(self) -> str:
        """Return the range as people write it: ``(0, 100] m``."""
        low = "(" if self.open_low else "["
        return f"{low}{_number(self.low)}, {_number(self.high)}] {self.unit}".rstrip()


#: Every bounded number, by name. The bounds are what a camera, a scene or a stream can be
#: with a wide margin, so that no valid input is refused and no value overflows downstream.
RANGES: dict[str, Range] = {
    # pinhole intrinsics: a 640-pixel Kinect has f ≈ 525-580 px; a telephoto lens on an
    # 8K sensor ≈ 5·10^4 px
    "focal length": Range(1.0, 1e6, "pixels"),
    "principal point": Range(-1e6, 1e6, "pixels"),
    "image size": Range(1, 100_000, "pixels", integer=True),
    # streams
    "tolerance": Range(0.0, 3600.0, "s"),
    "gate": Range(0.0, 1000.0, "m", open_low=True),
    "max_gap": Range(0.0, 100.0, "m", open_low=True),
    "min_size": Range(1, 1_000_000_000, "pixels", integer=True),
    "max_missed": Range(0, 1_000_000_000, "frames", integer=True),
    "limit": Range(0, 10**12, "frames", integer=True),
    # training and experiments
    "sigma_coef": Range(0.0, 1e6, "", open_low=True),
    "coef": Range(0.0, 1e6, "", open_low=True),
    "coef_num": Range(1, 10_000, "", integer=True),
    "fuse_views": Range(1, 1_000_000, "views", integer=True),
    "seed": Range(0, 2**32 - 1, "", integer=True),
}


def _number(value: float) -> str:
    return f"{value:g}" if isinstance(value, float) else f"{value:,}"


def check_range(kind: str, value: object, name: str | None = None) -> float:
    """Return ``value`` as a number if it lies in ``RANGES[kind]``, else raise `InputError`.

    Parameters
    ----------
    kind : str
        A key of `RANGES`.
    value : object
        A real number (an int where the range says so; a bool is not a number).
    name : str, optional
        What the value is, for the message (default ``kind``).

    Examples
    --------
    >>> check_range("max_gap", 0.02)
    0.02
    >>> check_range("max_gap", 1e300)
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: max_gap must lie in (0, 100] m; got 1e+300
    """
    bounds = RANGES[kind]
    label = name or kind
    need = f"{label} must {'be an integer in' if bounds.integer else 'lie in'} {bounds.text()}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # numpy's scalars too
        raise InputError(f"{need}; got {value!r}")
    number = float(value)
    if bounds.integer and math.isfinite(number) and number != int(number):
        raise InputError(f"{need}; got {value!r}")
    if not bounds.holds(number):
        raise InputError(f"{need}; got {value!r}")
    return number


def check_nesting(
    text: str,
    path: str | os.PathLike[str],
    kind: str = "JSON",
    error: type[FileFormatError] = FileFormatError,
) -> None:
    """Refuse a JSON or YAML ``text`` nested deeper than `MAX_NESTING` (before parsing it).

    Raises
    ------
    FileFormatError
        Naming ``path`` and the bound (of type ``error``).

    Examples
    --------
    >>> check_nesting('{"fx": [525, 525]}', "cam.json")
    >>> check_nesting("[" * 5000 + "]" * 5000, "cam.json")
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.FileFormatError: cam.json: JSON nested more than 100 levels deep ...
    """
    deep = _json_too_deep(text) if kind == "JSON" else _yaml_too_deep(text)
    if deep:
        raise error(
            path,
            f"{kind} nested more than {MAX_NESTING} levels deep (refused before parsing: "
            "no such document is a camera, model or recording description)",
        )


def _json_too_deep(text: str) -> bool:
    depth = 0
    for match in _JSON_TOKENS.finditer(text):
        token = match.group()
        if token in "[{":
            depth += 1
            if depth > MAX_NESTING:
                return True
        elif token in "]}":
            depth -= 1
    return False


def _yaml_too_deep(text: str) -> bool:
    """Whether block indentation plus in-line indicators plus flow brackets pass the bound.

    A block level needs at least one more column of indentation or one more ``- ``/``? ``
    indicator on the line, and a flow level one bracket, so their sum bounds the depth.
    """
    flow = 0
    for line in text.splitlines():
        stripped = line.lstrip(" ")
        indent = len(line) - len(stripped)
        indicators = _YAML_INDICATORS.match(stripped)
        block = indent + (len(indicators.group().split()) if indicators else 0)
        if block + max(flow, 0) > MAX_NESTING:
            return True
        for match in _YAML_TOKENS.finditer(stripped):
            token = match.group()
            if token in "[{":
                flow += 1
                if block + flow > MAX_NESTING:
                    return True
            elif token in "]}":
                flow -= 1
    return False


def check_readable(
    path: str | os.PathLike[str],
    *,
    what: str = "a regular file",
    max_bytes: int | None = None,
    error: type[FileFormatError] = FileFormatError,
) -> Path:
    """Return ``path`` if it names a regular file (of at most ``max_bytes``), else raise.

    The one check every reader of the package makes before opening a file: a folder, a named
    pipe (reading one waits forever for a writer), a device (``/dev/zero`` never ends) or a
    socket is refused by what it is, and a file larger than ``max_bytes`` is refused unread.
    Symbolic links are followed.

    Parameters
    ----------
    path : str or path-like
    what : str, default "a regular file"
        What the file should be, for the message ("a model file", "a manifest").
    max_bytes : int, optional
        The largest file accepted.
    error : type, default FileFormatError
        The error raised for a path of the wrong kind or size (`ModelFileError` for models).

    Raises
    ------
    FileNotFoundError
        Nothing at ``path``.
    FileFormatError
        Not a regular file, or larger than ``max_bytes`` (of type ``error``).

    Examples
    --------
    >>> check_readable("/no/such/file.pcd")
    Traceback (most recent call last):
    ...
    FileNotFoundError: /no/such/file.pcd: no such file
    >>> check_readable("/dev/zero", what="a model file")
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.FileFormatError: /dev/zero: is a device, not a model file
    """
    p = Path(path)
    try:
        st = p.stat()
    except (FileNotFoundError, NotADirectoryError):
        raise FileNotFoundError(f"{p}: no such file") from None
    if not stat.S_ISREG(st.st_mode):
        raise error(p, f"is {_kind(st.st_mode)}, not {what}")
    if max_bytes is not None and st.st_size > max_bytes:
        raise error(
            p, f"is {st.st_size} bytes, more than {what} holds (at most {max_bytes}): not read"
        )
    return p


def _kind(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a named pipe (FIFO)"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a file"
