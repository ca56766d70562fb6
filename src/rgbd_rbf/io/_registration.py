"""Is a recording's colour registered to its depth? If not, how to align it, or refuse.

Colour is registered when its image header names the depth image's frame (a driver's
``depth_registered`` / ``aligned_depth_to_color`` output; the tests' recordings). Otherwise the
two cameras differ and the colour is aligned to the depth through the extrinsics the recording
holds, looked for in this order:

1. ``/tf_static`` (``tf2_msgs/TFMessage``), when a chain of static transforms joins the depth
   image's ``frame_id`` to the colour image's — what ROS drivers publish, and what
   librealsense ≥ 2.57 records beside its own topics (``ref_1 → Depth``, ``ref_1 → Color``);
2. RealSense's per-stream ``…/Color_0/tf/…`` topics (``std_msgs/String``
   ``rotation=r0,…,r8;translation=x,y,z`` from librealsense ≥ 2.57, ``geometry_msgs/Transform``
   in the ROS 1 ``.bag`` files of older versions, whose images have an empty ``frame_id``).

with the colour camera's ``CameraInfo``. Without them the frame is refused, with how to
record aligned: colour from another, named camera is never accepted as if it were registered,
whatever its size. Only a recording whose images name no frame at all, that holds no
extrinsics and whose topics are not two RealSense streams (``/device_0/sensor_0/Depth_0`` and
``/device_0/sensor_1/Color_0``: two cameras) is read as registered (nothing says otherwise).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import numpy as np

from rgbd_rbf.geometry.quaternions import pose_matrix

from ..errors import FileFormatError, InputError
from ._align import align_color_to_depth
from ._bagfile import Bag, BagTopics
from ._undistort import Undistortion
from .intrinsics import CameraIntrinsics
from .tf import TF_MESSAGE, TransformBuffer

__all__ = ["color_aligner"]

TRANSFORM = "geometry_msgs/msg/Transform"
STRING = "std_msgs/msg/String"
HOW_TO_ALIGN = (
    "record depth aligned to colour (RealSense: the 'align' processing block before the "
    "recorder, or the ROS wrapper's align_depth:=true and its aligned_depth_to_color topic), "
    "or read depth only (color_topic=False)"
)


_REALSENSE_STREAM = re.compile(r"^/device_\d+/sensor_\d+/[A-Za-z]+_\d+/image/")


def _two_realsense_streams(topics: BagTopics) -> bool:
    """Depth and colour are images of two RealSense streams (two cameras, whatever the size)."""
    assert topics.color is not None
    ours = [_REALSENSE_STREAM.match(t) for t in (topics.depth, topics.color)]
    return all(ours) and _stream(topics.depth) != _stream(topics.color)


def _stream(topic: str) -> str:
    """RealSense stream prefix of an image topic: ``/device_0/sensor_1/Color_0``."""
    return topic.split("/image/")[0]


def _realsense_pose(bag: Bag, topic: str) -> np.ndarray | None:
    """``ref2stream (4, 4)`` from a stream's ``tf`` topic, None when it has none."""
    prefix = _stream(topic) + "/tf/"
    for kind in (STRING, TRANSFORM):
        found = sorted(t for t in bag.topics_of(kind) if t.startswith(prefix))
        if found:
            return _parse_pose(bag.first(found[0]), bag, found[0])
    return None


