"""What the live node receives, as serialized messages → checked frames (no ROS needed).

The node subscribes to its inputs raw (CDR bytes, as rclpy hands them over with ``raw=True``)
and decodes them with rosbags and the same readers as the bag reader (`rgbd_rbf.io.bags`): a
message that reached the node decodes exactly as it would from a recording. Each problem is an
`InputError` naming the topic; the node logs it (throttled) and skips the message.

:class:`StampPairer` pairs colour and depth by header stamp with a bounded buffer, as
message_filters' approximate-time synchroniser would: each depth image with the colour image
nearest in time within ``slop`` seconds.
"""

from __future__ import annotations

import struct
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import CameraIntrinsics, Frame
from rgbd_rbf.io.ros_messages import (
    CAMERA_INFO,
    COMPRESSED_IMAGE,
    IMAGE,
    camera_field,
    color_rgb,
    compressed_color,
    compressed_depth,
    depth_metres,
    intrinsics_from_camera_info,
)
from rgbd_rbf.ros.typestore import detection_typestore

__all__ = [
    "CAMERA_INFO",
    "COMPRESSED_IMAGE",
    "IMAGE",
    "CameraInput",
    "StampPairer",
    "Stamped",
    "decode",
    "frame_of",
    "header_of",
    "stamp_ns",
]


@dataclass(frozen=True)
class Stamped:
    """One received image: header stamp (ns), frame id, type, undecoded bytes, arrival.

    ``received_ns`` is when DDS received it (wall clock, ns; 0 when unknown): while the node's
    worker holds the interpreter, a message can wait before its callback runs.
    """

    stamp_ns: int
    frame_id: str
    msgtype: str
    raw: bytes
    received_ns: int = 0


