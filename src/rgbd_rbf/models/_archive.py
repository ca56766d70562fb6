"""Reading a model file's ``.npz`` archive without trusting it: sizes first, nothing unpickled.

`read_archive` reads the zip members itself with numpy's ``.npy`` header parser rather than
``numpy.load``, so that sizes are checked before anything is inflated or allocated (the
members' declared sizes against the file's, each array's shape against its member's size):
a header that lies, a zip bomb or an object array (which would need unpickling) is refused
unread. What the header must hold is the caller's (`rgbd_rbf.models.persistence`).
"""

from __future__ import annotations

import os
import tokenize
import zipfile
import zlib
from collections.abc import Callable
from os import PathLike
from typing import Any

import numpy as np

from rgbd_rbf._runtime.limits import check_readable
from rgbd_rbf.errors import ModelFileError

__all__ = ["MAX_MODEL_BYTES", "read_archive"]

#: Decodes and checks the raw ``header`` member of a model file: ``(path, raw) -> header``.
HeaderDecoder = Callable[[str | PathLike[str], np.ndarray], dict[str, Any]]

# What zipfile, numpy's .npy reader and json document for damaged bytes (a flipped bit can
# land in a size, a compression-method or a flags field as well as in the data, caught by
# CRC-32): zipfile BadZipFile, NotImplementedError (unknown compression method), RuntimeError
# (an "encrypted" flag), EOFError and zlib.error (a truncated or damaged deflate stream),
# OSError / ValueError / OverflowError (a seek to a damaged offset); numpy ValueError (magic,
# header); json ValueError and RecursionError (a RuntimeError). numpy parses an .npy header
# dict with the tokenizer: a damaged one raises TokenError or SyntaxError (found by atheris).
# Sizes are checked before anything is allocated, so MemoryError is not among them; nor are
# KeyError / IndexError / TypeError / struct.error, which would be bugs of this module.
_CORRUPT_FILE_ERRORS = (
    OSError, EOFError, ValueError, zipfile.BadZipFile, NotImplementedError, RuntimeError,
    zlib.error, OverflowError, tokenize.TokenError, SyntaxError,
)  # fmt: skip
# A model's members unpack to about the file's size (np.savez stores them); compressed
# arrays of real nodes shrink a little. More than this is a damaged size or a zip bomb.
_MAX_INFLATION = 16
#: The largest model file read (bytes): a model is read whole, and real ones are kilobytes to
#: a few megabytes (300 classes of 10,000 nodes would be about 0.3 GB); more is not a model.
MAX_MODEL_BYTES = 1 << 30
_INFLATION_SLACK = 4 << 20


def read_archive(
    path: str | PathLike[str], decode_header: HeaderDecoder
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a model file's ``header`` member, decode and check it, then every other array.

    Parameters
    ----------
    path : path-like
        The ``.npz`` file.
    decode_header : callable ``(path, raw) -> dict``
        Decodes and checks the ``header`` member ``raw`` (``(n,)`` uint8), raising
        `ModelFileError` (or one of the decoders' documented errors) when it is not one.

    Returns
    -------
    header : dict
        What ``decode_header`` returned.
    arrays : dict of str to ndarray
        Every other member, by name without ``.npy``.

    Raises
    ------
    ModelFileError
        Missing, too large, not a zip of ``.npy`` members, damaged, a zip bomb, an object
        array, or a header ``decode_header`` refuses: one line naming the file.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> path = Path(tempfile.mkdtemp()) / "m.npz"
    >>> np.savez(path, header=np.frombuffer(b"{}", np.uint8), a=np.arange(3.0))
    >>> header, arrays = read_archive(path, lambda p, raw: json.loads(raw.tobytes()))
    >>> header, arrays["a"].tolist()
    ({}, [0.0, 1.0, 2.0])
    """
    try:
        check_readable(path, what="a model file", max_bytes=MAX_MODEL_BYTES, error=ModelFileError)
        with open(path, "rb") as fh:  # opened here so that it is closed whatever happens
            size = os.fstat(fh.fileno()).st_size
            if size >= 4 and fh.read(4) != b"PK\x03\x04":
                raise ModelFileError(path, "not an .npz archive: not an rgbd-rbf model file")
            fh.seek(0)
            with zipfile.ZipFile(fh) as zf:
                return _read_entries(path, zf, size, decode_header)
    except ModelFileError:
        raise
    except FileNotFoundError:
        raise ModelFileError(path, "no such file") from None
    except _CORRUPT_FILE_ERRORS as err:
        raise ModelFileError(path, f"cannot be read as a model file ({err!r})") from err


def _read_entries(
    path: str | PathLike[str], zf: zipfile.ZipFile, file_size: int, decode_header: HeaderDecoder
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read the header and every array of an open ``.npz`` zip, sizes checked first.

    Nothing is inflated or allocated beyond what the file can hold: the members' declared
    sizes are bounded by the file's size before reading (a zip bomb is refused unread), and
    each array's ``.npy`` header is checked against its member's size before its data is
    read. Object arrays are refused: nothing is ever unpickled.
    """
    infos = {info.filename: info for info in zf.infolist()}
    if len(infos) != len(zf.infolist()) or not all(n.endswith(".npy") for n in infos):
        raise ModelFileError(path, "not an .npz archive of distinct .npy members")
    declared = sum(info.file_size for info in infos.values())
    if declared > _MAX_INFLATION * file_size + _INFLATION_SLACK:
        raise ModelFileError(
            path,
            f"its members claim {declared} bytes unpacked from a {file_size}-byte file: "
            "refused unread (damaged, or a zip bomb)",
        )
    if "header.npy" not in infos:
        raise ModelFileError(path, "no 'header' entry: not an rgbd-rbf model file")
    header = decode_header(path, _read_npy(zf, infos["header.npy"]))
    arrays = {
        name[: -len(".npy")]: _read_npy(zf, info)
        for name, info in infos.items()
        if name != "header.npy"
    }
    return header, arrays


def _read_npy(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """One ``.npy`` member: header parsed, size checked, data read (CRC checked at the end)."""
    with zf.open(info) as fh:
        version = np.lib.format.read_magic(fh)  # ValueError without the .npy magic
        read_header = (
            np.lib.format.read_array_header_1_0
            if version == (1, 0)
            else np.lib.format.read_array_header_2_0
        )
        shape, fortran, dtype = read_header(fh)
        if dtype.hasobject:
            raise ValueError(
                f"member {info.filename!r} holds Python objects, which are never unpickled "
                "(allow_pickle=False)"
            )
        n_bytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
        if n_bytes > info.file_size:
            raise ValueError(
                f"member {info.filename!r} claims {n_bytes} bytes of data but holds at most "
                f"{info.file_size}"
            )
        data = fh.read(n_bytes)
        if len(data) != n_bytes or fh.read(1):  # also reaches EOF, where the CRC is checked
            raise ValueError(f"member {info.filename!r} does not hold exactly its array")
    array = np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    out: np.ndarray = array.copy()
    return out
