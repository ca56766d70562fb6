"""Camera poses from a recording's ``/tf`` and ``/tf_static`` (``tf2_msgs/TFMessage``).

A ``geometry_msgs/TransformStamped`` with ``header.frame_id = parent`` and ``child_frame_id =
child`` gives the child's pose in the parent (``points_parent = T @ points_child``).
:class:`TransformBuffer` holds a tf tree (static edges once, dynamic edges as time series kept
for ``cache`` seconds, as tf2's buffer does) and composes the chain between two frames at a
time, interpolating each dynamic edge (linear translation, slerp rotation) between the two
samples around it. :class:`BagPoses` reads a bag's tf messages lazily, in step with its images,
so that a recording of any length costs a bounded buffer.
"""

from __future__ import annotations

import bisect
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.geometry.quaternions import pose_matrix, slerp

from ..errors import InputError
from ._bagfile import Bag

__all__ = ["TF_MESSAGE", "BagPoses", "TransformBuffer"]

TF_MESSAGE = "tf2_msgs/msg/TFMessage"
_LOOKAHEAD_NS = 500_000_000  # tf published up to 0.5 s after an image still serves it


class _Edge:
    """One parent → child edge: a static pose, or samples ``(stamp_ns, t (3,), q (4,))``."""

    def __init__(self, parent: str, static: bool) -> None:
        self.parent, self.static = parent, static
        self.stamps: list[int] = []
        self.samples: list[tuple[np.ndarray, np.ndarray]] = []

    def add(self, stamp_ns: int, translation: np.ndarray, xyzw: np.ndarray, cache_ns: int) -> None:
        if self.static:
            self.stamps, self.samples = [stamp_ns], [(translation, xyzw)]
            return
        k = bisect.bisect_right(self.stamps, stamp_ns)
        self.stamps.insert(k, stamp_ns)
        self.samples.insert(k, (translation, xyzw))
        old = bisect.bisect_left(self.stamps, self.stamps[-1] - cache_ns)
        if old > 0:  # forget what is older than the cache (amortised: deletes happen in bulk)
            del self.stamps[:old], self.samples[:old]

    def at(self, stamp_ns: int) -> np.ndarray | None:
        """``(4, 4)`` child → parent at ``stamp_ns``, None outside the samples."""
        if self.static:
            return pose_matrix(*self.samples[0])
        k = bisect.bisect_left(self.stamps, stamp_ns)
        if k < len(self.stamps) and self.stamps[k] == stamp_ns:
            return pose_matrix(*self.samples[k])
        if k == 0 or k == len(self.stamps):
            return None  # no extrapolation, as tf2
        (t0, q0), (t1, q1) = self.samples[k - 1], self.samples[k]
        f = (stamp_ns - self.stamps[k - 1]) / (self.stamps[k] - self.stamps[k - 1])
        return pose_matrix(t0 + f * (t1 - t0), slerp(q0, q1, f))

    def span(self) -> str:
        if self.static:
            return "static"
        return f"[{self.stamps[0] / 1e9:.3f}, {self.stamps[-1] / 1e9:.3f}] s"


