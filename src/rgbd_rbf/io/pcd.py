"""PCL's PCD point-cloud files: ``ascii``, ``binary`` and ``binary_compressed`` (LZF).

The layout follows PCL's ``pcd_io.cpp`` (format v0.7; v0.5/0.6 headers without ``SIZE``/``TYPE``/
``VIEWPOINT`` are read with PCL's defaults). A header of text lines ends with ``DATA <kind>``:

* ``ascii``: one point per line, the values of every field in order;
* ``binary``: ``POINTS`` little-endian records of all fields (array of structs);
* ``binary_compressed``: uint32 compressed size, uint32 uncompressed size, then an LZF block
  that expands to the fields one after another (struct of arrays: all ``x``, then all ``y``…).

Decoding is vectorised (``numpy.frombuffer`` with a structured dtype, no loop over points);
LZF is python-lzf, a wrapper of the reference liblzf, imported only when a ``binary_compressed``
file is read or written (it is the optional extra ``lzf``: it has no wheels). Sizes claimed by
the header are checked against the file's real size before any large buffer is allocated.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InputError, MissingExtraError
from ._files import atomic_write, check_readable
from ._pcd_header import (
    _COLOUR_FIELDS,
    _HEADER_LIMIT,
    _VALID_SIZES,
    PCD_DATA_KINDS,
    _Field,
    _Header,
    parse_header,
)
from ._types import PointCloud, origin_as_missing, pack_rgb, unpack_rgb

__all__ = ["PCD_DATA_KINDS", "read_pcd", "write_pcd"]

# liblzf back-references copy at most 264 bytes for 3 bytes of input: no LZF block expands more
# than ~88 times, so a claimed uncompressed size beyond this ratio is a lie.
_LZF_MAX_RATIO = 100

# --------------------------------------------------------------------------- data


def _lzf(path: Path, doing: str) -> Any:
    """Return the ``lzf`` module, or raise naming the extra that installs it."""
    try:
        import lzf
    except ImportError as err:
        raise MissingExtraError(f"{path}: {doing} a binary_compressed (LZF) PCD", "lzf") from err
    return lzf


def _decode_binary(path: Path, hdr: _Header, body: bytes) -> dict[str, np.ndarray]:
    records = np.frombuffer(body, dtype=hdr.record_dtype(), count=hdr.points)
    return {f.key: np.array(records[f.key]) for f in hdr.fields}


def _check_compressed_sizes(path: Path, hdr: _Header, body_size: int, sizes: bytes) -> int:
    if len(sizes) < 8:
        raise FileFormatError(
            path, "truncated: binary_compressed data lacks its 8-byte size prefix"
        )
    compressed, uncompressed = struct.unpack("<II", sizes)
    expected = hdr.points * hdr.point_size
    if uncompressed != expected:
        raise FileFormatError(
            path,
            f"header says POINTS {hdr.points} × {hdr.point_size} bytes = {expected} bytes, "
            f"but the compressed block expands to {uncompressed} bytes",
        )
    if compressed > body_size - 8:
        raise FileFormatError(
            path,
            f"truncated: the compressed block claims {compressed} bytes, the file holds "
            f"{body_size - 8} after the header",
        )
    if uncompressed > _LZF_MAX_RATIO * max(compressed, 1):
        raise FileFormatError(
            path,
            f"header claims {uncompressed} bytes from a {compressed}-byte LZF block, "
            "more than LZF can expand",
        )
    return int(compressed)


def _decode_compressed(path: Path, hdr: _Header, body: bytes) -> dict[str, np.ndarray]:
    compressed = _check_compressed_sizes(path, hdr, len(body), body[:8])
    expected = hdr.points * hdr.point_size
    if expected == 0:
        raw = b""
    else:
        try:
            raw = _lzf(path, "reading").decompress(body[8 : 8 + compressed], expected)
        except ValueError as err:
            raise FileFormatError(
                path, f"corrupt LZF data in binary_compressed block: {err}"
            ) from err
        if raw is None or len(raw) != expected:
            got = "more" if raw is None else str(len(raw))
            raise FileFormatError(
                path, f"corrupt LZF data: expected {expected} bytes after expansion, got {got}"
            )
    out: dict[str, np.ndarray] = {}
    offset = 0
    for f in hdr.fields:  # struct of arrays: every field's values are contiguous
        values = np.frombuffer(raw, dtype=f.dtype, count=hdr.points * f.count, offset=offset)
        out[f.key] = values.reshape(hdr.points, f.count).copy() if f.count > 1 else values.copy()
        offset += hdr.points * f.nbytes
    return out


def _decode_ascii(path: Path, hdr: _Header, body: bytes) -> dict[str, np.ndarray]:
    tokens = body.split()
    if len(tokens) != hdr.points * hdr.n_values:
        raise FileFormatError(
            path,
            f"header says POINTS {hdr.points} with {hdr.n_values} values each "
            f"({hdr.points * hdr.n_values} values), but the data holds {len(tokens)} values",
        )
    table = np.array(tokens, dtype=np.bytes_).reshape(hdr.points, hdr.n_values)
    out: dict[str, np.ndarray] = {}
    col = 0
    for f in hdr.fields:
        cells = table[:, col : col + f.count]
        out[f.key] = _parse_column(path, f, cells if f.count > 1 else cells[:, 0])
        col += f.count
    return out


def _parse_column(path: Path, f: _Field, cells: np.ndarray) -> np.ndarray:
    try:
        if f.name in _COLOUR_FIELDS and f.dtype == np.float32 and _all_int_tokens(cells):
            # PCL writes a float 'rgb' field to ASCII as its uint32 bit pattern
            return cells.astype(np.uint32).view(np.float32)
        return cells.astype(f.dtype)
    except (ValueError, OverflowError) as err:
        raise FileFormatError(
            path, f"ASCII value of field {f.name!r} is not a valid {f.dtype.name}: {err}"
        ) from err


def _all_int_tokens(cells: np.ndarray) -> bool:
    return cells.size > 0 and bool(np.char.isdigit(cells).all())


_DECODERS = {
    "ascii": _decode_ascii,
    "binary": _decode_binary,
    "binary_compressed": _decode_compressed,
}


def _check_body_size(path: Path, hdr: _Header, body_size: int) -> None:
    """Refuse a header whose claimed data cannot fit in the file, before allocating."""
    if hdr.data == "binary":
        need, what = hdr.points * hdr.point_size, "bytes"
    elif hdr.data == "ascii":
        # each value takes at least one character and one separator
        need, what = max(hdr.points * hdr.n_values * 2 - 1, 0), "bytes of ASCII"
    else:
        need, what = (8 if hdr.points else 0), "bytes"
    if body_size < need:
        raise FileFormatError(
            path,
            f"truncated or lying header: POINTS {hdr.points} × {hdr.point_size}-byte points "
            f"need at least {need} {what} of DATA {hdr.data}, the file holds {body_size}",
        )


# --------------------------------------------------------------------------- public


def read_pcd(path: str | os.PathLike[str], *, require_points: bool = True) -> PointCloud:
    r"""Read a PCL ``.pcd`` file (``ascii``, ``binary`` or ``binary_compressed``).

    Parameters
    ----------
    path : str or path-like
        The ``.pcd`` file.
    require_points : bool, default True
        Refuse a cloud without a single valid point (every x, y or z NaN, or ``POINTS 0``):
        nothing downstream can use it, and it usually means a failed capture or export. Pass
        False to read such a file anyway.

    Returns
    -------
    PointCloud
        ``xyz`` float32 ``(H, W, 3)`` if ``HEIGHT`` > 1 (organized), else ``(N, 3)``; NaN =
        no point (in an organized cloud also a point at exactly (0, 0, 0), which drivers
        that write no NaN give a pixel without a reading). ``rgb`` uint8 from a packed
        ``rgb``/``rgba`` field (float32 or uint32, ``R = (v >> 16) & 255``), or None.
        ``fields`` holds every field in its file dtype, as stored (padding ``_`` fields
        dropped); ``viewpoint`` the ``VIEWPOINT`` line.

    Raises
    ------
    FileFormatError
        Not a PCD file, unknown ``DATA`` kind or field type, a header whose sizes disagree
        with each other or with the file (checked before allocating), truncated or corrupt
        data, no ``x y z`` fields, or (with ``require_points``) no valid point.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "tiny.pcd"
    >>> _ = p.write_text("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
    ...                  "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0 0 1\n0.5 0 2\n")
    >>> cloud = read_pcd(p)
    >>> cloud.xyz.tolist(), cloud.is_organized
    ([[0.0, 0.0, 1.0], [0.5, 0.0, 2.0]], False)
    """
    p = check_readable(path)
    with p.open("rb") as handle:
        head = handle.read(_HEADER_LIMIT)
        hdr = parse_header(p, head)
        body_size = p.stat().st_size - hdr.data_offset
        _check_body_size(p, hdr, body_size)
        handle.seek(hdr.data_offset)
        body = handle.read()
    columns = _DECODERS[hdr.data](p, hdr, body)
    return _to_cloud(p, hdr, columns, require_points)


def _to_cloud(
    path: Path, hdr: _Header, columns: dict[str, np.ndarray], require_points: bool
) -> PointCloud:
    lead = (hdr.height, hdr.width) if hdr.height > 1 else (hdr.points,)
    fields = {
        f.name: columns[f.key].reshape(*lead, *((f.count,) if f.count > 1 else ()))
        for f in hdr.fields
        if f.name != "_"
    }
    missing = [c for c in "xyz" if c not in fields or fields[c].ndim != len(lead)]
    if missing:
        raise FileFormatError(
            path, f"PCD has no usable {' '.join(missing)} field(s); fields are {list(fields)}"
        )
    xyz = np.stack([fields[c] for c in "xyz"], axis=-1).astype(np.float32, copy=False)
    if xyz.ndim == 3:  # a pixel grid: a pixel at the camera centre has no reading
        origin_as_missing(xyz)
    cloud = PointCloud(xyz, _colour(fields, len(lead)), fields, hdr.viewpoint)
    if require_points and cloud.n_valid == 0:
        zero = " or lie at (0, 0, 0)" if xyz.ndim == 3 else ""
        raise FileFormatError(
            path,
            f"holds no valid point: all {hdr.points} points have NaN x, y or z{zero} "
            "(pass require_points=False to read it anyway)",
        )
    return cloud


def _colour(fields: dict[str, np.ndarray], ndim: int) -> np.ndarray | None:
    for name in _COLOUR_FIELDS:
        values = fields.get(name)
        if values is not None and values.ndim == ndim and values.dtype.itemsize == 4:
            return unpack_rgb(values)
    return None


# --------------------------------------------------------------------------- writing


def _columns_to_write(cloud: PointCloud) -> dict[str, np.ndarray]:
    """x, y, z from ``cloud.xyz``; every other field from ``cloud.fields``; rgb if absent."""
    columns: dict[str, np.ndarray] = {}
    names = list(cloud.fields)
    for c in "xyz":
        if c not in names:
            names.insert("xyz".index(c), c)
    for name in names:
        if name in "xyz" and len(name) == 1:
            columns[name] = cloud.xyz[..., "xyz".index(name)]
        else:
            columns[name] = np.asarray(cloud.fields[name])
    if cloud.rgb is not None and not any(n in columns for n in _COLOUR_FIELDS):
        columns["rgb"] = pack_rgb(cloud.rgb)
    return columns


def _type_code(name: str, values: np.ndarray) -> tuple[str, int, np.ndarray]:
    if values.dtype == np.bool_:
        values = values.astype(np.uint8)
    code = {"f": "F", "u": "U", "i": "I"}.get(values.dtype.kind)
    if code is None or values.dtype.itemsize not in _VALID_SIZES[code]:
        raise InputError(
            f"write_pcd: field {name!r} has dtype {values.dtype}; PCD stores float32/64 and "
            "(u)int8/16/32/64 only"
        )
    return code, values.dtype.itemsize, values.astype(values.dtype.newbyteorder("<"), copy=False)


def _header_text(cloud: PointCloud, specs: list[tuple[str, str, int, int]], data: str) -> bytes:
    vp = cloud.viewpoint if cloud.viewpoint is not None else (0, 0, 0, 1, 0, 0, 0)
    lines = [
        "# .PCD v0.7 - Point Cloud Data file format",
        "VERSION 0.7",
        "FIELDS " + " ".join(s[0] for s in specs),
        "SIZE " + " ".join(str(s[2]) for s in specs),
        "TYPE " + " ".join(s[1] for s in specs),
        "COUNT " + " ".join(str(s[3]) for s in specs),
        f"WIDTH {cloud.width}",
        f"HEIGHT {cloud.height}",
        "VIEWPOINT " + " ".join(f"{float(v):.17g}" for v in vp),
        f"POINTS {cloud.n_points}",
        f"DATA {data}",
    ]
    return ("\n".join(lines) + "\n").encode("ascii")


def _ascii_column(name: str, code: str, values: np.ndarray) -> list[np.ndarray]:
    if name in _COLOUR_FIELDS and values.dtype == np.float32:
        values, code = values.view(np.uint32), "U"  # as PCL: packed colour as its uint32 bits
    fmt = {"F": "%.9g" if values.dtype.itemsize == 4 else "%.17g"}.get(code, "%d")
    return [np.char.mod(fmt, values[:, j]) for j in range(values.shape[1])]


def _body(
    specs: list[tuple[str, str, int, int]], flat: list[np.ndarray], data: str, path: Path
) -> bytes:
    n = flat[0].shape[0] if flat else 0
    if data == "ascii":
        cols = [c for s, v in zip(specs, flat, strict=True) for c in _ascii_column(s[0], s[1], v)]
        return "".join(" ".join(row) + "\n" for row in zip(*cols, strict=True)).encode("ascii")
    if data == "binary":
        dtype = np.dtype([(f"f{i}", v.dtype, (v.shape[1],)) for i, v in enumerate(flat)])
        records = np.empty(n, dtype=dtype)
        for i, v in enumerate(flat):
            records[f"f{i}"] = v
        return records.tobytes()
    raw = b"".join(np.ascontiguousarray(v).tobytes() for v in flat)  # struct of arrays
    lzf = _lzf(path, "writing")
    packed = lzf.compress(raw, len(raw) + len(raw) // 16 + 64) if raw else b""
    return struct.pack("<II", len(packed), len(raw)) + packed


def write_pcd(path: str | os.PathLike[str], cloud: PointCloud, *, data: str = "binary") -> Path:
    """Write a :class:`PointCloud` as a PCD v0.7 file, atomically (temporary file + rename).

    Parameters
    ----------
    path : str or path-like
        Destination ``.pcd`` file.
    cloud : PointCloud
        What to write. ``x y z`` come from ``cloud.xyz`` (float32); every other entry of
        ``cloud.fields`` is written in its dtype and order; ``cloud.rgb`` is added as a packed
        uint32 ``rgb`` field when the fields hold no ``rgb``/``rgba``. An organized cloud keeps
        its ``WIDTH``/``HEIGHT``.
    data : {"binary", "ascii", "binary_compressed"}, default "binary"
        Encoding of the point data. ASCII floats use 9 (float32) or 17 (float64) significant
        digits, so that they read back bit for bit.

    Returns
    -------
    pathlib.Path
        The written file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> xyz = np.array([[0.0, 0.1, 1.0], [0.2, 0.3, 2.0]], dtype=np.float32)
    >>> p = write_pcd(pathlib.Path(tempfile.mkdtemp()) / "two.pcd", PointCloud(xyz))
    >>> np.array_equal(read_pcd(p).xyz, xyz)
    True
    """
    if not isinstance(cloud, PointCloud):
        raise InputError(f"write_pcd: cloud must be a PointCloud, got {type(cloud).__name__}")
    if data not in PCD_DATA_KINDS:
        raise InputError(
            f"write_pcd: data must be one of {', '.join(PCD_DATA_KINDS)}, got {data!r}"
        )
    lead = cloud.xyz.shape[:-1]
    specs: list[tuple[str, str, int, int]] = []
    flat: list[np.ndarray] = []
    for name, values in _columns_to_write(cloud).items():
        code, size, values = _type_code(name, values)
        per_point = int(np.prod(values.shape[len(lead) :]))  # COUNT
        values = values.reshape(int(np.prod(lead)), per_point)
        specs.append((name, code, size, values.shape[1]))
        flat.append(values)
    payload = _header_text(cloud, specs, data) + _body(specs, flat, data, Path(path))
    return atomic_write(path, lambda f: f.write(payload))
