"""``watch --record OUT``: a ROS 2 bag of one Detection3DArray and one MarkerArray per frame."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path
from types import TracebackType
from typing import Any

from rgbd_rbf.errors import InputError
from rgbd_rbf.ros.messages import DETECTIONS, MARKERS, frame_messages
from rgbd_rbf.ros.typestore import detection_typestore

__all__ = ["DETECTIONS_TOPIC", "MARKERS_TOPIC", "STORAGES", "DetectionRecorder"]

DETECTIONS_TOPIC = "/rgbd_rbf/detections"
MARKERS_TOPIC = "/rgbd_rbf/markers"
STORAGES = ("mcap", "sqlite3")
#: Stamp step for frames that come without one (a folder of files): 30 frames per second.
FOLDER_PERIOD_NS = 33_333_333


class DetectionRecorder:
    """Write watched frames as a ROS 2 bag, the message definitions inside.

    Each frame gives one ``vision_msgs/msg/Detection3DArray`` on ``/rgbd_rbf/detections`` and
    one ``visualization_msgs/msg/MarkerArray`` on ``/rgbd_rbf/markers``, stamped (header and
    bag time) with the frame's `rgbd_rbf.recognition.tracking.FrameHeader` — the input depth image's
    header stamp and frame id. A frame without a header (a folder of files) is stamped
    ``index × 1/30 s`` in frame ``camera``.

    Parameters
    ----------
    path : str or path-like
        The bag folder to create (must not exist).
    storage : {"mcap", "sqlite3"}, default "mcap"
        MCAP stores each type's definition as its schema, so any reader decodes the bag; the
        sqlite3 storage (rosbag2 ``.db3``) stores them in the bag's metadata.

    Raises
    ------
    InputError
        If ``path`` exists or ``storage`` is unknown.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "detections"
    >>> with DetectionRecorder(out) as rec:
    ...     pass
    >>> sorted(p.suffix for p in out.iterdir())
    ['.mcap', '.yaml']
    """

    def __init__(self, path: str | os.PathLike[str], *, storage: str = "mcap") -> None:
        self.path = Path(path)
        if storage not in STORAGES:
            raise InputError(f"record storage must be one of {list(STORAGES)}; got {storage!r}")
        if self.path.exists():
            raise InputError(f"{self.path}: exists; --record writes a new bag folder")
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.store = detection_typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=plugin)
        self._conns: dict[str, Any] = {}
        self.n_frames = 0

    def __enter__(self) -> DetectionRecorder:
        """Open the bag and add the two topics."""
        self._writer.open()
        for topic, msgtype in ((DETECTIONS_TOPIC, DETECTIONS), (MARKERS_TOPIC, MARKERS)):
            self._conns[topic] = self._writer.add_connection(topic, msgtype, typestore=self.store)
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        value: BaseException | None,
        trace: TracebackType | None,
    ) -> None:
        """Close the bag (its metadata is written then)."""
        with self._refused():
            self._writer.close()

    @contextlib.contextmanager
    def _refused(self) -> Iterator[None]:
        """Name the bag in a write the system refuses (a full disk), not a file rosbags opened."""
        try:
            yield
        except OSError as err:
            if err.errno is None:
                raise
            problem = f"cannot write the recording ({err.strerror}); the bag is incomplete"
            raise OSError(err.errno, problem, str(self.path)) from err

    def write(self, watched: Any) -> None:
        """Write one `~rgbd_rbf.recognition.tracking.WatchedFrame` (no header: ``index × 1/30 s``).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> import numpy as np
        >>> from rosbags.rosbag2 import Reader
        >>> from rgbd_rbf.recognition.pipeline import DetectedObject
        >>> from rgbd_rbf.recognition.tracking import WatchedFrame
        >>> pts = np.array([[0, 0, 1], [0.1, 0, 1], [0, 0.1, 1.02]], np.float32)
        >>> obj = DetectedObject(1, np.arange(3), (1, 3), pts, np.zeros((3, 3), np.uint8),
        ...                      np.zeros(12), ("cup",), np.array([0.9]), np.array(["cup"]))
        >>> labels = np.ones((1, 3), np.int32)
        >>> watched = WatchedFrame(2, "f.png", [obj], [7], labels, None, [("cup",)])
        >>> out = pathlib.Path(tempfile.mkdtemp()) / "detections"
        >>> with DetectionRecorder(out) as rec:
        ...     rec.write(watched)
        >>> with Reader(out) as bag:
        ...     msgs = {c.topic: rec.store.deserialize_cdr(raw, c.msgtype)
        ...             for c, _, raw in bag.messages()}
        >>> det = msgs["/rgbd_rbf/detections"].detections[0]
        >>> det.id, det.results[0].hypothesis.class_id, det.header.frame_id, det.header.stamp
        ... # doctest: +ELLIPSIS
        ('7', 'cup', 'camera', builtin_interfaces__msg__Time(sec=0, nanosec=66666666, ...))
        >>> rec.n_frames, msgs["/rgbd_rbf/markers"].markers[-1].text
        (1, '#7 {cup}')
        """
        stamp, detections, markers = frame_messages(watched, FOLDER_PERIOD_NS)
        for topic, msg in ((DETECTIONS_TOPIC, detections), (MARKERS_TOPIC, markers)):
            data = self.store.serialize_cdr(msg, msg.__msgtype__)
            with self._refused():
                self._writer.write(self._conns[topic], stamp, data)
        self.n_frames += 1
