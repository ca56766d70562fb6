"""Washington RGB-D Object Dataset crops: ``*_crop.png`` and its siblings → the object's points.

A UW view is four files that share a stem (``apple_1_1_100``):

- ``<stem>_crop.png``: RGB uint8 crop around the object;
- ``<stem>_depthcrop.png``: uint16 depth in millimetres, 0 = no reading, registered to the RGB;
- ``<stem>_maskcrop.png``: 1-bit object mask, the dataset's automatic segmentation;
- ``<stem>_loc.txt``: ``x,y``, the 1-based top-left pixel of the crop in the 640×480 frame.

Back-projection follows UW's ``depthToCloud.m`` (Kinect v1, depth registered to RGB): for a crop
pixel ``(u, v)`` (1-based) of depth ``d`` (mm), ``X = (u + x0 − 1 − 320)·d / 570.3``,
``Y = (v + y0 − 1 − 240)·d / 570.3``, ``Z = d`` (converted to metres; X right, Y down, Z forward).
In 0-based frame coordinates ``(row, col)`` this is a centre of (239, 319): the preset
:data:`rgbd_rbf.io.UW_KINECT`, which holds these numbers once.

The reader returns the raw masked points. The UW masks hold a few per cent of far-background and
flying pixels; drop them with :func:`rgbd_rbf.features.clean_object_points` (or
:func:`rgbd_rbf.features.cleaned_points` on ``organized_points``, ``color`` and ``mask``)
before computing a signature.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from PIL import Image

from rgbd_rbf.errors import FileFormatError, InputError

from ._imagefile import open_image
from .intrinsics import UW_KINECT

__all__ = ["UW_CENTER", "UW_FOCAL", "UW_FRAME_SHAPE", "UWCrop", "read_uw_crop"]

UW_FOCAL = UW_KINECT.fx
"""Focal length of UW's Kinect in pixels (``depthToCloud.m``), both axes: 570.3."""

UW_CENTER = (UW_KINECT.cx + 1.0, UW_KINECT.cy + 1.0)
"""Optical centre ``(x, y)`` in UW's **1-based** pixel convention: (320, 240)."""

UW_FRAME_SHAPE = (480, 640)
"""``(rows, cols)`` of the full Kinect frame the crops are cut from."""

_SUFFIX = "_crop.png"
_LOC_PATTERN = re.compile(r"^\s*(\d+)\s*,\s*(\d+)\s*$")


@dataclass(frozen=True, eq=False)
class UWCrop:
    """One UW RGB-D Object view: the object's points plus the organized crop arrays.

    Attributes
    ----------
    points : (N, 3) float64
        Metres, camera frame (x right, y down, z forward): the pixels inside ``mask`` with a
        depth reading, in raster order of the crop.
    colors : (N, 3) uint8
        RGB of those points.
    depth : (h, w) float32
        Metres, NaN = no reading.
    color : (h, w, 3) uint8
        The RGB crop.
    mask : (h, w) bool
        The object mask from ``_maskcrop.png``; when the file is missing and the reader was
        called with ``mask="optional"``, every pixel (then ``mask_from_file`` is False).
    top_left : tuple of int
        ``(row, col)`` of the crop's first pixel in the 640×480 frame, 0-based.
    path : Path
        The ``_crop.png`` that was read.
    mask_from_file : bool
        False when no mask file existed and all valid depth pixels were taken as the object.

    Examples
    --------
    >>> from pathlib import Path
    >>> crop = read_uw_crop(Path("tests/data/uw/apple_1_1_100_crop.png"))
    >>> crop.points.shape[1], crop.colors.dtype.name, crop.top_left
    (3, 'uint8', (210, 270))
    """

    points: np.ndarray
    colors: np.ndarray
    depth: np.ndarray
    color: np.ndarray
    mask: np.ndarray
    top_left: tuple[int, int]
    path: Path
    mask_from_file: bool = True

    @property
    def object_mask(self) -> np.ndarray:
        """``(h, w)`` bool: inside the mask and with a depth reading (the pixels of ``points``).

        Examples
        --------
        >>> crop = read_uw_crop("tests/data/uw/apple_1_1_100_crop.png")
        >>> int(crop.object_mask.sum()) == len(crop.points)
        True
        """
        inside: np.ndarray = self.mask & np.isfinite(self.depth)
        return inside

    @property
    def organized_points(self) -> np.ndarray:
        """``(h, w, 3)`` float64 metres, camera frame, NaN where there is no depth reading.

        Every pixel of the crop, masked or not, so that grid neighbours can be compared. The
        same numbers as ``points``: UW depth is whole millimetres, so the float32 ``depth`` is
        rounded back to them before the float64 back-projection.
        """
        return backproject_crop(_whole_millimetres(self.depth), self.top_left)


