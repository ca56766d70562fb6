"""The ``CameraInfo`` in force at each frame of a recording, when a calibration changes mid-way.

A ROS driver publishes a ``CameraInfo`` beside every image (realsense-ros, image_proc), and a
camera can be recalibrated, switched to another resolution or zoomed while a bag records. A
frame is read with the camera it was taken with: the ``CameraInfo`` of its topic whose header
stamp is the latest at or before the frame's (bag time when the stamp is zero); a frame older
than every ``CameraInfo`` read so far takes the topic's first, as a recording holding only one
(librealsense writes one per stream) always has. The readers see each frame one frame late
(`one_late`), so that a ``CameraInfo`` written just after its image (realsense-ros publishes
the image first) is already known when that image is read.

Only a few messages per topic are kept: those still possibly in force (at most
``_KEPT``), and `Cameras` makes the depth camera (its undistortion map) and the colour
aligner again only when the ``CameraInfo`` in force says something else, so a recording costs
the same per frame at frame 100,000 as at frame 10.
"""

from __future__ import annotations

import bisect
from collections import deque
from collections.abc import Iterable, Iterator
from functools import partial
from typing import Any, TypeVar

from ._bagfile import Bag, BagTopics, info_for
from ._registration import color_aligner
from ._rosmsg import CAMERA_INFO, camera_field
from ._undistort import Undistortion, rectification
from .intrinsics import CameraIntrinsics

__all__ = ["CameraInfos", "Cameras", "info_key", "one_late"]

_KEPT = 64  # messages kept per topic: ahead of the frames only by the driver's lag
_BEFORE_ALL = -1  # the stamp given to a topic's first message when read ahead of the stream

T = TypeVar("T")


def info_key(msg: Any) -> tuple[Any, ...]:
    """Return what of a ``CameraInfo`` the readers use: model, D, K, R, P, the image size.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> info = SimpleNamespace(k=[570.3, 0, 319, 0, 570.3, 239, 0, 0, 1], d=[0.0] * 5,
    ...                        r=[1.0, 0, 0, 0, 1, 0, 0, 0, 1], p=[0.0] * 12,
    ...                        distortion_model="plumb_bob", width=640, height=480)
    >>> info_key(info)[0], info_key(info)[-2:]
    ('plumb_bob', (640, 480))
    """
    arrays = tuple(tuple(camera_field(msg, name).tolist()) for name in ("D", "K", "R", "P"))
    return (str(msg.distortion_model), *arrays, int(msg.width), int(msg.height))


class CameraInfos:
    """The ``CameraInfo`` messages of a recording's camera-info topics, by stamp.

    Parameters
    ----------
    bag : Bag
        The open recording (its first message of a topic is read when none came yet).
    topics : list of str
        The ``sensor_msgs/CameraInfo`` topics to follow.

    Examples
    --------
    >>> infos = CameraInfos(None, ["/c/info"])
    >>> infos.add("/c/info", 10, "calibration A"); infos.add("/c/info", 20, "calibration B")
    >>> infos.at("/c/info", 15), infos.at("/c/info", 25)
    ('calibration A', 'calibration B')
    """

    def __init__(self, bag: Bag | None, topics: list[str]) -> None:
        self.bag = bag
        self.topics = list(topics)
        self._kept: dict[str, deque[tuple[int, Any]]] = {t: deque() for t in self.topics}

    def add(self, topic: str, stamp_ns: int, msg: Any) -> None:
        """Record a ``CameraInfo`` of ``topic`` stamped ``stamp_ns``."""
        kept = self._kept[topic]
        stamps = [s for s, _ in kept]
        at = bisect.bisect_left(stamps, stamp_ns)
        if at < len(kept) and kept[at][0] == stamp_ns:
            kept[at] = (stamp_ns, msg)  # the same stamp again: the later message counts
        else:
            kept.insert(at, (stamp_ns, msg))  # in stamp order (a driver may publish late)
        while len(kept) > _KEPT:
            kept.popleft()  # older than 64 later ones: no frame still to read needs it

    def at(self, topic: str, stamp_ns: int) -> Any:
        """Return the ``CameraInfo`` of ``topic`` in force at ``stamp_ns``.

        Frames come in time order, so the messages older than the one in force are dropped.
        """
        kept = self._kept[topic]
        if not kept:
            assert self.bag is not None
            kept.append((_BEFORE_ALL, self.bag.first(topic)))
        while len(kept) > 1 and kept[1][0] <= stamp_ns:
            kept.popleft()
        return kept[0][1]


