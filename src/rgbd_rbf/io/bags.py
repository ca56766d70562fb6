"""RGB-D frames from ROS 1 bags, ROS 2 bags (sqlite3, MCAP) and RealSense ``.bag`` recordings.

Read with `rosbags <https://gitlab.com/ternaris/rosbags>`_ (pure Python, no ROS install): the
optional extra ``rgbd-rbf[bags]``. A recording holds ``sensor_msgs/Image`` messages for depth
(``16UC1`` / ``mono16`` millimetres, or ``32FC1`` metres) and colour (``rgb8``, ``bgr8``,
``rgba8``, ``bgra8``), and ``sensor_msgs/CameraInfo`` for the depth camera's intrinsics.
:func:`read_bag_frames` pairs each depth image with the colour image nearest in time (header
stamps, within a tolerance) and yields depth :class:`~rgbd_rbf.io.Frame` objects: depth float32
metres with NaN where the sensor gave nothing, colour uint8 RGB registered to the depth.

Topics are found automatically when the recording has one depth stream, one colour stream and
one camera-info stream that belongs with the depth (the one sharing the longest prefix with the
depth topic, as RealSense's ``/device_0/sensor_0/Depth_0/info/camera_info`` does for
``/device_0/sensor_0/Depth_0/image/data``); otherwise pass them by name, and the error lists the
candidates. RealSense recordings also store the depth scale as the option topic
``.../option/Depth Units/value`` (metres per unit); it is used for 16-bit depth when present.
A ``CameraInfo`` that changes during the recording is followed: each frame is read with the
one in force at its stamp (see `rgbd_rbf.io._caminfo`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .._runtime.limits import check_range
from ..errors import FileFormatError, InputError
from ._bagfile import Bag, BagTopics, bag_topics, find_topics, image_kinds
from ._caminfo import CameraInfos, Cameras, one_late
from ._cloud2 import POINT_CLOUD2, cloud_from_pointcloud2
from ._compressed import COMPRESSED_IMAGE, compressed_color, compressed_depth
from ._pairing import Pairer, no_depth_images
from ._rosmsg import (
    CAMERA_INFO,
    color_rgb,
    depth_metres,
    image_to_array,
    intrinsics_from_camera_info,
)
from ._types import Frame, as_frame
from .intrinsics import CameraIntrinsics

__all__ = [
    "BagTopics",
    "bag_topics",
    "image_to_array",
    "intrinsics_from_camera_info",
    "read_bag_frames",
    "read_bag_stamped",
]


def _units_per_metre(bag: Bag, topic: str | None) -> float:
    """1000 for millimetres; RealSense's ``Depth Units`` (metres per unit) inverted."""
    if topic is None:
        return 1000.0
    text = bag.first(topic).data  # Float32, or a String from librealsense ≥ 2.57
    try:
        metres_per_unit = float(text)
    except ValueError as err:
        raise FileFormatError(bag.path, f"{topic}: depth units {text!r} are not a number") from err
    if not np.isfinite(metres_per_unit) or metres_per_unit <= 0:
        raise FileFormatError(bag.path, f"{topic}: depth units {text!r} are not > 0")
    inverse = 1.0 / metres_per_unit
    # float32 0.001 inverts to 999.99995: snap to the integer it stands for
    return float(round(inverse)) if abs(inverse - round(inverse)) < 1e-3 else inverse


# -------------------------------------------------------------------------------- pairing


def _stamp_ns(msg: Any, bag_ns: int) -> int:
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns > 0 else bag_ns  # some recorders leave header stamps at zero


def _check_tolerance(tolerance: float) -> int:
    if not np.isfinite(tolerance) or tolerance < 0:
        raise InputError(f"tolerance must be a time ≥ 0 in seconds; got {tolerance!r}")
    return round(check_range("tolerance", tolerance) * 1e9)


