"""The one reader of frames: :func:`read_frame` (a file → a :class:`~rgbd_rbf.io.Frame`).

A frame file is an organized cloud (``.pcd``, ``.ply``) or a depth image (PNG, TIFF, PGM …,
with an optional registered colour image). Depth images need their camera: a preset name of
:data:`~rgbd_rbf.io.INTRINSICS_PRESETS`, a JSON file or a
:class:`~rgbd_rbf.io.CameraIntrinsics` (:func:`~rgbd_rbf.io.resolve_intrinsics`), and the
encoding of their integers (:data:`~rgbd_rbf.io.DEPTH_ENCODINGS`). The CLI, streams and the
sample's demo scene all read frames here.
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InputError
from ._types import Frame
from .images import read_rgbd
from .intrinsics import CameraIntrinsics, resolve_intrinsics
from .pcd import read_pcd
from .ply import read_ply

__all__ = ["CLOUD_SUFFIXES", "read_frame"]

CLOUD_SUFFIXES = (".pcd", ".ply")
"""File suffixes read as organized clouds (any case); every other file is a depth image."""


def read_frame(
    path: str | os.PathLike[str],
    color: str | os.PathLike[str] | None = None,
    intrinsics: CameraIntrinsics | str | os.PathLike[str] | None = None,
    *,
    depth_encoding: str = "mm",
) -> Frame:
    """Read one frame: an organized PCD/PLY cloud, or a depth (+ colour) image pair.

    Parameters
    ----------
    path : str or path-like
        ``.pcd`` / ``.ply`` organized cloud (its colour is the file's), or a depth image
        (see :func:`~rgbd_rbf.io.read_depth`).
    color : str or path-like, optional
        Colour image registered to a depth image, of the same size. Not for clouds.
    intrinsics : CameraIntrinsics, str, path-like or None
        A depth image's camera: a preset name (``"kinect_v1"``, ``"uw"``), a JSON file, or
        intrinsics; None = ``kinect_v1``. For a cloud, recorded on the frame when given.
    depth_encoding : str, default "mm"
        How a depth image stores metres, one of :data:`~rgbd_rbf.io.DEPTH_ENCODINGS`.

    Returns
    -------
    Frame
        A cloud frame (``xyz``) or a depth frame (``depth`` + ``intrinsics``).

    Raises
    ------
    InputError
        Colour given for a cloud; an unorganized cloud (one object, not a frame); colour and
        depth of different sizes; an unknown depth encoding. A frame without a single valid
        reading is not an error: it is read, and has no objects.
    FileFormatError
        A file cannot be decoded.
    FileNotFoundError
        A file is missing, or ``intrinsics`` is neither a preset nor a file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from PIL import Image
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> Image.fromarray(np.full((480, 640), 1500, np.uint16)).save(d / "depth.png")
    >>> frame = read_frame(d / "depth.png", intrinsics="uw")
    >>> frame.shape, frame.intrinsics.fx, float(frame.depth[0, 0])
    ((480, 640), 570.3, 1.5)
    >>> read_frame("tests/data/pcd/milk_color.pcd", color=d / "c.png")
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: tests/data/pcd/milk_color.pcd: a cloud ...
    """
    p = Path(path)
    if p.suffix.lower() in CLOUD_SUFFIXES:
        return _cloud_frame(p, color, intrinsics)
    cam = resolve_intrinsics(intrinsics)
    return read_rgbd(p, color, intrinsics=cam, depth_encoding=depth_encoding)


def _cloud_frame(
    path: Path,
    color: str | os.PathLike[str] | None,
    intrinsics: CameraIntrinsics | str | os.PathLike[str] | None,
) -> Frame:
    """Read the cloud frame of a PCD/PLY file (intrinsics recorded only when given)."""
    if color is not None:
        raise InputError(
            f"{path}: a cloud frame carries its own colour; color= is for depth images"
        )
    # a frame without a single reading (a sensor's first frames, a covered lens) is still a
    # frame: it has no objects; an unorganized cloud is refused by `Frame.from_cloud`
    reader = read_ply if path.suffix.lower() == ".ply" else read_pcd
    cloud = reader(path, require_points=False)
    cam = None if intrinsics is None else resolve_intrinsics(intrinsics)
    try:
        return Frame.from_cloud(cloud, cam)
    except InputError as err:  # an unorganized cloud: name the file (a folder of frames)
        raise InputError(f"{path}: {err}") from err
