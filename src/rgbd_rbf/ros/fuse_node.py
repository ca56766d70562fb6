"""``rgbd-rbf fuse-node``: the node ``rgbd_rbf_fusion`` that fuses what several robots see.

Subscribes to ``/<robot>/detections`` of every robot of the ``robots`` parameter (each the
``detections`` of an ``rgbd-rbf node`` running in that namespace), looks each array's camera up
in ``fixed_frame`` from ``/tf`` at the array's stamp, and follows the objects in that frame
across robots and time (`rgbd_rbf.ros._world.WorldFusion`). After each received array it
publishes every open world object on ``detections`` (``vision_msgs/Detection3DArray`` in the
fixed frame, ``id`` = the world object's stable id, the fused label set as results) and its
markers on ``markers``.

An array whose camera pose is not in ``/tf`` yet waits up to ``tf_timeout`` seconds (a bounded
queue of 16), then is skipped with a throttled warning.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Sequence
from typing import Any

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import TransformBuffer
from rgbd_rbf.ros._inputs import decode, stamp_ns
from rgbd_rbf.ros._monitor import Throttle
from rgbd_rbf.ros._rclpy import Ros
from rgbd_rbf.ros._recognition import load_model
from rgbd_rbf.ros._world import WorldFusion
from rgbd_rbf.ros.messages import DETECTIONS, MARKERS
from rgbd_rbf.ros.typestore import detection_typestore

# the node's interface is `rgbd-rbf fuse-node`; `run_fuse_node` is what the command calls
__all__ = ["FUSION_NODE_NAME", "FUSION_PARAMETERS"]

FUSION_NODE_NAME = "rgbd_rbf_fusion"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
_PENDING = 16

#: Parameters and their defaults (all read at start).
FUSION_PARAMETERS: dict[str, Any] = {
    "robots": ["robot1", "robot2"],
    "fixed_frame": "map",
    "model": "",
    "classes": [""],
    "gate": 0.1,
    "max_missed": 60,
    "fusion_rule": "intersection",
    "tf_timeout": 0.5,
}


def _classes(p: dict[str, Any]) -> list[str]:
    named = [c for c in p["classes"] if c]
    if named:
        return named
    if not p["model"]:
        raise InputError(
            "fuse-node needs the class names: --model M (the robots' model) or "
            "-p classes:=[mug,cap,...]"
        )
    model, _ = load_model(p["model"])
    return [str(c) for c in model.classes_]


class FuseNode:
    """Subscriptions per robot, the world tracks, the publishers.

    Parameters
    ----------
    ros : Ros
    model : str, optional
        Default of the ``model`` parameter (its classes name the sets' columns).
    """

    def __init__(self, ros: Ros, model: str = "") -> None:
        self.ros = ros
        node = ros.node
        for name, default in {**FUSION_PARAMETERS, "model": model}.items():
            node.declare_parameter(name, default)
        p = {name: node.get_parameter(name).value for name in FUSION_PARAMETERS}
        self.params = p
        self.fixed_frame = str(p["fixed_frame"])
        self.fusion = WorldFusion(
            _classes(p), gate=float(p["gate"]), max_missed=int(p["max_missed"]),
            rule=str(p["fusion_rule"]),
        )  # fmt: skip
        self.tf = TransformBuffer()
        self.lock = threading.Lock()
        self.pending: deque[tuple[float, str, Any]] = deque(maxlen=_PENDING)
        self.throttle = Throttle()
        self.store = detection_typestore()
        self.robots = [str(r).strip("/") for r in p["robots"] if str(r).strip("/")]
        self.subscriptions = [
            ros.subscribe_raw(DETECTIONS, f"/{r}/detections", self._on_detections(r), ros.qos(10))
            for r in self.robots
        ]
        self.subscriptions += [
            ros.subscribe_raw(TF_MESSAGE, "/tf", self._on_tf(False), ros.qos(100)),
            ros.subscribe_raw(
                TF_MESSAGE, "/tf_static", self._on_tf(True), ros.qos(100, latched=True)
            ),
        ]
        self.pub_detections = ros.publisher(DETECTIONS, "detections", ros.qos(10))
        self.pub_markers = ros.publisher(MARKERS, "markers", ros.qos(10))
        self.timer = node.create_timer(0.02, self._retry)

    def _warn(self, topic: str, kind: str, err: BaseException) -> None:
        if self.throttle.allow((topic, kind)):
            self.ros.node.get_logger().warning(f"skipped: {err}")

    def _on_tf(self, static: bool) -> Any:
        def callback(raw: bytes) -> None:
            topic = "/tf_static" if static else "/tf"
            try:
                msg = decode(raw, TF_MESSAGE, topic)
            except InputError as err:
                self._warn(topic, "decode", err)
                return
            self.tf.add_message(msg, static=static)
            self._retry()

        return callback

    def _on_detections(self, robot: str) -> Any:
        topic = f"/{robot}/detections"

        def callback(raw: bytes) -> None:
            try:
                msg = decode(raw, DETECTIONS, topic)
            except InputError as err:
                self._warn(topic, "decode", err)
                return
            self.pending.append((time.monotonic(), topic, msg))
            self._retry()

        return callback

    def _retry(self) -> None:
        """Fuse every waiting array whose camera pose is known now, in arrival order."""
        while self.pending:
            since, topic, msg = self.pending[0]
            stamp = stamp_ns(msg.header)
            try:
                cam2world = self.tf.lookup(self.fixed_frame, str(msg.header.frame_id), stamp)
            except InputError as err:
                if time.monotonic() - since < float(self.params["tf_timeout"]):
                    return  # /tf may still bring it; later arrays wait behind this one
                self.pending.popleft()
                self._warn(topic, "tf", err)
                continue
            self.pending.popleft()
            self.fusion.add(msg, cam2world)
            detections, markers = self.fusion.messages(stamp, self.fixed_frame)
            for pub, out in ((self.pub_detections, detections), (self.pub_markers, markers)):
                pub.publish(bytes(self.store.serialize_cdr(out, out.__msgtype__)))


def run_fuse_node(model: str, ros_args: Sequence[str]) -> int:
    """Run the node ``rgbd_rbf_fusion`` until SIGINT / SIGTERM; return 0."""
    ros = Ros(FUSION_NODE_NAME, ros_args)
    try:
        node = FuseNode(ros, model)
        ros.node.get_logger().info(
            f"fusing {[f'/{r}/detections' for r in node.robots]} in {node.fixed_frame!r}; "
            f"publishing {ros.resolved('detections')}"
        )
        ros.spin()
    finally:
        ros.close()
    return 0