def read_bag_frames(
    path: str | os.PathLike[str],
    *,
    depth_topic: str | None = None,
    color_topic: str | Literal[False] | None = None,
    info_topic: str | Literal[False] | None = None,
    tolerance: float = 0.02,
    intrinsics: CameraIntrinsics | None = None,
) -> Iterator[tuple[float, Frame]]:
    """Yield ``(timestamp, Frame)`` for every depth image of a recording, in time order.

    Parameters
    ----------
    path : str or path-like
        ROS 1 ``.bag`` file (RealSense ``.bag`` recordings too), or a ROS 2 bag folder
        (sqlite3 or MCAP storage; its ``.db3``/``.mcap`` file is accepted too).
    depth_topic, color_topic, info_topic : str, False or None
        Topic names; None finds them (see the module notes); ``color_topic=False`` reads
        depth only, ``info_topic=False`` needs ``intrinsics``.
    tolerance : float, default 0.02
        Largest difference in seconds between the header stamps of a depth image and its
        colour image. A depth image with no colour image that close is skipped.
    intrinsics : CameraIntrinsics, optional
        Used instead of the recording's ``CameraInfo``.

    Yields
    ------
    timestamp : float
        Header stamp of the depth image, seconds (bag time when the stamp is zero).
    frame : Frame
        ``depth (H, W)`` float32 metres (NaN = none), ``color (H, W, 3)`` uint8 RGB or None.

    Raises
    ------
    InputError
        Missing or ambiguous topics (candidates listed), unsupported encodings, colour and
        depth of different sizes (not registered: pass the aligned depth topic or
        ``color_topic=False``), a negative tolerance; an image whose data, ``step`` or size
        disagree (the topic and stamp named); a depth image of another size than its
        ``CameraInfo`` says; a recording that gives no frame at all: no depth image, or no
        depth image with a colour image within ``tolerance`` (raised once the recording is
        read; the message gives the counts and how far apart the nearest were).
    FileFormatError
        The file is not a readable bag, or a message is damaged.

    Examples
    --------
    >>> next(read_bag_frames("missing.bag"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """
    for stamp_ns, _, frame in read_bag_stamped(
        path, depth_topic=depth_topic, color_topic=color_topic, info_topic=info_topic,
        tolerance=tolerance, intrinsics=intrinsics,
    ):  # fmt: skip
        yield stamp_ns / 1e9, frame


def read_bag_stamped(
    path: str | os.PathLike[str],
    *,
    depth_topic: str | None = None,
    color_topic: str | Literal[False] | None = None,
    info_topic: str | Literal[False] | None = None,
    tolerance: float = 0.02,
    intrinsics: CameraIntrinsics | None = None,
    cloud_topic: str | None = None,
) -> Iterator[tuple[int, str, Frame]]:
    """`read_bag_frames` with each depth image's exact header: ``(stamp_ns, frame_id, frame)``.

    What a node answering the recording needs to stamp its own messages like the input (and
    to look the camera's pose up in ``/tf``): the stamp in integer nanoseconds (bag time when
    the header stamp is zero) and the depth image's ``header.frame_id``.

    A recording of organized ``sensor_msgs/PointCloud2`` clouds (``cloud_topic``, or its only
    cloud topic when it has no depth image) gives one cloud frame per message instead.

    Examples
    --------
    >>> next(read_bag_stamped("missing.bag"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """
    tol_ns = _check_tolerance(tolerance)
    bag = Bag(Path(path))
    try:
        clouds = _cloud_topic(bag, cloud_topic, depth_topic)
        if clouds is not None:
            yield from _cloud_frames(bag, clouds)
        else:
            yield from _frames(bag, depth_topic, color_topic, info_topic, tol_ns, intrinsics)
    finally:
        bag.close()


def _cloud_topic(bag: Bag, cloud_topic: str | None, depth_topic: str | None) -> str | None:
    clouds = bag.topics_of(POINT_CLOUD2)
    if cloud_topic is not None:
        if cloud_topic not in clouds:
            raise InputError(
                f"{bag.path}: cloud_topic={cloud_topic!r} is not a PointCloud2 topic of this "
                f"bag; PointCloud2 topics: {clouds or 'none'}"
            )
        return cloud_topic
    if depth_topic is None and len(clouds) == 1 and not image_kinds(bag)[0]:
        return clouds[0]
    return None


def _cloud_frames(bag: Bag, topic: str) -> Iterator[tuple[int, str, Frame]]:
    for _, bag_ns, msg in bag.messages([topic]):
        cloud = cloud_from_pointcloud2(msg, f"{bag.path}: {topic}")
        yield _stamp_ns(msg, bag_ns), str(msg.header.frame_id), as_frame(cloud)