def backproject_crop(depth: np.ndarray, top_left: tuple[int, int]) -> np.ndarray:
    """Back-project a UW depth crop to organized points with UW's intrinsics.

    Parameters
    ----------
    depth : (h, w) float
        Metres, NaN = no reading.
    top_left : tuple of int
        ``(row, col)`` of the crop's first pixel in the 640×480 frame, 0-based.

    Returns
    -------
    (h, w, 3) float64
        Metres, x right, y down, z forward; NaN where ``depth`` is NaN.

    Examples
    --------
    >>> import numpy as np
    >>> backproject_crop(np.array([[1.0]]), (239, 319)).tolist()  # the optical centre
    [[[0.0, 0.0, 1.0]]]
    """
    z = np.asarray(depth, dtype=np.float64)
    rows, cols = np.indices(z.shape, dtype=np.float64)
    # 1-based UW pixel u = col + 1, so u - 320 = frame_col + 1 - 320 (depthToCloud.m).
    x = (cols + top_left[1] + 1.0 - UW_CENTER[0]) * z / UW_FOCAL
    y = (rows + top_left[0] + 1.0 - UW_CENTER[1]) * z / UW_FOCAL
    return np.stack([x, y, z], axis=-1)


def read_uw_crop(
    crop_path: str | os.PathLike[str],
    *,
    mask: Literal["require", "optional"] = "require",
) -> UWCrop:
    """Read one UW RGB-D Object view from its ``*_crop.png`` and the three sibling files.

    Parameters
    ----------
    crop_path : str or path-like
        The ``<stem>_crop.png``; ``<stem>_depthcrop.png``, ``<stem>_maskcrop.png`` and
        ``<stem>_loc.txt`` are found beside it by name.
    mask : {"require", "optional"}
        With ``"optional"``, a missing mask file (the dataset lacks ``apple_1_1_22``'s) makes
        every valid depth pixel part of the object and sets ``mask_from_file=False``.

    Returns
    -------
    UWCrop
        Raw points (no cleaning; see :func:`rgbd_rbf.features.clean_object_points`).

    Raises
    ------
    FileFormatError
        A sibling is missing (the message names it), the images differ in size, the depth is
        not 16-bit, or the loc file is not ``x,y`` inside the 640×480 frame.
    InputError
        ``crop_path`` does not end in ``_crop.png``, or ``mask`` is not a known option.

    Examples
    --------
    >>> crop = read_uw_crop("tests/data/uw/banana_1_1_10_crop.png")
    >>> crop.depth.dtype.name, crop.mask.shape == crop.depth.shape, crop.mask_from_file
    ('float32', True, True)
    """
    path = Path(crop_path)
    if not path.name.endswith(_SUFFIX):
        raise InputError(f"crop_path must name a UW '*{_SUFFIX}' file; got {str(path)!r}")
    if mask not in ("require", "optional"):
        raise InputError(f"mask must be 'require' or 'optional'; got {mask!r}")
    stem = path.name[: -len(_SUFFIX)]
    siblings = {kind: path.with_name(f"{stem}_{kind}") for kind in _SIBLINGS}
    for kind, sibling in (("crop.png", path), *siblings.items()):
        if not sibling.is_file() and not (kind == "maskcrop.png" and mask == "optional"):
            raise FileFormatError(sibling, f"missing: the UW view {stem!r} needs {sibling.name}")
    color = _read_color(path)
    depth = _read_depth(siblings["depthcrop.png"], color.shape[:2])
    mask_file = siblings["maskcrop.png"]
    from_file = mask_file.is_file()
    obj_mask = _read_mask(mask_file, color.shape[:2]) if from_file else np.ones(depth.shape, bool)
    top_left = _read_loc(siblings["loc.txt"], color.shape[:2])
    return _assemble(path, color, depth, obj_mask, top_left, from_file)


