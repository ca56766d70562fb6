"""Depth and colour images → a :class:`~rgbd_rbf.io.Frame`.

Depth images store integers whose meaning depends on the dataset; :data:`DEPTH_ENCODINGS`
names each and :func:`read_depth` turns them into float32 metres with NaN where the sensor gave
no reading. The encodings were checked on the frames in ``../shared/data`` (their SOURCE notes):

======== ======================================================================================
``mm``   uint16 millimetres, 0 = none (Kinect/OpenNI, PCL's TIFF grabber, UW RGB-D)
``tum``  uint16, metres = value / 5000 (TUM RGB-D)
``ycb``  uint16, metres = value / 10000 (YCB-Video / PoseCNN, ``factor_depth``)
``sun``  uint16 millimetres rotated right by 3 bits: ``mm = (v >> 3) | (v << 13)`` (SUN RGB-D)
``nyu``  16-bit raw Kinect disparity PGM, little-endian despite the PGM rule; metres =
         351.3 / (1092.5 − raw), 2047 = none (NYU Depth v2, as Open3D reads it)
``m``    float32 metres (32-bit float TIFF), 0 / non-finite = none
======== ======================================================================================
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import FileFormatError, InputError
from ._files import check_readable
from ._imagefile import open_image
from ._types import Frame
from .intrinsics import KINECT_V1, CameraIntrinsics

__all__ = ["DEPTH_ENCODINGS", "read_color", "read_depth", "read_rgbd"]

_NYU_INVALID = 2047  # raw disparity of "no return" on the Kinect v1
_NYU_NUMERATOR, _NYU_OFFSET = 351.3, 1092.5  # Open3D's NYU conversion, metres


def _open(path: Path) -> Image.Image:
    """Open and decode an image fully, every failure as FileFormatError (see ``_imagefile``)."""
    return open_image(path)


def _uint16_pixels(path: Path, image: Image.Image) -> np.ndarray:
    """Return the raw 16-bit values of a single-channel image (PNG/TIFF ``I;16*``, PGM ``I``)."""
    if image.mode not in ("I;16", "I;16L", "I;16B", "I"):
        raise FileFormatError(
            path,
            f"expected a 16-bit single-channel depth image, got Pillow mode {image.mode!r}",
        )
    values = np.asarray(image)
    if values.dtype.kind == "i" and (values.min(initial=0) < 0 or values.max(initial=0) > 65535):
        raise FileFormatError(path, "depth values do not fit 16 bits; is this a depth image?")
    return values.astype(np.uint16)


def _scaled(units_per_metre: float) -> Callable[[Path, Image.Image], np.ndarray]:
    def decode(path: Path, image: Image.Image) -> np.ndarray:
        raw = _uint16_pixels(path, image)
        # division, not multiplication by 0.001: 1500 / 1000 is exactly 1.5 in float32
        depth: np.ndarray = raw.astype(np.float32) / np.float32(units_per_metre)
        depth[raw == 0] = np.nan
        return depth

    return decode


def _sun(path: Path, image: Image.Image) -> np.ndarray:
    raw = _uint16_pixels(path, image)
    mm = (raw >> 3) | (raw << 13)  # rotate right by 3 bits within 16 bits (uint16 wraps)
    depth: np.ndarray = mm.astype(np.float32) / np.float32(1000)
    depth[mm == 0] = np.nan
    return depth


def _nyu(path: Path, image: Image.Image) -> np.ndarray:
    raw = _uint16_pixels(path, image)
    if image.format == "PPM":
        # NYU's PGMs are little-endian, Pillow reads PGM big-endian as the format says
        raw = raw.byteswap()
    disparity = raw.astype(np.float64)
    with np.errstate(divide="ignore"):
        depth = (_NYU_NUMERATOR / (_NYU_OFFSET - disparity)).astype(np.float32)
    depth[(raw >= _NYU_INVALID) | (disparity >= _NYU_OFFSET)] = np.nan
    return depth


def _metres(path: Path, image: Image.Image) -> np.ndarray:
    if image.mode != "F":
        raise FileFormatError(
            path, f"encoding 'm' expects a 32-bit float image (mode 'F'), got {image.mode!r}"
        )
    depth = np.array(image, dtype=np.float32)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    return depth


#: depth encoding name → one-line description (see the module docstring)
DEPTH_ENCODINGS: dict[str, str] = {
    "mm": "uint16 millimetres, 0 = none (Kinect/OpenNI, UW RGB-D, PCL TIFF)",
    "tum": "uint16, metres = value / 5000 (TUM RGB-D)",
    "ycb": "uint16, metres = value / 10000 (YCB-Video / PoseCNN)",
    "sun": "uint16 mm rotated right by 3 bits (SUN RGB-D)",
    "nyu": "16-bit little-endian raw Kinect disparity PGM, 351.3 / (1092.5 - raw) (NYU v2)",
    "m": "float32 metres (float TIFF)",
}

_DECODERS: dict[str, Callable[[Path, Image.Image], np.ndarray]] = {
    "mm": _scaled(1000),
    "tum": _scaled(5000),
    "ycb": _scaled(10000),
    "sun": _sun,
    "nyu": _nyu,
    "m": _metres,
}


def _check_encoding(encoding: str) -> str:
    if encoding not in _DECODERS:
        raise InputError(
            f"depth_encoding must be one of {', '.join(map(repr, DEPTH_ENCODINGS))}; "
            f"got {encoding!r}"
        )
    return encoding


def read_depth(path: str | os.PathLike[str], encoding: str = "mm") -> np.ndarray:
    """Read a depth image as float32 metres.

    Parameters
    ----------
    path : str or path-like
        16-bit PNG / TIFF / PGM (or 32-bit float TIFF for ``"m"``).
    encoding : str, default "mm"
        One of :data:`DEPTH_ENCODINGS`.

    Returns
    -------
    depth : (H, W) float32 array, metres
        NaN where there is no reading.

    Raises
    ------
    InputError
        Unknown encoding (the message lists the valid names).
    FileFormatError
        The file cannot be decoded, or is not a 16-bit single-channel (or float) image.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from PIL import Image
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "d.png"
    >>> Image.fromarray(np.array([[0, 1500]], dtype=np.uint16)).save(p)
    >>> read_depth(p, "mm").tolist()
    [[nan, 1.5]]
    """
    decode = _DECODERS[_check_encoding(encoding)]
    p = check_readable(path)
    return decode(p, _open(p))


def read_color(path: str | os.PathLike[str]) -> np.ndarray:
    """Read a colour image (PNG, JPEG, TIFF, PPM, ...) as RGB uint8.

    Grey, palette and RGBA images are converted to RGB (alpha dropped).

    Parameters
    ----------
    path : str or path-like
        The image file.

    Returns
    -------
    color : (H, W, 3) uint8 array

    Raises
    ------
    FileFormatError
        The file cannot be decoded, or holds 16-bit or float samples (not a colour image).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from PIL import Image
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "c.png"
    >>> Image.fromarray(np.full((2, 3, 3), 200, dtype=np.uint8)).save(p)
    >>> read_color(p).shape
    (2, 3, 3)
    """
    p = check_readable(path)
    image = _open(p)
    if image.mode.startswith("I") or image.mode == "F":
        raise FileFormatError(
            p, f"expected an 8-bit colour image, got Pillow mode {image.mode!r} (a depth image?)"
        )
    rgb: np.ndarray = np.asarray(image.convert("RGB"), dtype=np.uint8).copy()
    return rgb


def read_rgbd(
    depth_path: str | os.PathLike[str],
    color_path: str | os.PathLike[str] | None = None,
    *,
    intrinsics: CameraIntrinsics = KINECT_V1,
    depth_encoding: str = "mm",
) -> Frame:
    """Read a depth image (and a registered colour image) into a depth :class:`Frame`.

    :func:`~rgbd_rbf.io.read_frame` does the same and reads clouds too, and takes a preset
    name or a JSON file for the intrinsics.

    Parameters
    ----------
    depth_path : str or path-like
        Depth image, see :func:`read_depth`.
    color_path : str or path-like, optional
        Colour image of the same size, see :func:`read_color`.
    intrinsics : CameraIntrinsics, default KINECT_V1
        Pinhole model of the depth image.
    depth_encoding : str, default "mm"
        One of :data:`DEPTH_ENCODINGS`.

    Returns
    -------
    Frame
        ``depth`` (H, W) float32 metres (NaN = none), ``color`` (H, W, 3) uint8 or None.

    Raises
    ------
    InputError
        Unknown encoding; colour and depth of different sizes (both shapes named);
        intrinsics of another image size.
    FileFormatError
        A file cannot be decoded.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from PIL import Image
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> Image.fromarray(np.full((4, 6), 5000, dtype=np.uint16)).save(d / "depth.png")
    >>> Image.fromarray(np.zeros((4, 6, 3), dtype=np.uint8)).save(d / "rgb.png")
    >>> cam = CameraIntrinsics(525.0, 525.0, 2.5, 1.5)
    >>> frame = read_rgbd(d / "depth.png", d / "rgb.png", intrinsics=cam, depth_encoding="tum")
    >>> float(frame.depth[0, 0]), frame.color.shape
    (1.0, (4, 6, 3))
    """
    depth = read_depth(depth_path, depth_encoding)
    color = None if color_path is None else read_color(color_path)
    if color is not None and color.shape[:2] != depth.shape:
        raise InputError(
            f"read_rgbd: colour image {color_path} is {color.shape[:2]} (H, W) but depth image "
            f"{depth_path} is {depth.shape}; they must be registered images of the same size"
        )
    return Frame(depth, color, intrinsics)
