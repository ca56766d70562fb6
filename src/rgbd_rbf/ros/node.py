"""``rgbd-rbf node``: the ROS 2 node ``rgbd_rbf`` that recognizes while the camera streams.

Subscribes (relative names: remap them with ``--ros-args -r``):

* ``color/image`` — ``sensor_msgs/Image`` rgb8/bgr8 (or ``color/image/compressed``,
  ``sensor_msgs/CompressedImage``, with ``color_transport:=compressed``);
* ``depth/image`` — ``sensor_msgs/Image`` registered to colour, 16UC1 millimetres or 32FC1
  metres (or ``depth/image/compressedDepth`` with ``depth_transport:=compressedDepth``);
* ``depth/camera_info`` — ``sensor_msgs/CameraInfo`` of the depth image;
* ``/tf``, ``/tf_static`` — when ``fixed_frame`` is set.

Publishes ``detections`` (``vision_msgs/Detection3DArray``) and ``markers``
(``visualization_msgs/MarkerArray``), stamped with the depth image's header — the messages
``watch --record`` writes — and ``/diagnostics`` once a second.

The inputs are read with queue depth ``queue_size`` (1) and a frame waits in a one-frame slot:
when recognition is slower than the camera the older frame is dropped (counted, reported in
``/diagnostics``), never queued. Callbacks only store bytes; a worker thread recognizes.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from typing import Any

from rgbd_rbf.errors import InputError, RGBDRBFError
from rgbd_rbf.io import TransformBuffer
from rgbd_rbf.recognition.tracking import FrameHeader
from rgbd_rbf.ros._inputs import (
    CAMERA_INFO,
    COMPRESSED_IMAGE,
    IMAGE,
    CameraInput,
    Stamped,
    StampPairer,
    decode,
    frame_of,
)
from rgbd_rbf.ros._monitor import (
    DIAGNOSTIC_ARRAY,
    NodeMonitor,
    SequenceGaps,
    Throttle,
    diagnostic_array,
)
from rgbd_rbf.ros._rclpy import Ros
from rgbd_rbf.ros._recognition import LiveRecognition, RecognitionSettings
from rgbd_rbf.ros.messages import DETECTIONS, MARKERS
from rgbd_rbf.ros.typestore import detection_typestore

# the node's interface is `rgbd-rbf node` (its topics and parameters); `run_node` is what the
# command calls
__all__ = ["NODE_NAME", "PARAMETERS"]

NODE_NAME = "rgbd_rbf"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"

#: Parameters and their defaults (read-only ones are read once, at start).
PARAMETERS: dict[str, Any] = {
    "model": "",
    "mode": "convexity",
    "min_size": 0,
    "background": "",
    "fixed_frame": "",
    "gate": 0.1,
    "max_missed": 30,
    "fusion_rule": "intersection",
    "queue_size": 1,
    "sync_queue_size": 5,
    "slop": 0.02,
    "depth_units_per_metre": 1000.0,
    "reliability": "reliable",
    "color_transport": "raw",
    "depth_transport": "raw",
    "tf_timeout": 0.5,
    "max_age": 0.01,
}
_READ_ONLY = (
    "queue_size", "sync_queue_size", "slop", "depth_units_per_metre", "reliability",
    "color_transport", "depth_transport",
)  # fmt: skip
_RECOGNITION = (
    "model", "mode", "min_size", "background", "fixed_frame", "gate", "max_missed", "fusion_rule",
)  # fmt: skip


class RecognizerNode:
    """The node's state: inputs, the one-frame slot, the worker, the publishers.

    Parameters
    ----------
    ros : Ros
        The rclpy node and context (`rgbd_rbf.ros._rclpy.Ros`).
    model : str, optional
        Default of the ``model`` parameter (``--ros-args -p model:=M`` overrides it).
    """

    def __init__(self, ros: Ros, model: str = "") -> None:
        self.ros = ros
        node = ros.node
        for name, default in {**PARAMETERS, "model": model}.items():
            node.declare_parameter(name, default)
        p = {name: node.get_parameter(name).value for name in PARAMETERS}
        self.params = p
        self.recognition = LiveRecognition(self._settings(p))
        self.monitor = NodeMonitor()
        self.throttle = Throttle()
        self.tf = TransformBuffer()
        self.lock = threading.Lock()
        self.ready = threading.Condition(self.lock)
        self.slot: tuple[Stamped, Stamped] | None = None
        self.arrived = 0.0  # when the pair in the slot arrived (wall clock, seconds)
        self.period = 0.0  # running estimate of the time between pairs, seconds
        self.pairer = StampPairer(float(p["slop"]), int(p["sync_queue_size"]))
        self.store = detection_typestore()
        self._said_distorted = False
        self._subscribe(p)
        self._advertise()
        node.add_on_set_parameters_callback(self._on_parameters)
        self.worker = threading.Thread(target=self._work, name="rgbd_rbf-worker", daemon=True)

    # ------------------------------------------------------------------------ set-up

    @staticmethod
    def _settings(p: dict[str, Any]) -> RecognitionSettings:
        return RecognitionSettings(**{k: p[k] for k in _RECOGNITION})

    def _subscribe(self, p: dict[str, Any]) -> None:
        ros = self.ros
        reliability = _check_choice("reliability", p["reliability"], ("reliable", "best_effort"))
        sensor = ros.qos(int(p["queue_size"]), reliable=reliability == "reliable")
        color_topic, color_type = _transport("color/image", p["color_transport"], "compressed")
        depth_topic, depth_type = _transport("depth/image", p["depth_transport"], "compressedDepth")
        self.camera = CameraInput(
            ros.resolved(depth_topic), ros.resolved(color_topic),
            ros.resolved("depth/camera_info"), float(p["depth_units_per_metre"]),
        )  # fmt: skip
        # created in this order, the executor serves a CameraInfo before the images that
        # arrived with it
        self.subscriptions = [
            ros.subscribe_raw(CAMERA_INFO, "depth/camera_info", self._on_info, sensor),
            ros.subscribe_raw(color_type, color_topic, self._on_color(color_type), sensor),
            ros.subscribe_raw(depth_type, depth_topic, self._on_depth(depth_type), sensor),
            ros.subscribe_raw(TF_MESSAGE, "/tf", self._on_tf(False), ros.qos(100)),
            ros.subscribe_raw(
                TF_MESSAGE, "/tf_static", self._on_tf(True), ros.qos(100, latched=True)
            ),
        ]

    def _advertise(self) -> None:
        ros = self.ros
        self.pub_detections = ros.publisher(DETECTIONS, "detections", ros.qos(10))
        self.pub_markers = ros.publisher(MARKERS, "markers", ros.qos(10))
        self.pub_diagnostics = ros.publisher(DIAGNOSTIC_ARRAY, "/diagnostics", ros.qos(10))
        self.timer = ros.node.create_timer(1.0, self._report)

    # ------------------------------------------------------------------------ callbacks

    def warn(self, topic: str, kind: str, err: BaseException) -> None:
        """Log a bad message once per topic and kind every few seconds; count it."""
        self.monitor.rejected()
        if self.throttle.allow((topic, kind)):
            self.ros.node.get_logger().warning(f"skipped: {err}")

    def _on_depth(self, msgtype: str) -> Any:
        gaps = SequenceGaps()

        def callback(raw: bytes, info: dict[str, Any]) -> None:
            missed = gaps.add(info.get("publication_sequence_number"))
            if missed:  # overwritten in the queue of depth 1 while the node was busy
                with self.lock:
                    self.monitor.received(missed)
                    self.monitor.dropped(missed)
            try:
                stamped = self.camera.stamped(raw, msgtype, "depth", _received(info))
            except InputError as err:
                self.warn(self.camera.topics["depth"], "decode", err)
                return
            self._offer(self.pairer.add_depth(stamped))

        return callback

    def _on_color(self, msgtype: str) -> Any:
        def callback(raw: bytes, info: dict[str, Any]) -> None:
            try:
                stamped = self.camera.stamped(raw, msgtype, "color", _received(info))
            except InputError as err:
                self.warn(self.camera.topics["color"], "decode", err)
                return
            self._offer(self.pairer.add_color(stamped))

        return callback

    def _on_info(self, raw: bytes) -> None:
        try:
            self.camera.set_info(raw)
        except InputError as err:
            self.warn(self.camera.topics["info"], "camera_info", err)
            return
        if self.camera.distorted and not self._said_distorted:  # once: it stays so
            self._said_distorted = True
            self.ros.node.get_logger().warning(
                f"{self.camera.topics['info']}: non-zero distortion D; the images are read as "
                "undistorted (pinhole K): remap the driver's rectified / aligned topics"
            )

    def _on_tf(self, static: bool) -> Any:
        def callback(raw: bytes) -> None:
            topic = "/tf_static" if static else "/tf"
            try:
                msg = decode(raw, TF_MESSAGE, topic)
                with self.lock:
                    self.tf.add_message(msg, static=static)
            except InputError as err:
                self.warn(topic, "tf", err)

        return callback

    def _offer(self, pair: tuple[Stamped, Stamped] | None) -> None:
        """Put a new pair in the slot; a pair still waiting there is dropped."""
        if pair is None:
            return
        # the pair is whole when its later image arrived (DDS's time; now when unknown)
        now = max(pair[0].received_ns, pair[1].received_ns) / 1e9 or time.time()
        with self.lock:
            self.monitor.received()
            if self.slot is not None:
                self.monitor.dropped()
            if self.arrived:
                gap = min(max(now - self.arrived, 0.0), 1.0)
                self.period = gap if not self.period else 0.9 * self.period + 0.1 * gap
            self.slot, self.arrived = pair, now
            self.ready.notify()

    def _on_parameters(self, params: Sequence[Any]) -> Any:
        from rcl_interfaces.msg import SetParametersResult

        changed = {p.name: p.value for p in params}
        fixed = sorted(set(changed) & set(_READ_ONLY))
        if fixed:
            return SetParametersResult(
                successful=False, reason=f"{fixed} are read at start only: restart the node"
            )
        proposed = {**self.params, **changed}
        recognition = self.recognition
        if set(changed) & set(_RECOGNITION):  # a new model, tracker and recognizer, swapped
            try:
                recognition = LiveRecognition(self._settings(proposed))
            except (RGBDRBFError, OSError, ValueError, TypeError) as err:
                self.ros.node.get_logger().error(f"parameters {sorted(changed)} refused: {err}")
                return SetParametersResult(successful=False, reason=str(err))
        with self.lock:
            self.recognition, self.params = recognition, proposed
        self.ros.node.get_logger().info(f"parameters {sorted(changed)} in force")
        return SetParametersResult(successful=True)

    def _report(self) -> None:
        figures = self.monitor.figures()
        figures["unpaired_depth_images"] = self.pairer.unpaired
        msg = diagnostic_array(time.time_ns(), self.ros.node.get_name(), figures)
        self.pub_diagnostics.publish(self._bytes(msg))

    # ------------------------------------------------------------------------ worker

    def _bytes(self, msg: Any) -> bytes:
        return bytes(self.store.serialize_cdr(msg, msg.__msgtype__))

    def _take(self) -> tuple[tuple[Stamped, Stamped], LiveRecognition] | None:
        """Return the next pair to answer (a fresh one) and the recognition in force.

        A pair that waited in the slot longer than ``max_age`` while the pipeline was busy is
        stale: the worker waits up to one input period (at most 0.2 s) for a newer one, which
        replaces it (the old one is counted as dropped); if none comes, it answers the old one.
        Latency then stays near the pipeline's own time, at the cost of a little idle time.
        """
        with self.ready:
            while self.slot is None:
                if self.ros.stop.is_set():
                    return None
                self.ready.wait(timeout=0.1)
            stale = self.slot
            if time.time() - self.arrived > float(self.params["max_age"]):
                deadline = time.monotonic() + min(self.period or 0.2, 0.2)
                while self.slot is stale and not self.ros.stop.is_set():
                    left = deadline - time.monotonic()
                    if left <= 0:
                        break
                    self.ready.wait(timeout=left)
            pair, self.slot = self.slot, None
            if pair is None:  # only at shutdown
                return None
            return pair, self.recognition

    def _work(self) -> None:
        while not self.ros.stop.is_set():
            taken = self._take()
            if taken is None:
                return
            (depth, color), recognition = taken
            try:
                self._answer(depth, color, recognition)
            except InputError as err:
                self.warn(self.camera.topics["depth"], _kind(err), err)

    def _answer(self, depth: Stamped, color: Stamped, recognition: LiveRecognition) -> None:
        # a driver's first CameraInfo may come a moment after its first images
        self._wait_for(lambda: self.camera.intrinsics is not None)
        started = time.perf_counter()
        frame = frame_of(self.camera, depth, color)
        header = FrameHeader(depth.stamp_ns, depth.frame_id)
        fixed = recognition.settings.fixed_frame
        if fixed:
            header = FrameHeader(depth.stamp_ns, depth.frame_id, self._pose(fixed, depth), fixed)
        _, detections, markers = recognition.step(frame, header)
        self.pub_detections.publish(self._bytes(detections))
        self.pub_markers.publish(self._bytes(markers))
        self.monitor.published(
            (time.time_ns() - depth.stamp_ns) / 1e9, time.perf_counter() - started
        )

    def _wait_for(self, ready: Any) -> None:
        deadline = time.monotonic() + float(self.params["tf_timeout"])
        while not ready() and time.monotonic() < deadline and not self.ros.stop.is_set():
            time.sleep(0.005)

    def _pose(self, fixed: str, depth: Stamped) -> Any:
        """``cam2world`` at the image's stamp, waiting up to ``tf_timeout`` for /tf to come."""
        deadline = time.monotonic() + float(self.params["tf_timeout"])
        while True:
            try:
                with self.lock:
                    return self.tf.lookup(fixed, depth.frame_id, depth.stamp_ns)
            except InputError as err:
                if time.monotonic() >= deadline or self.ros.stop.is_set():
                    raise InputError(f"/tf: {err}") from err
            time.sleep(0.005)

    def run(self) -> None:
        """Start the worker and spin until SIGINT / SIGTERM."""
        self.worker.start()
        self.ros.spin()
        self.ros.stop.set()
        with self.ready:
            self.ready.notify_all()
        self.worker.join(timeout=0.8)