_SIBLINGS = ("depthcrop.png", "maskcrop.png", "loc.txt")


def _assemble(
    path: Path,
    color: np.ndarray,
    depth: np.ndarray,
    mask: np.ndarray,
    top_left: tuple[int, int],
    mask_from_file: bool,
) -> UWCrop:
    """Select the object's points (mask & valid depth) and freeze everything in a UWCrop."""
    keep = mask & np.isfinite(depth)
    points = backproject_crop(_whole_millimetres(depth), top_left)[keep]
    colors = color[keep]
    for array in (points, colors, color, depth, mask):
        array.setflags(write=False)
    return UWCrop(points, colors, depth, color, mask, top_left, path, mask_from_file)


def _whole_millimetres(depth: np.ndarray) -> np.ndarray:
    """float64 metres from the float32 ones, rounded to the whole millimetres UW stores."""
    return np.round(depth.astype(np.float64) * 1000.0) / 1000.0


def _open_image(path: Path) -> Image.Image:
    """Decode a PNG sibling fully, every failure as a FileFormatError naming the file."""
    try:
        return open_image(path, formats=("PNG",))
    except FileFormatError as err:
        raise FileFormatError(path, f"not a readable image ({err.problem})") from err


def _read_color(path: Path) -> np.ndarray:
    """``(h, w, 3)`` uint8 RGB from the ``_crop.png`` (an alpha channel is dropped)."""
    image = _open_image(path)
    if image.mode not in ("RGB", "RGBA", "P", "L"):
        raise FileFormatError(path, f"expected an 8-bit RGB image; got Pillow mode {image.mode}")
    return np.array(image.convert("RGB"), dtype=np.uint8)


def _read_depth(path: Path, shape: tuple[int, ...]) -> np.ndarray:
    """``(h, w)`` float32 metres, NaN where the uint16 millimetre value is 0."""
    raw = np.asarray(_open_image(path))
    if raw.dtype != np.uint16 and raw.dtype != np.int32:
        raise FileFormatError(path, f"expected 16-bit depth in millimetres; got dtype {raw.dtype}")
    _check_shape(path, raw.shape, shape)
    depth: np.ndarray = raw.astype(np.float32) / np.float32(1000.0)
    depth[raw == 0] = np.nan
    return depth


def _read_mask(path: Path, shape: tuple[int, ...]) -> np.ndarray:
    """``(h, w)`` bool from the 1-bit (or 8-bit, nonzero = object) mask image."""
    mask = np.asarray(_open_image(path))
    if mask.ndim != 2:
        raise FileFormatError(path, f"expected a one-channel mask; got array shape {mask.shape}")
    _check_shape(path, mask.shape, shape)
    return np.array(mask != 0, dtype=bool)


def _check_shape(path: Path, got: tuple[int, ...], expected: tuple[int, ...]) -> None:
    """Raise when an image's (rows, cols) differ from the RGB crop's."""
    if tuple(got[:2]) != tuple(expected[:2]) or len(got) != 2:
        raise FileFormatError(
            path, f"size {got} (rows, cols) differs from the RGB crop's {tuple(expected[:2])}"
        )


def _read_loc(path: Path, shape: tuple[int, ...]) -> tuple[int, int]:
    """0-based ``(row, col)`` from the 1-based ``x,y`` of the loc file, checked to fit the frame."""
    text = path.read_text(encoding="ascii", errors="replace")
    match = _LOC_PATTERN.match(text)
    if match is None:
        raise FileFormatError(path, f"expected one line 'x,y' (1-based pixel); got {text[:40]!r}")
    x, y = int(match.group(1)), int(match.group(2))
    top_left = (y - 1, x - 1)
    rows, cols = UW_FRAME_SHAPE
    if x < 1 or y < 1 or top_left[0] + shape[0] > rows or top_left[1] + shape[1] > cols:
        raise FileFormatError(
            path,
            f"crop of {shape[0]}×{shape[1]} px at x,y = {x},{y} does not fit the 640×480 frame",
        )
    return top_left
