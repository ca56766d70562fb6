"""What the live nodes share of rclpy: the import, QoS profiles, raw topics, a clean stop.

rclpy is imported here only, when a node starts: the rest of the package never needs ROS.
Messages go through rclpy as serialized bytes (``raw=True`` subscriptions, ``publish(bytes)``)
and are read and written by rosbags with the definitions of `rgbd_rbf.ros.typestore`, so the
node's messages are byte for byte those ``watch --record`` writes.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable, Sequence
from importlib import import_module
from typing import Any

from rgbd_rbf.errors import MissingExtraError

__all__ = [
    "MESSAGE_MODULES",
    "Ros",
    "import_rclpy",
]

#: rclpy's message class of each type the nodes use (its package must be built).
MESSAGE_MODULES = {
    "sensor_msgs/msg/Image": ("sensor_msgs.msg", "Image"),
    "sensor_msgs/msg/CompressedImage": ("sensor_msgs.msg", "CompressedImage"),
    "sensor_msgs/msg/CameraInfo": ("sensor_msgs.msg", "CameraInfo"),
    "tf2_msgs/msg/TFMessage": ("tf2_msgs.msg", "TFMessage"),
    "vision_msgs/msg/Detection3DArray": ("vision_msgs.msg", "Detection3DArray"),
    "visualization_msgs/msg/MarkerArray": ("visualization_msgs.msg", "MarkerArray"),
    "diagnostic_msgs/msg/DiagnosticArray": ("diagnostic_msgs.msg", "DiagnosticArray"),
}

_WHAT = "the live ROS 2 nodes (rclpy and the message packages)"
_HOW = (
    "run `make ros` and use .venv-ros/bin/rgbd-rbf, or a system ROS 2 with vision_msgs "
    "(see docs/robots.md)"
)


def import_rclpy() -> Any:
    """Import rclpy, or raise `MissingExtraError` saying how to get it (``make ros``)."""
    try:
        import rclpy
    except ImportError as err:
        raise MissingExtraError(_WHAT, "ros", install=_HOW) from err
    return rclpy


def message_class(msgtype: str) -> Any:
    """Rclpy's class of a message type; a missing package is a `MissingExtraError`."""
    module, name = MESSAGE_MODULES[msgtype]
    try:
        return getattr(import_module(module), name)
    except ImportError as err:
        raise MissingExtraError(f"{msgtype} ({module} not built)", "ros", install=_HOW) from err


class Ros:
    """One rclpy context and node, stopped cleanly by SIGINT / SIGTERM.

    rclpy's own signal handler is replaced by one that sets `stop`: `spin` returns within
    its poll period (0.1 s) and `close` destroys the node and the context.

    Parameters
    ----------
    name : str
        The node's name (``--ros-args -r __node:=other`` renames it).
    ros_args : sequence of str
        Arguments after ``--ros-args`` (remappings ``-r``, parameters ``-p``, ``--params-file``).
    """

    def __init__(self, name: str, ros_args: Sequence[str]) -> None:
        rclpy = import_rclpy()
        from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions

        self.rclpy = rclpy
        self.stop = threading.Event()
        self.context = rclpy.Context()
        args = [name, "--ros-args", *ros_args] if ros_args else [name]
        rclpy.init(args=args, context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._qos = (QoSProfile, DurabilityPolicy, HistoryPolicy, ReliabilityPolicy)
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, signum: int, frame: Any) -> None:
        self.stop.set()

    def qos(self, depth: int, *, reliable: bool = True, latched: bool = False) -> Any:
        """Return a keep-last profile: ``reliable`` or best effort; ``latched``: transient local."""
        profile, durability, history, reliability = self._qos
        return profile(
            history=history.KEEP_LAST,
            depth=depth,
            reliability=reliability.RELIABLE if reliable else reliability.BEST_EFFORT,
            durability=durability.TRANSIENT_LOCAL if latched else durability.VOLATILE,
        )

    def subscribe_raw(
        self, msgtype: str, topic: str, callback: Callable[[bytes], None], qos: Any
    ) -> Any:
        """Subscribe to ``topic``; ``callback`` gets each message's CDR bytes."""
        return self.node.create_subscription(message_class(msgtype), topic, callback, qos, raw=True)

    def publisher(self, msgtype: str, topic: str, qos: Any) -> Any:
        """Return a publisher (``publish(bytes)`` sends a rosbags-serialized message as it is)."""
        return self.node.create_publisher(message_class(msgtype), topic, qos)

    def resolved(self, topic: str) -> str:
        """Return the topic's full name after namespace and remapping (for messages to the user)."""
        name: str = self.node.resolve_topic_name(topic)
        return name

    def spin(self) -> None:
        """Run callbacks and timers until a signal (or the context's shutdown)."""
        while not self.stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.1)

    def close(self) -> None:
        """Destroy the node, shut the context down and free it (DDS participant included)."""
        self.executor.shutdown(timeout_sec=0.5)
        self.node.destroy_node()
        if self.context.ok():
            self.rclpy.shutdown(context=self.context)
        self.context.destroy()  # now, not at exit: frees the shared-memory transport's files