def stamp_ns(header: Any) -> int:
    """Nanoseconds since the epoch of a ``std_msgs/Header``."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def decode(raw: bytes, msgtype: str, topic: str) -> Any:
    r"""Deserialize CDR bytes of ``msgtype``, or raise `InputError` naming the topic.

    Examples
    --------
    >>> decode(b"\x00\x01\x00\x00\x01", "sensor_msgs/msg/CameraInfo", "depth/camera_info")
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: depth/camera_info: cannot decode the sensor_msgs/msg/...
    """
    store = detection_typestore()
    from rosbags.serde import SerdeError

    try:
        return store.deserialize_cdr(raw, msgtype)
    except SerdeError as err:  # rosbags wraps every decoding failure in it
        raise InputError(
            f"{topic}: cannot decode the {msgtype} message ({type(err).__name__})"
        ) from err


def header_of(raw: bytes) -> tuple[int, str] | None:
    r"""Return ``(stamp_ns, frame_id)`` of a message that starts with a ``std_msgs/Header``.

    Reads 16 bytes and the frame id instead of deserializing a whole image (twice per frame
    otherwise). None when the bytes do not hold a plausible header: decode them then.

    Examples
    --------
    >>> raw = b"\x00\x01\x00\x00" + (5).to_bytes(4, "little") + (7).to_bytes(4, "little")
    >>> header_of(raw + (4).to_bytes(4, "little") + b"cam\x00")
    (5000000007, 'cam')
    """
    if len(raw) < 16 or raw[0] != 0 or raw[1] not in (0, 1):
        return None
    order = "<" if raw[1] == 1 else ">"  # CDR_LE / CDR_BE encapsulation
    sec, nanosec, length = struct.unpack_from(f"{order}iII", raw, 4)
    text = raw[16 : 16 + length]
    if length == 0 or len(text) != length or text[-1] != 0 or nanosec >= 1_000_000_000:
        return None
    try:
        frame_id = text[:-1].decode("utf-8")
    except UnicodeDecodeError:
        return None
    return sec * 1_000_000_000 + nanosec, frame_id


def _stamped(raw: bytes, msgtype: str, topic: str, received_ns: int) -> Stamped:
    head = header_of(raw)
    if head is None:  # decode the whole message: it says what is wrong with it
        msg = decode(raw, msgtype, topic)
        head = stamp_ns(msg.header), str(msg.header.frame_id)
    return Stamped(head[0], head[1], msgtype, raw, received_ns)


class CameraInput:
    """The node's three inputs: the last ``CameraInfo``, and images → `Frame` objects.

    Parameters
    ----------
    depth_topic, color_topic, info_topic : str
        Topic names as resolved by the node (used in messages).
    units_per_metre : float, default 1000
        Units of 16-bit depth (``16UC1``: millimetres).

    Examples
    --------
    >>> cam = CameraInput("depth/image", "color/image", "depth/camera_info")
    >>> cam.intrinsics is None
    True
    """

    def __init__(
        self, depth_topic: str, color_topic: str, info_topic: str, units_per_metre: float = 1000.0
    ) -> None:
        self.topics = {"depth": depth_topic, "color": color_topic, "info": info_topic}
        self.units_per_metre = units_per_metre
        self.intrinsics: CameraIntrinsics | None = None
        self.distorted = False

    def set_info(self, raw: bytes) -> None:
        """Take a serialized ``CameraInfo`` as the camera in force."""
        topic = self.topics["info"]
        msg = decode(raw, CAMERA_INFO, topic)
        k = camera_field(msg, "K")
        if k.size != 9 or not np.all(np.isfinite(k)) or k[0] <= 0 or k[4] <= 0:
            raise InputError(f"{topic}: K = {k.tolist()} is not a pinhole camera matrix")
        if int(msg.width) <= 0 or int(msg.height) <= 0:
            raise InputError(f"{topic}: image size {msg.width}×{msg.height} is empty")
        d = camera_field(msg, "D")
        self.distorted = bool(d.size and np.any(d != 0))
        self.intrinsics = intrinsics_from_camera_info(msg)

    def depth(self, stamped: Stamped) -> np.ndarray:
        """Depth ``(H, W)`` float32 metres (NaN = none) of a received depth image."""
        topic = self.topics["depth"]
        msg = decode(stamped.raw, stamped.msgtype, topic)
        try:
            if stamped.msgtype == COMPRESSED_IMAGE:
                return compressed_depth(msg, self.units_per_metre)
            return depth_metres(msg, self.units_per_metre)
        except InputError as err:
            raise InputError(f"{topic}: {err}") from err

    def color(self, stamped: Stamped) -> np.ndarray:
        """Colour ``(H, W, 3)`` uint8 RGB of a received colour image."""
        topic = self.topics["color"]
        msg = decode(stamped.raw, stamped.msgtype, topic)
        try:
            if stamped.msgtype == COMPRESSED_IMAGE:
                return compressed_color(msg)
            return color_rgb(msg)
        except InputError as err:
            raise InputError(f"{topic}: {err}") from err

    def stamped(self, raw: bytes, msgtype: str, kind: str, received_ns: int = 0) -> Stamped:
        """Read only the header of a received image (``kind`` "depth" or "color")."""
        return _stamped(raw, msgtype, self.topics[kind], received_ns)


def frame_of(cam: CameraInput, depth: Stamped, color: Stamped | None) -> Frame:
    """Return the checked `Frame` of a depth image and its colour image.

    Raises
    ------
    InputError
        No ``CameraInfo`` received yet, images of another size than it says, a depth image
        without one valid reading, or a message that does not decode — naming the topic.
    """
    if cam.intrinsics is None:
        raise InputError(
            f"{cam.topics['depth']}: no CameraInfo received on {cam.topics['info']} yet"
        )
    d = cam.depth(depth)
    size = (cam.intrinsics.height, cam.intrinsics.width)
    if d.shape != size:
        raise InputError(
            f"{cam.topics['depth']}: image is {d.shape[1]}×{d.shape[0]} but "
            f"{cam.topics['info']} says {size[1]}×{size[0]}"
        )
    if not np.isfinite(d).any():
        raise InputError(f"{cam.topics['depth']}: no valid depth reading (all NaN or zero)")
    rgb = None if color is None else cam.color(color)
    if rgb is not None and rgb.shape[:2] != d.shape:
        raise InputError(
            f"{cam.topics['color']}: image is {rgb.shape[1]}×{rgb.shape[0]} but depth is "
            f"{d.shape[1]}×{d.shape[0]}: remap the depth registered to colour"
        )
    return Frame(d, rgb, cam.intrinsics)


class StampPairer:
    """Pair each depth image with the colour image nearest in stamp, within ``slop``.

    Holds at most ``queue_size`` colour images and one depth image waiting for its colour:
    bounded whatever the rates. A depth image that finds no partner before a newer depth
    image arrives is dropped (counted in ``unpaired``).

    Parameters
    ----------
    slop : float
        Largest stamp difference of a pair, seconds.
    queue_size : int
        Colour images kept.

    Examples
    --------
    >>> p = StampPairer(0.01, 3)
    >>> s = lambda t: Stamped(t, "cam", "sensor_msgs/msg/Image", b"")
    >>> p.add_color(s(100)), p.add_depth(s(105)) is not None
    (None, True)
    >>> p.add_depth(s(50_000_000)), p.add_color(s(50_000_001))[0].stamp_ns
    (None, 50000000)
    """

    def __init__(self, slop: float, queue_size: int) -> None:
        if not np.isfinite(slop) or slop < 0:
            raise InputError(f"slop must be a time ≥ 0 in seconds; got {slop!r}")
        if queue_size < 1:
            raise InputError(f"sync_queue_size must be ≥ 1; got {queue_size!r}")
        self.slop_ns = round(slop * 1e9)
        self.colors: deque[Stamped] = deque(maxlen=queue_size)
        self.waiting: Stamped | None = None
        self.unpaired = 0

    def _nearest(self, stamp: int) -> Stamped | None:
        near = [c for c in self.colors if abs(c.stamp_ns - stamp) <= self.slop_ns]
        return min(near, key=lambda c: abs(c.stamp_ns - stamp)) if near else None

    def add_depth(self, depth: Stamped) -> tuple[Stamped, Stamped] | None:
        """Add a depth image; return ``(depth, colour)`` when its colour image is here."""
        color = self._nearest(depth.stamp_ns)
        if color is not None:
            return depth, color
        if self.waiting is not None:
            self.unpaired += 1
        self.waiting = depth
        return None

    def add_color(self, color: Stamped) -> tuple[Stamped, Stamped] | None:
        """Add a colour image; return the waiting depth image's pair when it is this one."""
        self.colors.append(color)
        waiting = self.waiting
        if waiting is not None and abs(color.stamp_ns - waiting.stamp_ns) <= self.slop_ns:
            self.waiting = None
            return waiting, color
        return None