def _received(info: dict[str, Any]) -> int:
    """When DDS received a message (wall clock, ns), 0 when the middleware does not say."""
    return int(info.get("received_timestamp") or 0)


def _kind(err: InputError) -> str:
    """Return a problem's kind for throttling: the topic and the first words of its message."""
    return " ".join(str(err).split()[:3])


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise InputError(f"parameter {name!r} must be one of {list(choices)}; got {value!r}")
    return value


def _transport(base: str, transport: str, compressed: str) -> tuple[str, str]:
    if transport == "raw":
        return base, IMAGE
    if transport == compressed:
        return f"{base}/{compressed}", COMPRESSED_IMAGE
    raise InputError(f"transport of {base} must be 'raw' or {compressed!r}; got {transport!r}")


def run_node(model: str, ros_args: Sequence[str]) -> int:
    """Run the node ``rgbd_rbf`` until SIGINT / SIGTERM; return 0.

    ``model`` is the default of the ``model`` parameter (``--ros-args -p model:=M`` wins).
    """
    ros = Ros(NODE_NAME, ros_args)
    try:
        node = RecognizerNode(ros, model)
        ros.node.get_logger().info(
            f"recognizing {node.camera.topics['depth']} + {node.camera.topics['color']} with "
            f"{node.params['model']}; publishing {ros.resolved('detections')}"
        )
        node.run()
    finally:
        ros.close()
    return 0