def _parse_pose(msg: Any, bag: Bag, topic: str) -> np.ndarray:
    if getattr(msg, "__msgtype__", "") == TRANSFORM:  # RealSense ROS 1 bags
        t, q = msg.translation, msg.rotation
        return pose_matrix([t.x, t.y, t.z], [q.x, q.y, q.z, q.w])
    try:
        fields = dict(part.split("=", 1) for part in str(msg.data).split(";") if part)
        rotation = np.array([float(v) for v in fields["rotation"].split(",")])
        translation = np.array([float(v) for v in fields["translation"].split(",")])
        pose = np.eye(4)
        pose[:3, :3] = rotation.reshape(3, 3).T  # librealsense stores it column-major
        pose[:3, 3] = translation
    except (KeyError, ValueError) as err:
        raise FileFormatError(bag.path, f"{topic}: unreadable extrinsics {msg.data!r}") from err
    if pose.shape != (4, 4) or not np.isfinite(pose).all():
        raise FileFormatError(bag.path, f"{topic}: unreadable extrinsics {msg.data!r}")
    rotation = pose[:3, :3]
    # librealsense writes a rotation (orthonormal to float precision); anything else would be
    # inverted or applied as if it were one (a singular one: LinAlgError, the bag-db3 fuzzer)
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-3) or np.linalg.det(rotation) < 0:
        raise FileFormatError(bag.path, f"{topic}: extrinsics whose rotation is not a rotation")
    return pose


def _tf_static_depth2color(bag: Bag, depth_frame: str, color_frame: str) -> np.ndarray | None:
    """``p_color = T @ p_depth`` from ``/tf_static``, None when no static chain joins them."""
    static = [t for t in bag.topics_of(TF_MESSAGE) if t.rstrip("/").endswith("tf_static")]
    if not static or not depth_frame or not color_frame:
        return None
    buffer = TransformBuffer()
    for _, _, msg in bag.messages(static):  # a handful of messages, all at the start
        buffer.add_message(msg, static=True)
    if not buffer.connected(color_frame, depth_frame):
        return None
    return buffer.lookup(color_frame, depth_frame, 0)


def _depth2color(
    bag: Bag, topics: BagTopics, depth_frame: str, color_frame: str
) -> np.ndarray | None:
    """``p_color = T @ p_depth`` from the recording, None when it holds no extrinsics."""
    assert topics.color is not None
    from_tf = _tf_static_depth2color(bag, depth_frame, color_frame)
    if from_tf is not None:
        return from_tf
    depth_pose, color_pose = _realsense_pose(bag, topics.depth), _realsense_pose(bag, topics.color)
    if color_pose is not None:
        # each stream's pose is from the reference stream: p_stream = ref2stream @ p_ref
        return np.asarray(
            color_pose @ np.linalg.inv(depth_pose if depth_pose is not None else np.eye(4))
        )
    return None


def color_aligner(
    bag: Bag,
    topics: BagTopics,
    depth_msg: Any,
    color_msg: Any,
    depth_cam: CameraIntrinsics,
    color_cam: Callable[[], tuple[CameraIntrinsics, Undistortion | None]],
) -> Callable[[np.ndarray, np.ndarray], np.ndarray] | None:
    """None when colour is registered; else ``align(depth, color) -> color on depth pixels``.

    ``color_cam()`` gives the colour camera's pinhole intrinsics and the map undistorting
    its images (None when they need none); ``depth`` passed to ``align`` is undistorted.

    Raises
    ------
    InputError
        The colour is from another camera and the recording holds no extrinsics.
    """
    depth_frame = str(depth_msg.header.frame_id).lstrip("/")
    color_frame = str(color_msg.header.frame_id).lstrip("/")
    if depth_frame == color_frame and depth_frame:
        return None
    depth2color = _depth2color(bag, topics, depth_frame, color_frame)
    unnamed = not depth_frame and not color_frame
    if depth2color is None and unnamed and not _two_realsense_streams(topics):
        return None  # no frame names, no extrinsics, one stream: nothing says they differ
    if depth2color is None:
        raise InputError(
            f"{bag.path}: colour {topics.color} (frame {color_frame!r}) is not registered to "
            f"depth {topics.depth} (frame {depth_frame!r}) and the recording holds no "
            f"extrinsics between them; {HOW_TO_ALIGN}"
        )
    cam, undistort = color_cam()

    def align(depth: np.ndarray, color: np.ndarray) -> np.ndarray:
        if undistort is not None:
            color = undistort.apply(color, 0, f"{bag.path}: colour {topics.color}")
        return align_color_to_depth(depth, depth_cam, color, cam, depth2color)

    return align
