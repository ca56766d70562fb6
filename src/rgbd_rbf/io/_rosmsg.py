"""``sensor_msgs`` messages as rosbags deserializes them → numpy arrays and intrinsics.

Depth images ``16UC1`` / ``mono16`` (integer units, millimetres unless the recording says
otherwise) and ``32FC1`` (metres); colour ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``;
``CameraInfo`` of ROS 1 (``K``) and ROS 2 (``k``). Used by :mod:`rgbd_rbf.io.bags`.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..errors import InputError
from .intrinsics import CameraIntrinsics

__all__ = [
    "CAMERA_INFO",
    "COLOR_ENCODINGS",
    "DEPTH_ENCODINGS",
    "FLOAT32",
    "IMAGE",
    "STRING",
    "camera_field",
    "camera_from_info",
    "color_rgb",
    "depth_metres",
    "image_to_array",
    "intrinsics_from_camera_info",
]

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
FLOAT32 = "std_msgs/msg/Float32"
STRING = "std_msgs/msg/String"  # librealsense ≥ 2.57 writes its options as text
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
COLOR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8")
# encoding -> (numpy dtype, channels)
_LAYOUTS = {
    "16UC1": ("u2", 1),
    "mono16": ("u2", 1),
    "32FC1": ("f4", 1),
    "rgb8": ("u1", 3),
    "bgr8": ("u1", 3),
    "rgba8": ("u1", 4),
    "bgra8": ("u1", 4),
}


def image_to_array(msg: Any) -> np.ndarray:
    """Return the pixels of a ``sensor_msgs/Image`` as a native-endian numpy array.

    Parameters
    ----------
    msg : sensor_msgs/Image
        Any object with ``height``, ``width``, ``encoding``, ``is_bigendian``, ``step`` and
        ``data`` (bytes or uint8 array), as rosbags deserializes it.

    Returns
    -------
    (H, W) uint16 / float32, or (H, W, C) uint8
        Raw values: millimetres (``16UC1``), metres (``32FC1``), colour channels as stored.

    Raises
    ------
    InputError
        Unsupported encoding, or ``data`` shorter than ``height × step``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> msg = SimpleNamespace(height=1, width=2, encoding="16UC1", is_bigendian=0, step=4,
    ...                       data=np.array([232, 3, 0, 0], np.uint8))
    >>> image_to_array(msg).tolist()
    [[1000, 0]]
    """
    if msg.encoding not in _LAYOUTS:
        raise InputError(
            f"image encoding {msg.encoding!r} is not supported; expected one of {list(_LAYOUTS)}"
        )
    code, channels = _LAYOUTS[msg.encoding]
    dtype = np.dtype(code).newbyteorder(">" if msg.is_bigendian else "<")
    h, w, step = int(msg.height), int(msg.width), int(msg.step)
    row_bytes = w * channels * dtype.itemsize
    data = np.frombuffer(msg.data, dtype=np.uint8)
    if step < row_bytes or data.size < h * step:
        raise InputError(
            f"{msg.encoding} image of {h}×{w} needs {h} rows of ≥ {row_bytes} bytes; got step "
            f"{step} and {data.size} bytes"
        )
    rows = np.ascontiguousarray(data[: h * step].reshape(h, step)[:, :row_bytes])
    pixels = rows.view(dtype).reshape((h, w) if channels == 1 else (h, w, channels))
    native: np.ndarray = pixels.astype(dtype.newbyteorder("="), copy=True)
    return native


def depth_metres(msg: Any, units_per_metre: float) -> np.ndarray:
    """Depth ``(H, W)`` float32 metres, NaN where the sensor gave nothing.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> msg = SimpleNamespace(height=1, width=2, encoding="16UC1", is_bigendian=0, step=4,
    ...                       data=np.array([220, 5, 0, 0], np.uint8))
    >>> depth_metres(msg, 1000.0).tolist()
    [[1.5, nan]]
    """
    raw = image_to_array(msg)
    depth: np.ndarray
    if msg.encoding == "32FC1":
        depth = raw.astype(np.float32, copy=False)
        depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
        return depth
    if raw.dtype != np.uint16:
        raise InputError(f"depth topic has encoding {msg.encoding!r}; expected {DEPTH_ENCODINGS}")
    # division as in io.images: 1500 / 1000 is exactly 1.5 in float32
    depth = raw.astype(np.float32) / np.float32(units_per_metre)
    depth[raw == 0] = np.nan
    return depth


def color_rgb(msg: Any) -> np.ndarray:
    """Colour ``(H, W, 3)`` uint8 RGB.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> msg = SimpleNamespace(height=1, width=1, encoding="bgr8", is_bigendian=0, step=3,
    ...                       data=np.array([255, 0, 10], np.uint8))
    >>> color_rgb(msg).tolist()
    [[[10, 0, 255]]]
    """
    if msg.encoding not in COLOR_ENCODINGS:
        raise InputError(f"colour topic has encoding {msg.encoding!r}; expected {COLOR_ENCODINGS}")
    pixels = image_to_array(msg)[..., :3]
    return np.ascontiguousarray(pixels[..., ::-1] if msg.encoding.startswith("bgr") else pixels)


def intrinsics_from_camera_info(msg: Any) -> CameraIntrinsics:
    """`CameraIntrinsics` of a ``sensor_msgs/CameraInfo`` (ROS 1 ``K`` or ROS 2 ``k``).

    ROS gives the principal point in 0-based pixel coordinates, like `CameraIntrinsics`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> info = SimpleNamespace(k=[570.3, 0, 319, 0, 570.3, 239, 0, 0, 1], width=640, height=480)
    >>> intrinsics_from_camera_info(info)
    CameraIntrinsics(fx=570.3, fy=570.3, cx=319.0, cy=239.0, width=640, height=480)
    """
    k = getattr(msg, "k", None)  # ROS 2 spells the matrix ``k``, ROS 1 ``K``
    k = np.asarray(msg.K if k is None else k, dtype=np.float64)
    width, height = int(msg.width), int(msg.height)
    return CameraIntrinsics(
        float(k[0]), float(k[4]), float(k[2]), float(k[5]), width or None, height or None
    )


def camera_field(msg: Any, name: str) -> np.ndarray:
    """Return a ``CameraInfo`` array (``"D"``, ``"K"``, ``"R"``, ``"P"``), float64, ROS 1 or 2.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> camera_field(SimpleNamespace(d=[0.1, 0.0]), "D").tolist()
    [0.1, 0.0]
    """
    value = getattr(msg, name.lower(), None)  # ROS 2 spells d, k, r, p; ROS 1 D, K, R, P
    return np.asarray(getattr(msg, name) if value is None else value, dtype=np.float64).ravel()


def camera_from_info(msg: Any, info_topic: str, image_topic: str, path: Any) -> CameraIntrinsics:
    """`CameraIntrinsics` of an image, from its ``CameraInfo``'s ``K``, ``D`` and ``P``.

    A rectified image (``rect`` in its topic: ``image_rect``, ``image_rect_raw``) is described
    by ``P`` (its ``fx, fy, cx, cy``), whatever ``D`` says of the raw image. Any other image
    must have zero distortion here: a distorted image taken as a pinhole one bends every
    back-projected surface (the bag readers undistort it first, with
    `rgbd_rbf.io._undistort.rectification`).

    Raises
    ------
    InputError
        Non-zero ``D`` for an image that is not rectified.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> info = SimpleNamespace(k=[570.3, 0, 319, 0, 570.3, 239, 0, 0, 1], d=[0.1, 0, 0, 0, 0],
    ...                        p=[560.0, 0, 318, 0, 0, 560.0, 238, 0, 0, 0, 1, 0],
    ...                        distortion_model="plumb_bob", width=640, height=480)
    >>> camera_from_info(info, "/cam/camera_info", "/cam/image_rect", "x.bag").fx
    560.0
    """
    d, p = camera_field(msg, "D"), camera_field(msg, "P")
    rectified = "rect" in image_topic.lower()
    if rectified and p.size == 12 and p[0] > 0 and p[5] > 0:
        w, h = int(msg.width) or None, int(msg.height) or None
        with _about_info(path, info_topic):
            return CameraIntrinsics(float(p[0]), float(p[5]), float(p[2]), float(p[6]), w, h)
    if d.size and np.any(d != 0):
        raise InputError(
            f"{path}: {info_topic} gives {msg.distortion_model} distortion D={d.tolist()} for "
            f"{image_topic}, which is not rectified; rgbd-rbf reads undistorted images only: "
            "record the rectified topic (image_rect, or the driver's rectified/aligned depth) "
            "or pass intrinsics= for an image known to be undistorted"
        )
    with _about_info(path, info_topic):
        return intrinsics_from_camera_info(msg)


@contextmanager
def _about_info(path: Any, info_topic: str) -> Iterator[None]:
    """Name the recording and the topic in a bad camera's error (K = 0, f = 1e300 px)."""
    try:
        yield
    except InputError as err:
        raise InputError(f"{path}: {info_topic}: {err}") from err