def _frames(
    bag: Bag,
    depth_topic: str | None,
    color_topic: str | Literal[False] | None,
    info_topic: str | Literal[False] | None,
    tol_ns: int,
    intrinsics: CameraIntrinsics | None,
) -> Iterator[tuple[int, str, Frame]]:
    if intrinsics is not None and info_topic is None:
        info_topic = False
    topics = find_topics(bag, depth_topic, color_topic, info_topic)
    if intrinsics is None and topics.info is None:
        raise InputError(f"{bag.path}: info_topic=False needs intrinsics=")
    scale = _units_per_metre(bag, topics.depth_units)
    # every CameraInfo topic is followed: the depth's and (aligning) the colour camera's
    infos = None if intrinsics is not None else CameraInfos(bag, bag.topics_of(CAMERA_INFO))
    cameras = Cameras(bag, topics, infos, intrinsics)
    for stamp, depth_msg, color_msg in one_late(_paired(bag, topics, tol_ns, infos)):
        with _about_message(bag.path, topics.depth, stamp):
            depth = _depth(depth_msg, scale)
        camera, undistort = cameras.depth_camera(stamp, depth.shape)
        if undistort is not None:
            depth = undistort.apply(depth, np.nan, f"{bag.path}: depth {topics.depth}")
        color = None
        if color_msg is not None:
            with _about_message(bag.path, topics.color, stamp):
                color = _color(color_msg)
            align = cameras.aligner(stamp, depth_msg, color_msg, color.shape)
            if align is not None:  # the colour camera's own map, then its extrinsics
                color = align(depth, color)
            elif undistort is not None:  # registered: on the depth's (raw) pixels
                color = undistort.apply(color, 0, f"{bag.path}: colour {topics.color}")
        frame = _frame(bag.path, depth, color, camera, topics, stamp)
        yield stamp, str(depth_msg.header.frame_id), frame


@contextmanager
def _about_message(path: Path, topic: str | None, stamp_ns: int) -> Iterator[None]:
    """Name the recording, the topic and the stamp in a damaged image's error."""
    try:
        yield
    except InputError as err:
        raise InputError(f"{path}: {topic} at t={stamp_ns / 1e9:.6f} s: {err}") from err


def _depth(msg: Any, units_per_metre: float) -> np.ndarray:
    if getattr(msg, "__msgtype__", "") == COMPRESSED_IMAGE:
        return compressed_depth(msg, units_per_metre)
    return depth_metres(msg, units_per_metre)


def _color(msg: Any) -> np.ndarray:
    if getattr(msg, "__msgtype__", "") == COMPRESSED_IMAGE:
        return compressed_color(msg)
    return color_rgb(msg)


def _paired(
    bag: Bag, topics: BagTopics, tol_ns: int, infos: CameraInfos | None
) -> Iterator[tuple[int, Any, Any]]:
    wanted = [topics.depth] if topics.color is None else [topics.depth, topics.color]
    followed = set(infos.topics) if infos is not None else set()
    pairer = Pairer(tol_ns)
    for topic, bag_ns, msg in bag.messages(wanted + sorted(followed)):
        stamp = _stamp_ns(msg, bag_ns)
        if topic in followed:
            assert infos is not None
            infos.add(topic, stamp, msg)
        elif topics.color is None:
            pairer.n_depth += 1
            yield stamp, msg, None
        else:
            (pairer.add_depth if topic == topics.depth else pairer.add_color)(stamp, msg)
            yield from pairer.ready(final=False)
    yield from pairer.ready(final=True)
    # a recording that gives no frame at all says why, rather than ending as if empty
    if topics.color is None:
        if not pairer.n_depth:
            raise no_depth_images(bag.path, topics.depth)
        return
    error = pairer.unpaired(bag.path, topics.depth, topics.color)
    if error is not None:
        raise error


def _frame(
    path: Path,
    depth: np.ndarray,
    color: np.ndarray | None,
    intrinsics: CameraIntrinsics,
    topics: BagTopics,
    stamp_ns: int,
) -> Frame:
    _check_camera_size(path, depth.shape, intrinsics, topics, stamp_ns)
    if color is not None and color.shape[:2] != depth.shape:
        raise InputError(
            f"{path}: colour {topics.color} is {color.shape[:2]} (H, W) but depth "
            f"{topics.depth} is {depth.shape}: they are not registered; pass the depth topic "
            "aligned to colour (e.g. .../aligned_depth_to_color/image_raw) or color_topic=False"
        )
    return Frame(depth, color, intrinsics)


def _check_camera_size(
    path: Path,
    shape: tuple[int, ...],
    camera: CameraIntrinsics,
    topics: BagTopics,
    stamp_ns: int,
) -> None:
    """Refuse a depth image whose size is not its camera's (a resize without its CameraInfo)."""
    size = (camera.height, camera.width)
    if None in size or size == shape[:2]:
        return
    source = f"the CameraInfo in force on {topics.info}" if topics.info else "intrinsics="
    raise InputError(
        f"{path}: at t={stamp_ns / 1e9:.6f} s the depth image on {topics.depth} is "
        f"{shape[1]} × {shape[0]} (W × H) but {source} describes {camera.width} × "
        f"{camera.height}: the image size and its camera changed apart"
    )
