"""``sensor_msgs/CompressedImage`` → numpy: ``compressed`` colour and ``compressedDepth``.

image_transport's format strings say what the bytes hold: ``"rgb8; jpeg compressed bgr8"``
(colour: a PNG or JPEG of the image, whatever channel order the original had — decoders give
RGB), ``"16UC1; compressedDepth png"`` (a 12-byte configuration header, then a 16-bit PNG of
the raw depth units) and ``"32FC1; compressedDepth png"`` (the header's two floats ``a, b``
quantise inverse depth: ``depth = a / (v - b)`` for ``v > 0``). ROS 1's plugin writes the same
layout. Older recorders omit the header; the PNG signature tells.
"""

from __future__ import annotations

import io
import struct
import warnings
from typing import Any

import numpy as np
from PIL import Image

from ..errors import InputError
from ._imagefile import DECODE_ERRORS, MAX_IMAGE_PIXELS

__all__ = ["COMPRESSED_IMAGE", "compressed_color", "compressed_depth", "compressed_kind"]

COMPRESSED_IMAGE = "sensor_msgs/msg/CompressedImage"
_PNG = b"\x89PNG\r\n\x1a\n"
_HEADER = struct.Struct("<iff")  # compression format, depthQuantA, depthQuantB


def compressed_kind(fmt: str) -> str | None:
    """``"depth"``, ``"color"`` or None (unknown) from a CompressedImage ``format`` string.

    Examples
    --------
    >>> compressed_kind("16UC1; compressedDepth png"), compressed_kind("rgb8; jpeg compressed bgr8")
    ('depth', 'color')
    """
    text = fmt.lower()
    if "compresseddepth" in text:
        return "depth"
    if any(word in text for word in ("jpeg", "jpg", "png")) and not text.startswith(
        ("16uc1", "32fc1", "mono16")
    ):
        return "color"
    return None


def _decode(data: bytes, what: str) -> np.ndarray:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a damaged stream often decodes "with a warning"
            with Image.open(io.BytesIO(data), formats=("PNG", "JPEG")) as image:
                w, h = image.size
                if not 0 < w * h <= MAX_IMAGE_PIXELS:
                    raise InputError(f"{what}: header claims {w} × {h} pixels")
                image.load()
                return np.asarray(image)
    except InputError:
        raise
    except DECODE_ERRORS as err:  # Pillow's, as for image files (io._imagefile)
        raise InputError(f"{what}: cannot decode ({type(err).__name__}: {err})") from err


def compressed_color(msg: Any) -> np.ndarray:
    """Colour ``(H, W, 3)`` uint8 RGB of a ``compressed`` image.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> buf = io.BytesIO()
    >>> Image.fromarray(np.full((2, 3, 3), 9, np.uint8)).save(buf, format="PNG")
    >>> msg = SimpleNamespace(format="rgb8; png compressed rgb8", data=buf.getvalue())
    >>> compressed_color(msg).shape
    (2, 3, 3)
    """
    pixels = _decode(bytes(msg.data), f"compressed colour image ({msg.format!r})")
    if pixels.ndim == 2:
        pixels = np.repeat(pixels[..., None], 3, axis=2)
    if pixels.dtype != np.uint8 or pixels.shape[2] not in (3, 4):
        raise InputError(f"compressed colour image: expected 8-bit RGB; got {pixels.dtype} "
                         f"{pixels.shape}")  # fmt: skip
    return np.ascontiguousarray(pixels[..., :3])


def compressed_depth(msg: Any, units_per_metre: float) -> np.ndarray:
    """Depth ``(H, W)`` float32 metres (NaN = none) of a ``compressedDepth`` image.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> buf = io.BytesIO()
    >>> Image.fromarray(np.array([[1500, 0]], np.uint16)).save(buf, format="PNG")
    >>> msg = SimpleNamespace(format="16UC1; compressedDepth png", data=buf.getvalue())
    >>> compressed_depth(msg, 1000.0).tolist()
    [[1.5, nan]]
    """
    depth: np.ndarray
    data = bytes(msg.data)
    header = None
    if not data.startswith(_PNG) and len(data) > _HEADER.size:
        header, data = _HEADER.unpack_from(data), data[_HEADER.size :]
    raw = _decode(data, f"compressedDepth image ({msg.format!r})")
    encoding = msg.format.split(";")[0].strip()
    if encoding == "32FC1":
        if header is None:
            raise InputError("32FC1 compressedDepth image without its quantisation header")
        _, a, b = header
        v = raw.astype(np.float64)
        # a damaged header (a = 0, v = b: 0 / 0; a huge a: overflow) gives no reading, not a
        # warning: every non-finite or non-positive depth becomes NaN below
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            depth = np.where(v > 0, a / (v - b), np.nan).astype(np.float32)
        depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
        return depth
    if raw.dtype != np.uint16 and raw.dtype.kind not in "iu":
        raise InputError(f"compressedDepth image decodes to {raw.dtype}; expected 16-bit")
    raw = raw.astype(np.uint16)
    depth = raw.astype(np.float32) / np.float32(units_per_metre)
    depth[raw == 0] = np.nan
    return depth
