"""Header of PCL's PCD format: fields, types, grid size, ``DATA`` kind (``pcd_io.cpp``, v0.7).

Parsed strictly: every size it claims is kept so that :mod:`rgbd_rbf.io.pcd` can check it
against the file's real size before reading the data.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import FileFormatError

__all__ = ["PCD_DATA_KINDS", "parse_header"]

#: the ``DATA`` kinds a PCD file may declare
PCD_DATA_KINDS = ("ascii", "binary", "binary_compressed")
_TYPES = {"F": "f", "U": "u", "I": "i"}
_VALID_SIZES = {"F": (4, 8), "U": (1, 2, 4, 8), "I": (1, 2, 4, 8)}
_HEADER_LIMIT = 1 << 16  # bytes; a longer "header" is not a PCD header
_COLOUR_FIELDS = ("rgb", "rgba")


@dataclass(frozen=True)
class _Field:
    name: str  # name in the file ("_" for padding)
    key: str  # unique name in the structured dtype
    dtype: np.dtype  # little-endian scalar type
    count: int

    @property
    def nbytes(self) -> int:
        return self.dtype.itemsize * self.count


@dataclass(frozen=True)
class _Header:
    fields: tuple[_Field, ...]
    width: int
    height: int
    points: int
    viewpoint: np.ndarray | None
    data: str
    data_offset: int  # bytes from the start of the file to the first data byte

    @property
    def point_size(self) -> int:
        return sum(f.nbytes for f in self.fields)

    @property
    def n_values(self) -> int:
        return sum(f.count for f in self.fields)

    def record_dtype(self) -> np.dtype:
        return np.dtype(
            [
                (f.key, f.dtype) if f.count == 1 else (f.key, f.dtype, (f.count,))
                for f in self.fields
            ]
        )


def _header_lines(path: Path, head: bytes) -> Iterator[tuple[str, int]]:
    """Yield ``(line, offset_after_line)`` for the header's lines, stopping after ``DATA``."""
    pos = 0
    while True:
        end = head.find(b"\n", pos)
        if end < 0:
            where = "in the first 64 KiB" if len(head) >= _HEADER_LIMIT else "before the file ends"
            raise FileFormatError(path, f"truncated PCD header: no 'DATA' line {where}")
        try:
            line = head[pos:end].decode("ascii").strip()
        except UnicodeDecodeError as err:
            raise FileFormatError(
                path, f"not a PCD file: header line at byte {pos} is not ASCII text"
            ) from err
        pos = end + 1
        yield line, pos
        if line.split(maxsplit=1)[:1] == ["DATA"]:
            return


def parse_header(path: Path, head: bytes) -> _Header:
    entries: dict[str, list[str]] = {}
    offset = 0
    for line, offset in _header_lines(path, head):  # noqa: B007 (offset used after the loop)
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        key = "FIELDS" if key == "COLUMNS" else key  # v0.5 spelling
        if not entries and key not in ("VERSION", "FIELDS"):
            raise FileFormatError(
                path,
                f"not a PCD file: expected the header to start with 'VERSION' or 'FIELDS', "
                f"got {line[:40]!r}",
            )
        if key not in _KNOWN_KEYS:
            raise FileFormatError(path, f"unknown PCD header line {line[:60]!r}")
        entries[key] = values
    return _header_from_entries(path, entries, offset)


_KNOWN_KEYS = (
    "VERSION",
    "FIELDS",
    "SIZE",
    "TYPE",
    "COUNT",
    "WIDTH",
    "HEIGHT",
    "VIEWPOINT",
    "POINTS",
    "DATA",
)


def _ints(path: Path, entries: dict[str, list[str]], key: str) -> list[int] | None:
    if key not in entries:
        return None
    try:
        values = [int(v) for v in entries[key]]
    except ValueError as err:
        raise FileFormatError(
            path, f"PCD header {key} must hold integers, got {entries[key]}"
        ) from err
    if any(v < 0 for v in values):
        raise FileFormatError(path, f"PCD header {key} must not be negative, got {entries[key]}")
    return values


def _header_from_entries(path: Path, entries: dict[str, list[str]], offset: int) -> _Header:
    names = entries.get("FIELDS")
    if not names:
        raise FileFormatError(path, "PCD header has no FIELDS line")
    n = len(names)
    sizes = _ints(path, entries, "SIZE") or [4] * n
    counts = _ints(path, entries, "COUNT") or [1] * n
    types = entries.get("TYPE") or ["F"] * n
    if not len(sizes) == len(types) == len(counts) == n:
        raise FileFormatError(
            path,
            f"PCD header FIELDS has {n} names but SIZE {len(sizes)}, TYPE {len(types)}, "
            f"COUNT {len(counts)} entries",
        )
    fields = tuple(
        _make_field(path, i, *spec)
        for i, spec in enumerate(zip(names, types, sizes, counts, strict=True))
    )
    repeated = sorted({f.name for f in fields if f.name != "_" and names.count(f.name) > 1})
    if repeated:
        raise FileFormatError(
            path, f"PCD header FIELDS names {', '.join(map(repr, repeated))} more than once"
        )
    width, height, points = _grid(path, entries)
    data = entries["DATA"][0].lower() if entries["DATA"] else ""
    if data not in PCD_DATA_KINDS:
        raise FileFormatError(
            path, f"unknown PCD DATA kind {data!r}; expected one of {', '.join(PCD_DATA_KINDS)}"
        )
    return _Header(fields, width, height, points, _viewpoint(path, entries), data, offset)


def _make_field(path: Path, index: int, name: str, typ: str, size: int, count: int) -> _Field:
    typ = typ.upper()
    if typ not in _VALID_SIZES or size not in _VALID_SIZES[typ]:
        raise FileFormatError(
            path,
            f"PCD field {name!r} has TYPE {typ} SIZE {size}; "
            "expected F (4, 8), U or I (1, 2, 4, 8)",
        )
    if count < 1:
        raise FileFormatError(path, f"PCD field {name!r} has COUNT {count}; expected >= 1")
    key = name if name != "_" else f"_pad{index}"
    return _Field(name, key, np.dtype(f"<{_TYPES[typ]}{size}"), count)


def _one(path: Path, entries: dict[str, list[str]], key: str) -> int | None:
    values = _ints(path, entries, key)
    if values is not None and len(values) != 1:
        raise FileFormatError(path, f"PCD header {key} must hold one integer, got {entries[key]}")
    return None if values is None else values[0]


def _grid(path: Path, entries: dict[str, list[str]]) -> tuple[int, int, int]:
    points = _one(path, entries, "POINTS")
    width = _one(path, entries, "WIDTH")
    width = points if width is None else width
    height = _one(path, entries, "HEIGHT")
    height = 1 if height is None else height
    if width is None:
        raise FileFormatError(path, "PCD header has neither WIDTH nor POINTS")
    points = width * height if points is None else points
    if width * height != points:
        raise FileFormatError(
            path,
            f"PCD header says WIDTH {width} × HEIGHT {height} = {width * height}, "
            f"but POINTS {points}",
        )
    return width, height, points


def _viewpoint(path: Path, entries: dict[str, list[str]]) -> np.ndarray | None:
    if "VIEWPOINT" not in entries:
        return None
    try:
        vp = np.array([float(v) for v in entries["VIEWPOINT"]], dtype=np.float64)
    except ValueError as err:
        raise FileFormatError(
            path, f"PCD VIEWPOINT must be 7 numbers, got {entries['VIEWPOINT']}"
        ) from err
    if vp.shape != (7,):
        raise FileFormatError(path, f"PCD VIEWPOINT must be 7 numbers, got {len(vp)}")
    return vp
