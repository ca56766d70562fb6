"""RGB-D frames from ROS 1 bags, ROS 2 bags (sqlite3, MCAP) and RealSense ``.bag`` recordings.

Read with `rosbags <https://gitlab.com/ternaris/rosbags>`_ (pure Python, no ROS install): the
optional extra ``rgbd-rbf[bags]``. A recording holds ``sensor_msgs/Image`` messages for depth
(``16UC1`` / ``mono16`` millimetres, or ``32FC1`` metres) and colour (``rgb8``, ``bgr8``,
``rgba8``, ``bgra8``), and ``sensor_msgs/CameraInfo`` for the depth camera's intrinsics.
:func:`read_bag_frames` pairs each depth image with the colour image nearest in time (header
stamps, within a tolerance) and yields :class:`~rgbd_rbf.io.RGBDFrame` objects: depth float32
metres with NaN where the sensor gave nothing, colour uint8 RGB registered to the depth.

Topics are found automatically when the recording has one depth stream, one colour stream and
one camera-info stream that belongs with the depth (the one sharing the longest prefix with the
depth topic, as RealSense's ``/device_0/sensor_0/Depth_0/info/camera_info`` does for
``/device_0/sensor_0/Depth_0/image/data``); otherwise pass them by name, and the error lists the
candidates. RealSense recordings also store the depth scale as the option topic
``.../option/Depth Units/value`` (metres per unit); it is used for 16-bit depth when present.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from ..errors import FileFormatError, InputError
from ._types import RGBDFrame
from .intrinsics import CameraIntrinsics

__all__ = [
    "BagTopics",
    "bag_topics",
    "image_to_array",
    "intrinsics_from_camera_info",
    "read_bag_frames",
]

IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
FLOAT32 = "std_msgs/msg/Float32"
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
_DEPTH_UNITS_SUFFIX = "Depth Units/value"  # RealSense option topic, metres per 16-bit unit


@dataclass(frozen=True)
class BagTopics:
    """The topics a recording's frames are read from.

    Attributes
    ----------
    depth : str
        ``sensor_msgs/Image`` depth topic.
    color : str or None
        ``sensor_msgs/Image`` colour topic (None: depth only).
    info : str or None
        ``sensor_msgs/CameraInfo`` of the depth camera (None: intrinsics passed by hand).
    depth_units : str or None
        RealSense ``Depth Units`` option topic, if the recording has one.

    Examples
    --------
    >>> BagTopics("/camera/depth/image_raw", None, None).color is None
    True
    """

    depth: str
    color: str | None
    info: str | None
    depth_units: str | None = None


def _rosbags() -> Any:
    try:
        import rosbags.highlevel
        import rosbags.typesys
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError(
            "reading ROS bags needs the optional extra 'bags': pip install 'rgbd-rbf[bags]'"
        ) from err
    return rosbags


def _bag_paths(path: Path) -> list[Path]:
    """Return what ``AnyReader`` opens: a ROS 1 ``.bag`` file or a ROS 2 bag folder."""
    if (
        path.is_file()
        and path.suffix in (".mcap", ".db3")
        and (path.parent / "metadata.yaml").is_file()
    ):
        path = path.parent  # a ROS 2 storage file: open its bag folder
    if path.is_file() and path.suffix == ".bag":
        return [path]
    if path.is_dir() and (path / "metadata.yaml").is_file():
        return [path]
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    raise FileFormatError(
        path,
        "expected a ROS 1 bag (a '.bag' file, RealSense recordings too) or a ROS 2 bag "
        "(a folder with metadata.yaml and .db3/.mcap storage)",
    )


class _Bag:
    """An open recording: its topics by message type, and first/all messages of a topic."""

    def __init__(self, path: Path) -> None:
        rb = _rosbags()
        self.path = path
        paths = _bag_paths(path)
        store = (
            rb.typesys.Stores.ROS1_NOETIC
            if paths[0].suffix == ".bag"
            else rb.typesys.Stores.ROS2_HUMBLE
        )
        self.errors = (rb.highlevel.AnyReaderError, *_reader_errors())
        try:
            self.reader = rb.highlevel.AnyReader(
                paths, default_typestore=rb.typesys.get_typestore(store)
            )
            self.reader.open()
        except self.errors as err:
            raise FileFormatError(path, f"cannot be read as a ROS bag: {err}") from err

    def close(self) -> None:
        self.reader.close()

    def topics_of(self, msgtype: str) -> list[str]:
        return sorted(t for t, info in self.reader.topics.items() if info.msgtype == msgtype)

    def messages(self, topics: list[str]) -> Iterator[tuple[str, int, Any]]:
        """Yield ``(topic, bag time ns, message)`` of ``topics`` in bag-time order."""
        conns = [c for c in self.reader.connections if c.topic in topics]
        try:
            for conn, t_ns, raw in self.reader.messages(connections=conns):
                yield conn.topic, int(t_ns), self.reader.deserialize(raw, conn.msgtype)
        except self.errors as err:
            raise FileFormatError(self.path, f"damaged message: {err}") from err

    def first(self, topic: str) -> Any:
        for _, _, msg in self.messages([topic]):
            return msg
        raise FileFormatError(self.path, f"topic {topic!r} holds no message")


def _reader_errors() -> tuple[type[BaseException], ...]:
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error

    return (Reader1Error, Reader2Error, KeyError, ValueError)


# ------------------------------------------------------------------------------ topic choice


def _choose(kind: str, given: str | None, candidates: list[str], option: str, path: Path) -> str:
    """Return the given topic (checked) or the only candidate; else raise listing them."""
    if given is not None:
        if given not in candidates:
            raise InputError(
                f"{path}: {option}={given!r} is not a {kind} topic of this bag; "
                f"{kind} topics: {candidates or 'none'}"
            )
        return given
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise InputError(f"{path}: the bag has no {kind} topic")
    raise InputError(
        f"{path}: several {kind} topics, pass one with {option}=: {', '.join(candidates)}"
    )


def _image_kinds(bag: _Bag) -> tuple[list[str], list[str]]:
    """Image topics split by the encoding of their first message: (depth, colour)."""
    depth, color = [], []
    for topic in bag.topics_of(IMAGE):
        encoding = bag.first(topic).encoding
        if encoding in DEPTH_ENCODINGS:
            depth.append(topic)
        elif encoding in COLOR_ENCODINGS:
            color.append(topic)
    return depth, color


def _common_prefix(a: str, b: str) -> int:
    """Count the leading topic-name components ``a`` and ``b`` share."""
    n = 0
    for x, y in zip(a.split("/"), b.split("/"), strict=False):
        if x != y:
            break
        n += 1
    return n


def _info_for(depth: str, infos: list[str], path: Path) -> str:
    """Return the camera-info topic sharing the longest prefix with the depth topic."""
    if not infos:
        raise InputError(
            f"{path}: the bag has no sensor_msgs/CameraInfo topic; pass intrinsics= (a "
            "CameraIntrinsics) or info_topic="
        )
    best = max(_common_prefix(depth, t) for t in infos)
    chosen = [t for t in infos if _common_prefix(depth, t) == best]
    return _choose("camera-info", None, chosen, "info_topic", path)


def _depth_units_topic(bag: _Bag, depth: str) -> str | None:
    units = [t for t in bag.topics_of(FLOAT32) if t.endswith(_DEPTH_UNITS_SUFFIX)]
    if not units:
        return None
    best = max(_common_prefix(depth, t) for t in units)
    return next(t for t in units if _common_prefix(depth, t) == best)


def _topics(
    bag: _Bag,
    depth_topic: str | None,
    color_topic: str | Literal[False] | None,
    info_topic: str | Literal[False] | None,
) -> BagTopics:
    depths, colors = _image_kinds(bag)
    if depth_topic is not None and depth_topic in colors:
        depths = [*depths, depth_topic]  # let the decoder name the wrong encoding
    depth = _choose("depth image", depth_topic, depths, "depth_topic", bag.path)
    color = None
    if color_topic is not False:
        color = _choose("colour image", color_topic, colors, "color_topic", bag.path)
    infos = bag.topics_of(CAMERA_INFO)
    info = None
    if info_topic is not False:
        info = (
            _choose("camera-info", info_topic, infos, "info_topic", bag.path)
            if info_topic is not None
            else _info_for(depth, infos, bag.path)
        )
    return BagTopics(depth, color, info, _depth_units_topic(bag, depth))


def bag_topics(
    path: str | os.PathLike[str],
    *,
    depth_topic: str | None = None,
    color_topic: str | Literal[False] | None = None,
    info_topic: str | Literal[False] | None = None,
) -> BagTopics:
    """Find (or check) the depth, colour and camera-info topics of a recording.

    Parameters
    ----------
    path : str or path-like
        ROS 1 ``.bag`` file (RealSense recordings too) or ROS 2 bag folder.
    depth_topic, color_topic, info_topic : str, False or None
        A topic name, None to find it, or False (colour, info) for none.

    Returns
    -------
    BagTopics

    Raises
    ------
    InputError
        A topic is missing, ambiguous (the message lists the candidates) or not of its kind.
    FileFormatError
        The file is not a readable bag.

    Examples
    --------
    >>> bag_topics("missing.bag")
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """
    bag = _Bag(Path(path))
    try:
        return _topics(bag, depth_topic, color_topic, info_topic)
    finally:
        bag.close()


# ------------------------------------------------------------------------------- decoding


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
    return pixels.astype(dtype.newbyteorder("="), copy=True)


def _depth_metres(msg: Any, units_per_metre: float) -> np.ndarray:
    """Depth ``(H, W)`` float32 metres, NaN where the sensor gave nothing."""
    raw = image_to_array(msg)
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


def _color_rgb(msg: Any) -> np.ndarray:
    """Colour ``(H, W, 3)`` uint8 RGB."""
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
    k = np.asarray(getattr(msg, "k", None) if hasattr(msg, "k") else msg.K, dtype=np.float64)
    width, height = int(msg.width), int(msg.height)
    return CameraIntrinsics(
        float(k[0]), float(k[4]), float(k[2]), float(k[5]), width or None, height or None
    )


def _units_per_metre(bag: _Bag, topic: str | None) -> float:
    """1000 for millimetres; RealSense's ``Depth Units`` (metres per unit) inverted."""
    if topic is None:
        return 1000.0
    metres_per_unit = float(bag.first(topic).data)
    inverse = 1.0 / metres_per_unit
    # float32 0.001 inverts to 999.99995: snap to the integer it stands for
    return float(round(inverse)) if abs(inverse - round(inverse)) < 1e-3 else inverse