def one_late(items: Iterable[T]) -> Iterator[T]:
    """Yield each item once the next one is made (or the items end).

    Examples
    --------
    >>> list(one_late([1, 2, 3]))
    [1, 2, 3]
    """
    pending: list[T] = []
    for item in items:
        if pending:
            yield pending.pop()
        pending.append(item)
    yield from pending


class Cameras:
    """The depth camera and the colour aligner in force at each frame.

    Each is made again only when the ``CameraInfo`` in force says something else than the one
    it was made from (`info_key`), so a frame costs one comparison. ``infos`` None: the depth
    camera is ``intrinsics``, given by hand.
    """

    def __init__(
        self,
        bag: Bag,
        topics: BagTopics,
        infos: CameraInfos | None,
        intrinsics: CameraIntrinsics | None,
    ) -> None:
        self.bag, self.topics, self.infos = bag, topics, infos
        self.depth: tuple[CameraIntrinsics | None, Undistortion | None] = (intrinsics, None)
        self.depth_key: tuple[Any, ...] | None = None
        self.color_info: str | None = None  # the colour camera's CameraInfo topic, once used
        self.color_key: tuple[Any, ...] | None = None
        # the messages those keys were read from: the same message again needs no new key
        self.depth_msg: Any = None
        self.color_msg: Any = None
        self.align: Any = None
        self.checked = False

    def depth_camera(
        self, stamp: int, shape: tuple[int, ...]
    ) -> tuple[CameraIntrinsics, Undistortion | None]:
        """Return the depth image's pinhole camera at ``stamp`` and its undistortion map."""
        if self.infos is not None:
            assert self.topics.info is not None
            msg = self.infos.at(self.topics.info, stamp)
            if msg is not self.depth_msg:  # one CameraInfo per recording: read once
                self.depth_msg, key = msg, info_key(msg)
                if key != self.depth_key:  # the image's size checks the CameraInfo's
                    self.depth = rectification(msg, self.topics.info, self.topics.depth,
                                               self.bag.path, shape)  # fmt: skip
                    self.depth_key, self.checked = key, False  # the aligner uses the depth camera
        camera, undistort = self.depth
        assert camera is not None
        return camera, undistort

    def aligner(self, stamp: int, depth_msg: Any, color_msg: Any, shape: tuple[int, ...]) -> Any:
        """Return None when the colour is registered, else ``align(depth, color)`` at ``stamp``."""
        if self.checked and self.color_info is not None and self.infos is not None:
            msg = self.infos.at(self.color_info, stamp)
            if msg is not self.color_msg:
                self.color_msg = msg
                self.checked = info_key(msg) == self.color_key
        if not self.checked:
            camera = self.depth[0]
            assert camera is not None
            self.align = color_aligner(self.bag, self.topics, depth_msg, color_msg, camera,
                                       partial(self._color_camera, stamp, shape))  # fmt: skip
            self.checked = True
        return self.align

    def _color_camera(
        self, stamp: int, shape: tuple[int, ...]
    ) -> tuple[CameraIntrinsics, Undistortion | None]:
        assert self.topics.color is not None
        found = self.bag.topics_of(CAMERA_INFO)
        topic = info_for(self.topics.color, [t for t in found if t != self.topics.info] or found,
                         self.bag.path)  # fmt: skip
        if self.infos is None:  # intrinsics given by hand: the recording's first CameraInfo
            msg = self.bag.first(topic)
        else:
            msg = self.infos.at(topic, stamp)
            self.color_info, self.color_key, self.color_msg = topic, info_key(msg), msg
        return rectification(msg, topic, self.topics.color, self.bag.path, shape)