class TransformBuffer:
    """A tf tree: add transforms, look up the pose of one frame in another at a time.

    Parameters
    ----------
    cache : float, default 10.0
        Seconds of dynamic transforms kept behind the newest one.

    Examples
    --------
    >>> buf = TransformBuffer()
    >>> buf.add("odom", "base", 0, [0, 0, 0], [0, 0, 0, 1])
    >>> buf.add("odom", "base", 2_000_000_000, [2.0, 0, 0], [0, 0, 0, 1])
    >>> buf.add("base", "camera", 0, [0, 0, 1.0], [0, 0, 0, 1], static=True)
    >>> buf.lookup("odom", "camera", 1_000_000_000)[:3, 3].tolist()
    [1.0, 0.0, 1.0]
    """

    def __init__(self, cache: float = 10.0) -> None:
        self.cache_ns = round(cache * 1e9)
        self.edges: dict[str, _Edge] = {}  # by child: a tf tree gives each frame one parent

    def add(
        self,
        parent: str,
        child: str,
        stamp_ns: int,
        translation: Any,
        xyzw: Any,
        *,
        static: bool = False,
    ) -> None:
        """Add the pose of ``child`` in ``parent`` at ``stamp_ns`` (translation metres).

        ``xyzw`` is the rotation as a unit quaternion; a static edge keeps its last pose for
        every time, a dynamic one is a time series (older than ``cache`` forgotten).

        Examples
        --------
        >>> buf = TransformBuffer(cache=1.0)
        >>> for k in range(5):  # one sample every 0.5 s: only the last second is kept
        ...     buf.add("odom", "base", k * 500_000_000, [k, 0, 0], [0, 0, 0, 1])
        >>> buf.edges["base"].stamps
        [1000000000, 1500000000, 2000000000]
        """
        parent, child = parent.lstrip("/"), child.lstrip("/")
        edge = self.edges.get(child)
        if edge is None or edge.parent != parent or edge.static != static:
            edge = self.edges[child] = _Edge(parent, static)
        t, q = np.asarray(translation, np.float64), np.asarray(xyzw, np.float64)
        edge.add(int(stamp_ns), t, q, self.cache_ns)

    def add_message(self, msg: Any, *, static: bool = False) -> None:
        """Add every ``TransformStamped`` of a ``tf2_msgs/TFMessage`` (as rosbags decodes it).

        Examples
        --------
        >>> from types import SimpleNamespace as NS
        >>> tr = NS(header=NS(frame_id="ref", stamp=NS(sec=0, nanosec=0)), child_frame_id="rgb",
        ...         transform=NS(translation=NS(x=0.025, y=0.0, z=0.0),
        ...                      rotation=NS(x=0.0, y=0.0, z=0.0, w=1.0)))
        >>> buf = TransformBuffer()
        >>> buf.add_message(NS(transforms=[tr]), static=True)
        >>> buf.lookup("ref", "rgb", 0)[:3, 3].tolist()
        [0.025, 0.0, 0.0]
        """
        for tr in msg.transforms:
            stamp = int(tr.header.stamp.sec) * 1_000_000_000 + int(tr.header.stamp.nanosec)
            v, r = tr.transform.translation, tr.transform.rotation
            self.add(
                tr.header.frame_id, tr.child_frame_id, stamp, [v.x, v.y, v.z],
                [r.x, r.y, r.z, r.w], static=static,
            )  # fmt: skip

    def connected(self, target: str, source: str) -> bool:
        """Whether a chain of edges joins the two frames (at some time).

        Examples
        --------
        >>> buf = TransformBuffer()
        >>> buf.add("ref", "depth", 0, [0, 0, 0], [0, 0, 0, 1], static=True)
        >>> buf.add("ref", "rgb", 0, [0.025, 0, 0], [0, 0, 0, 1], static=True)
        >>> buf.connected("rgb", "depth"), buf.connected("rgb", "imu")
        (True, False)
        """
        up_target = self._chain(target.lstrip("/"))
        return any(f in up_target for f in self._chain(source.lstrip("/")))

    def _chain(self, frame: str) -> list[str]:
        chain = [frame]
        while chain[-1] in self.edges and len(chain) <= len(self.edges):
            chain.append(self.edges[chain[-1]].parent)
        return chain

    def lookup(self, target: str, source: str, stamp_ns: int) -> np.ndarray:
        """Return ``source2target (4, 4)``: ``points_target = T @ points_source`` at a time.

        The chain between the frames is composed through their common ancestor, each dynamic
        edge interpolated at ``stamp_ns`` (no extrapolation).

        Raises
        ------
        InputError
            The frames are not connected, or a dynamic edge has no samples around the time.

        Examples
        --------
        >>> buf = TransformBuffer()
        >>> s = np.sqrt(0.5)  # camera turned 90° about z, 1 m along x
        >>> buf.add("odom", "camera", 0, [1.0, 0, 0], [0, 0, s, s], static=True)
        >>> (buf.lookup("odom", "camera", 0) @ [1.0, 0, 0, 1]).round(6).tolist()
        [1.0, 1.0, 0.0, 1.0]
        >>> back = buf.lookup("camera", "odom", 0)  # the inverse
        >>> bool(np.allclose(back @ [1.0, 1.0, 0, 1], [1.0, 0, 0, 1]))
        True
        """
        target, source = target.lstrip("/"), source.lstrip("/")
        up_source, up_target = self._chain(source), self._chain(target)
        common = next((f for f in up_source if f in up_target), None)
        if common is None:
            known = sorted({*self.edges, *(e.parent for e in self.edges.values())})
            raise InputError(
                f"no /tf chain from {source!r} to {target!r}; frames in /tf: {known or 'none'}"
            )
        source2common = self._to_ancestor(up_source, common, stamp_ns)
        target2common = self._to_ancestor(up_target, common, stamp_ns)
        source2target: np.ndarray = np.linalg.inv(target2common) @ source2common
        return source2target

    def _to_ancestor(self, chain: list[str], ancestor: str, stamp_ns: int) -> np.ndarray:
        pose = np.eye(4)
        for frame in chain[: chain.index(ancestor)]:
            edge = self.edges[frame]
            step = edge.at(stamp_ns)
            if step is None:
                raise InputError(
                    f"no /tf from {edge.parent!r} to {frame!r} at t={stamp_ns / 1e9:.6f} s: "
                    f"its transforms cover {edge.span()} (no extrapolation)"
                )
            pose = step @ pose
        return pose