# -------------------------------------------------------------------------------- pairing


def _stamp_ns(msg: Any, bag_ns: int) -> int:
    stamp = msg.header.stamp
    ns = int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
    return ns if ns > 0 else bag_ns  # some recorders leave header stamps at zero


class _Pairer:
    """Pairs each depth message with the nearest colour message within ``tolerance`` ns.

    Messages arrive in bag-time order; a depth image is decided once a colour image later than
    its stamp + tolerance has arrived (or at the end), so only a few messages are buffered.
    """

    def __init__(self, tolerance_ns: int) -> None:
        self.tol = tolerance_ns
        self.depths: deque[tuple[int, Any]] = deque()
        self.colors: deque[tuple[int, Any]] = deque()

    def ready(self, final: bool) -> Iterator[tuple[int, Any, Any]]:
        while self.depths:
            stamp, depth = self.depths[0]
            if not final and (not self.colors or self.colors[-1][0] <= stamp + self.tol):
                return  # a nearer colour image may still come
            self.depths.popleft()
            while self.colors and self.colors[0][0] < stamp - self.tol:
                self.colors.popleft()  # too old for this depth image and every later one
            near = [(abs(t - stamp), c) for t, c in self.colors if abs(t - stamp) <= self.tol]
            if near:
                yield stamp, depth, min(near, key=lambda pair: pair[0])[1]


