"""PLY point clouds (Stanford polygon format) through :mod:`plyfile`.

Only the ``vertex`` element is read: ``x y z`` and, when present, its colour as
``red green blue`` or ``r g b`` (uint8, or floats in 0…1). Faces, if any, are ignored.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import numpy as np
from plyfile import PlyData, PlyElement, PlyParseError

from ..errors import FileFormatError, InputError
from ._files import atomic_write, check_readable
from ._types import PointCloud

__all__ = ["read_ply", "write_ply"]

_COLOUR_NAMES = (("red", "green", "blue"), ("r", "g", "b"))


_TYPE_SIZES = {
    "char": 1, "int8": 1, "uchar": 1, "uint8": 1, "short": 2, "int16": 2, "ushort": 2,
    "uint16": 2, "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip
_HEADER_LIMIT = 1 << 16  # bytes; a longer "header" is not a PLY header
# What plyfile documents: PlyParseError (header or element data), ValueError for a header it
# cannot model (two elements or properties of one name, an unknown type); and numpy's
# OverflowError for an ASCII value out of its type's range (NumPy 2: "973300352096558" as a
# uchar, a crasher). Allocation sizes are checked first (_check_claims): no MemoryError here.
_PLY_ERRORS = (PlyParseError, ValueError, OverflowError)


def _min_element_bytes(props: list[list[str]], text: bool) -> int:
    """Fewest bytes one element can take: a value + separator in ASCII, its size in binary."""
    if text:
        return max(2 * len(props), 1)  # a list takes at least its count; a line its newline
    return sum(_TYPE_SIZES.get(p[1] if p[0] == "list" else p[0], 1) for p in props)


def _check_claims(path: Path, raw: bytes) -> None:
    """Refuse element counts that cannot fit in the file, before plyfile allocates for them.

    plyfile allocates ``count`` records up front (``numpy.empty``), so ``element vertex
    1000000000000`` would be an allocation driven by the header alone. Headers this light
    parser does not understand are left to plyfile, which refuses them.
    """
    end = raw.find(b"end_header", 0, _HEADER_LIMIT)
    if end < 0:
        raise FileFormatError(path, "no 'end_header' line in the first 64 KiB: not a PLY header")
    lines = [ln.split() for ln in raw[:end].decode("ascii", "replace").splitlines()]
    text = any(ln[:2] == ["format", "ascii"] for ln in lines)
    elements: list[tuple[str, int, list[list[str]]]] = []
    for ln in lines:
        if ln[:1] == ["element"] and len(ln) == 3 and ln[2].isdigit():
            elements.append((ln[1], int(ln[2]), []))
        elif ln[:1] == ["property"] and elements and len(ln) >= 3:
            elements[-1][2].append(ln[1:])
    body = len(raw) - end - len(b"end_header\n")
    need = sum(count * _min_element_bytes(props, text) for _, count, props in elements)
    if need > body:
        claims = ", ".join(f"{name} {count}" for name, count, _ in elements)
        raise FileFormatError(
            path,
            f"cannot parse PLY: truncated or lying header: elements ({claims}) need at least "
            f"{need} bytes, "
            f"the file holds {body} after the header",
        )


def _load(path: Path) -> PlyData:
    raw = path.read_bytes()
    if raw[:4] not in (b"ply\n", b"ply\r"):
        raise FileFormatError(path, f"not a PLY file: expected magic b'ply\\n', got {raw[:4]!r}")
    _check_claims(path, raw)
    # from memory: plyfile re-opens ASCII files by name and leaves that handle open
    with io.BytesIO(raw) as handle, warnings.catch_warnings():
        # plyfile reads an ASCII list with np.loadtxt, which warns on a list of length 0 (a
        # face or vertex list "0", valid PLY) and returns it empty, as it should: only that
        # warning is silenced (a short list is still PlyElementParseError "early end-of-line")
        warnings.filterwarnings(
            "ignore", message="loadtxt: input contained no data", category=UserWarning
        )
        try:
            return PlyData.read(handle, mmap=False)
        except _PLY_ERRORS as err:
            raise FileFormatError(path, f"cannot parse PLY ({type(err).__name__}: {err})") from err


def _colour(path: Path, vertex: np.ndarray) -> np.ndarray | None:
    names = vertex.dtype.names or ()
    for triple in _COLOUR_NAMES:
        if all(n in names for n in triple):
            channels = np.stack([vertex[n] for n in triple], axis=-1)
            if channels.dtype.kind == "f":
                # float colours are 0…1 by convention (Open3D, MeshLab)
                return np.asarray(np.clip(np.rint(channels * 255.0), 0, 255).astype(np.uint8))
            if channels.dtype != np.uint8:
                raise FileFormatError(
                    path, f"PLY colour {triple} is {channels.dtype}; expected uint8 or float 0..1"
                )
            return channels
    return None


def read_ply(path: str | os.PathLike[str], *, require_points: bool = True) -> PointCloud:
    """Read the vertices of a PLY file (ASCII or binary) as an unorganized point cloud.

    Parameters
    ----------
    path : str or path-like
        The ``.ply`` file.
    require_points : bool, default True
        Refuse a file without one vertex with finite x, y, z (as :func:`read_pcd`).

    Returns
    -------
    PointCloud
        ``xyz`` (N, 3) float32 metres (as stored), ``rgb`` (N, 3) uint8 or None, ``fields``
        every scalar vertex property by name.

    Raises
    ------
    FileFormatError
        Wrong magic, a damaged or truncated file, no ``vertex`` element or no ``x y z``, or
        (with ``require_points``) no valid vertex.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> xyz = np.array([[0.0, 0.0, 1.0], [0.1, 0.2, 1.5]], dtype=np.float32)
    >>> rgb = np.array([[255, 0, 0], [0, 255, 0]], dtype=np.uint8)
    >>> p = write_ply(pathlib.Path(tempfile.mkdtemp()) / "two.ply", PointCloud(xyz, rgb))
    >>> read_ply(p).rgb.tolist()
    [[255, 0, 0], [0, 255, 0]]
    """
    p = check_readable(path)
    ply = _load(p)
    if "vertex" not in ply:
        raise FileFormatError(p, "PLY file has no 'vertex' element")
    vertex = ply["vertex"].data
    names = vertex.dtype.names or ()
    if not all(c in names for c in "xyz"):
        raise FileFormatError(p, f"PLY vertices lack x, y, z; properties are {list(names)}")
    fields = {n: np.array(vertex[n]) for n in names if vertex.dtype[n].shape == ()}
    if any(fields[n].dtype == object for n in fields):
        fields = {n: v for n, v in fields.items() if v.dtype != object}  # list properties
    if not all(c in fields for c in "xyz"):
        lists = [c for c in "xyz" if c not in fields]
        raise FileFormatError(p, f"PLY vertex coordinates {lists} are list properties, not numbers")
    xyz = np.stack([fields[c] for c in "xyz"], axis=-1).astype(np.float32)
    cloud = PointCloud(xyz, _colour(p, vertex), fields)
    if require_points and cloud.n_valid == 0:
        raise FileFormatError(
            p,
            f"holds no valid point: all {cloud.n_points} vertices have NaN x, y or z "
            "(pass require_points=False to read it anyway)",
        )
    return cloud


def write_ply(path: str | os.PathLike[str], cloud: PointCloud, *, binary: bool = True) -> Path:
    """Write a point cloud's points (and colours) as a PLY file, atomically.

    Organized clouds are flattened in raster order; NaN points are kept (as NaN).

    Parameters
    ----------
    path : str or path-like
        Destination ``.ply`` file.
    cloud : PointCloud
        ``x y z`` from ``cloud.xyz`` (float32); ``red green blue`` (uint8) from ``cloud.rgb``.
    binary : bool, default True
        Binary little-endian, or ASCII when False.

    Returns
    -------
    pathlib.Path
        The written file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> xyz = np.array([[0.0, 0.0, 1.0]], dtype=np.float32)
    >>> p = write_ply(pathlib.Path(tempfile.mkdtemp()) / "one.ply", PointCloud(xyz), binary=False)
    >>> read_ply(p).xyz.tolist()
    [[0.0, 0.0, 1.0]]
    """
    if not isinstance(cloud, PointCloud):
        raise InputError(f"write_ply: cloud must be a PointCloud, got {type(cloud).__name__}")
    xyz = cloud.xyz.reshape(-1, 3)
    columns = [("x", "f4"), ("y", "f4"), ("z", "f4")]
    if cloud.rgb is not None:
        columns += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vertex = np.empty(xyz.shape[0], dtype=columns)
    for i, c in enumerate("xyz"):
        vertex[c] = xyz[:, i]
    if cloud.rgb is not None:
        rgb = cloud.rgb.reshape(-1, 3)
        for i, c in enumerate(("red", "green", "blue")):
            vertex[c] = rgb[:, i]
    ply = PlyData([PlyElement.describe(vertex, "vertex")], text=not binary, byte_order="<")
    return atomic_write(path, ply.write)