class BagPoses:
    """The camera's pose in a fixed frame at each image time, from a bag's ``/tf`` topics.

    The bag's ``tf2_msgs/TFMessage`` topics (``/tf``, ``/tf_static``) are read in bag-time
    order as the images go, up to 0.5 s past each image: memory stays bounded on a long
    recording.

    Parameters
    ----------
    path : str or path-like
        The recording (as for `rgbd_rbf.io.read_bag_frames`).
    fixed_frame : str
        The frame objects are placed in (``odom``, ``map`` …).
    cache : float, default 10.0
        Seconds of dynamic transforms kept.

    Raises
    ------
    InputError
        The bag has no ``TFMessage`` topic.

    Examples
    --------
    >>> BagPoses("missing.bag", "odom")
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """

    def __init__(self, path: str | os.PathLike[str], fixed_frame: str, cache: float = 10.0) -> None:
        self.bag = Bag(Path(path))
        self.fixed_frame = fixed_frame
        self.buffer = TransformBuffer(cache)
        topics = self.bag.topics_of(TF_MESSAGE)
        if not topics:
            self.bag.close()
            raise InputError(
                f"{path}: --fixed-frame {fixed_frame} needs /tf in the bag, and it has no "
                "tf2_msgs/TFMessage topic"
            )
        self._static = {t for t in topics if t.endswith("tf_static")}
        self._messages: Iterator[tuple[str, int, Any]] = self.bag.messages(topics)
        self._next: tuple[str, int, Any] | None = None
        self._done = False

    def close(self) -> None:
        """Close the bag.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from rosbags.rosbag2 import Writer
        >>> from rosbags.typesys import Stores, get_typestore
        >>> ts = get_typestore(Stores.ROS2_HUMBLE)
        >>> M = ts.types
        >>> head = M["std_msgs/msg/Header"](M["builtin_interfaces/msg/Time"](1, 0), "odom")
        >>> pose = M["geometry_msgs/msg/Transform"](
        ...     M["geometry_msgs/msg/Vector3"](0.5, 0.0, 1.0),
        ...     M["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0))
        >>> tf = M["tf2_msgs/msg/TFMessage"]([M["geometry_msgs/msg/TransformStamped"](
        ...     head, "camera", pose)])
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "tf"
        >>> with Writer(path, version=9) as bag:  # a bag with one static transform
        ...     conn = bag.add_connection("/tf_static", tf.__msgtype__, typestore=ts)
        ...     bag.write(conn, 1_000_000_000, ts.serialize_cdr(tf, tf.__msgtype__))
        >>> poses = BagPoses(path, "odom")
        >>> cam2world = poses.cam2world("camera", 2_000_000_000)
        >>> poses.close()  # the poses already looked up stay valid
        >>> cam2world[:3, 3].tolist()
        [0.5, 0.0, 1.0]
        """
        self.bag.close()

    def _feed_until(self, bag_ns: int) -> None:
        while not self._done:
            if self._next is None:
                self._next = next(self._messages, None)
                if self._next is None:
                    self._done = True
                    return
            topic, t_ns, msg = self._next
            if t_ns > bag_ns and topic not in self._static:
                return
            self._next = None
            self.buffer.add_message(msg, static=topic in self._static)

    def cam2world(self, camera_frame: str, stamp_ns: int) -> np.ndarray:
        """Return the ``(4, 4)`` pose of ``camera_frame`` in the fixed frame at ``stamp_ns``.

        Raises
        ------
        InputError
            No chain between the frames, or no transform around that time.

        Examples
        --------
        >>> import tempfile, pathlib
        >>> from rosbags.rosbag2 import Writer
        >>> from rosbags.typesys import Stores, get_typestore
        >>> ts = get_typestore(Stores.ROS2_HUMBLE)
        >>> M = ts.types
        >>> head = M["std_msgs/msg/Header"](M["builtin_interfaces/msg/Time"](1, 0), "odom")
        >>> pose = M["geometry_msgs/msg/Transform"](
        ...     M["geometry_msgs/msg/Vector3"](0.5, 0.0, 1.0),
        ...     M["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0))
        >>> tf = M["tf2_msgs/msg/TFMessage"]([M["geometry_msgs/msg/TransformStamped"](
        ...     head, "camera", pose)])
        >>> path = pathlib.Path(tempfile.mkdtemp()) / "tf"
        >>> with Writer(path, version=9) as bag:  # a bag with one static transform
        ...     conn = bag.add_connection("/tf_static", tf.__msgtype__, typestore=ts)
        ...     bag.write(conn, 1_000_000_000, ts.serialize_cdr(tf, tf.__msgtype__))
        >>> poses = BagPoses(path, "odom")
        >>> poses.cam2world("camera", 2_000_000_000)[:3, 3].tolist()  # static: any time
        [0.5, 0.0, 1.0]
        >>> poses.cam2world("base", 2_000_000_000)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        rgbd_rbf.errors.InputError: no /tf chain from 'base' to 'odom'; frames in /tf: [...]
        >>> poses.close()
        """
        self._feed_until(stamp_ns + _LOOKAHEAD_NS)
        return self.buffer.lookup(self.fixed_frame, camera_frame, stamp_ns)