def _check_tolerance(tolerance: float) -> int:
    if not np.isfinite(tolerance) or tolerance < 0:
        raise InputError(f"tolerance must be a time ≥ 0 in seconds; got {tolerance!r}")
    return round(tolerance * 1e9)


def read_bag_frames(
    path: str | os.PathLike[str],
    *,
    depth_topic: str | None = None,
    color_topic: str | Literal[False] | None = None,
    info_topic: str | Literal[False] | None = None,
    tolerance: float = 0.02,
    intrinsics: CameraIntrinsics | None = None,
) -> Iterator[tuple[float, RGBDFrame]]:
    """Yield ``(timestamp, RGBDFrame)`` for every depth image of a recording, in time order.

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
    frame : RGBDFrame
        ``depth (H, W)`` float32 metres (NaN = none), ``color (H, W, 3)`` uint8 RGB or None.

    Raises
    ------
    InputError
        Missing or ambiguous topics (candidates listed), unsupported encodings, colour and
        depth of different sizes (not registered: pass the aligned depth topic or
        ``color_topic=False``), a negative tolerance.
    FileFormatError
        The file is not a readable bag, or a message is damaged.

    Examples
    --------
    >>> next(read_bag_frames("missing.bag"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """
    tol_ns = _check_tolerance(tolerance)
    bag = _Bag(Path(path))
    try:
        yield from _frames(bag, depth_topic, color_topic, info_topic, tol_ns, intrinsics)
    finally:
        bag.close()


def _frames(
    bag: _Bag,
    depth_topic: str | None,
    color_topic: str | Literal[False] | None,
    info_topic: str | Literal[False] | None,
    tol_ns: int,
    intrinsics: CameraIntrinsics | None,
) -> Iterator[tuple[float, RGBDFrame]]:
    if intrinsics is not None and info_topic is None:
        info_topic = False
    topics = _topics(bag, depth_topic, color_topic, info_topic)
    if intrinsics is None:
        if topics.info is None:
            raise InputError(f"{bag.path}: info_topic=False needs intrinsics=")
        intrinsics = intrinsics_from_camera_info(bag.first(topics.info))
    scale = _units_per_metre(bag, topics.depth_units)
    for stamp, depth_msg, color_msg in _paired(bag, topics, tol_ns):
        color = None if color_msg is None else _color_rgb(color_msg)
        frame = _frame(bag.path, _depth_metres(depth_msg, scale), color, intrinsics, topics)
        yield stamp / 1e9, frame


def _paired(bag: _Bag, topics: BagTopics, tol_ns: int) -> Iterator[tuple[int, Any, Any]]:
    wanted = [topics.depth] if topics.color is None else [topics.depth, topics.color]
    pairer = _Pairer(tol_ns)
    for topic, bag_ns, msg in bag.messages(wanted):
        stamped = (_stamp_ns(msg, bag_ns), msg)
        if topics.color is None:
            yield stamped[0], msg, None
            continue
        (pairer.depths if topic == topics.depth else pairer.colors).append(stamped)
        yield from pairer.ready(final=False)
    yield from pairer.ready(final=True)


def _frame(
    path: Path,
    depth: np.ndarray,
    color: np.ndarray | None,
    intrinsics: CameraIntrinsics,
    topics: BagTopics,
) -> RGBDFrame:
    if color is not None and color.shape[:2] != depth.shape:
        raise InputError(
            f"{path}: colour {topics.color} is {color.shape[:2]} (H, W) but depth "
            f"{topics.depth} is {depth.shape}: they are not registered; pass the depth topic "
            "aligned to colour (e.g. .../aligned_depth_to_color/image_raw) or color_topic=False"
        )
    return RGBDFrame(depth, color, intrinsics)
