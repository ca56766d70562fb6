"""Test helper: a camera driver's stand-in that publishes real frames over DDS.

Run as a process: ``python _player.py SPEC.json``. The spec names the frames (an ``.npz`` of
``depth_mm (N, H, W) uint16``, ``rgb (N, H, W, 3) uint8``, ``cam2world (N, 4, 4)``), the
camera matrix, the robot namespace(s), the fixed frame and the pace. Per stream it publishes
what a RealSense or Kinect driver does — ``<ns>/depth/image`` (16UC1 mm), ``<ns>/color/image``
(rgb8), ``<ns>/depth/camera_info`` — stamped with the wall clock, and the camera's pose on
``/tf`` (``fixed_frame → <ns>/camera``) just before each image pair. It waits for the node's
subscriptions before publishing; with ``paced`` it waits for each frame's ``detections`` before
sending the next one (so that a test can ask for an answer per frame on a loaded machine).
Each published frame is printed as a JSON line ``{"ns", "index", "stamp_ns"}``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

# ROS is imported when the player runs (pytest's doctest collection imports this file too)
rclpy = Image = CameraInfo = TFMessage = TransformStamped = Detection3DArray = None


def _import_ros() -> None:
    global rclpy, Image, CameraInfo, TFMessage, TransformStamped, Detection3DArray
    import rclpy as _rclpy
    from geometry_msgs.msg import TransformStamped as _TransformStamped
    from sensor_msgs.msg import CameraInfo as _CameraInfo
    from sensor_msgs.msg import Image as _Image
    from tf2_msgs.msg import TFMessage as _TFMessage
    from vision_msgs.msg import Detection3DArray as _Detection3DArray

    rclpy, Image, CameraInfo, TFMessage = _rclpy, _Image, _CameraInfo, _TFMessage
    TransformStamped, Detection3DArray = _TransformStamped, _Detection3DArray


def _stamp(msg, ns: int, frame_id: str) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    msg.header.frame_id = frame_id


def _image(array: np.ndarray, encoding: str, ns: int, frame_id: str):
    msg = Image()
    _stamp(msg, ns, frame_id)
    msg.height, msg.width = array.shape[:2]
    msg.encoding = encoding
    msg.is_bigendian = 0
    msg.step = array.strides[0]
    msg.data = np.ascontiguousarray(array).tobytes()
    return msg


def _info(k: list[float], shape: tuple[int, int], ns: int, frame_id: str):
    fx, fy, cx, cy = k
    msg = CameraInfo()
    _stamp(msg, ns, frame_id)
    msg.height, msg.width = shape
    msg.distortion_model = "plumb_bob"
    msg.d = [0.0] * 5
    msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    msg.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    msg.p = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return msg


def _tf(pose: np.ndarray, parent: str, child: str, ns: int):
    tr = TransformStamped()
    _stamp(tr, ns, parent)
    tr.child_frame_id = child
    t, q = pose[:3, 3], Rotation.from_matrix(pose[:3, :3]).as_quat()  # x, y, z, w
    tr.transform.translation.x, tr.transform.translation.y, tr.transform.translation.z = map(
        float, t
    )
    r = tr.transform.rotation
    r.x, r.y, r.z, r.w = map(float, q)
    return TFMessage(transforms=[tr])


class Stream:
    """One robot's camera: its publishers, frames and the stamps its node answered."""

    def __init__(self, node, spec: dict, stream: dict) -> None:
        ns = stream["ns"].strip("/")
        self.ns = ns
        self.prefix = f"/{ns}/" if ns else "/"
        self.camera_frame = f"{ns}/camera" if ns else "camera"
        data = np.load(stream["frames"])
        self.depth, self.rgb, self.poses = data["depth_mm"], data["rgb"], data["cam2world"]
        self.k = spec["k"]
        from rclpy.qos import QoSProfile

        qos = QoSProfile(depth=10)
        self.pub_depth = node.create_publisher(Image, f"{self.prefix}depth/image", qos)
        self.pub_color = node.create_publisher(Image, f"{self.prefix}color/image", qos)
        self.pub_info = node.create_publisher(CameraInfo, f"{self.prefix}depth/camera_info", qos)
        self.answered: set[int] = set()
        self.sub = node.create_subscription(
            Detection3DArray, f"{self.prefix}detections", self._on_detections, 10
        )

    def _on_detections(self, msg) -> None:
        self.answered.add(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)

    def ready(self) -> bool:
        pubs = (self.pub_depth, self.pub_color, self.pub_info)
        return all(p.get_subscription_count() > 0 for p in pubs)

    def publish(self, index: int, ns: int, pub_tf, fixed_frame: str) -> None:
        pub_tf.publish(_tf(self.poses[index], fixed_frame, self.camera_frame, ns))
        shape = self.depth.shape[1:]
        self.pub_info.publish(_info(self.k, shape, ns, self.camera_frame))
        self.pub_color.publish(_image(self.rgb[index], "rgb8", ns, self.camera_frame))
        self.pub_depth.publish(_image(self.depth[index], "16UC1", ns, self.camera_frame))


def _spin_until(node, done, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if done():
            return True
        rclpy.spin_once(node, timeout_sec=0.02)
    return done()


def main(spec_path: str) -> int:
    spec = json.loads(Path(spec_path).read_text())
    _import_ros()
    from rclpy.qos import QoSProfile

    rclpy.init()
    node = rclpy.create_node("rgbd_rbf_test_player")
    pub_tf = node.create_publisher(TFMessage, "/tf", QoSProfile(depth=100))
    streams = [Stream(node, spec, s) for s in spec["streams"]]

    def ready() -> bool:  # every topic matched: a message sent before is lost (volatile)
        tf_readers = spec.get("tf_subscribers", 1)  # every node that reads /tf
        return all(s.ready() for s in streams) and pub_tf.get_subscription_count() >= tf_readers

    if not _spin_until(node, ready, spec.get("wait", 60)):
        print(json.dumps({"error": "the node did not subscribe"}), flush=True)
        return 1
    period = 1.0 / spec.get("rate", 10.0)
    n = min(len(s.depth) for s in streams)
    for index in range(n):
        for s in streams:
            ns = time.time_ns()
            s.publish(index, ns, pub_tf, spec["fixed_frame"])
            print(json.dumps({"ns": s.ns, "index": index, "stamp_ns": ns}), flush=True)
            if spec.get("paced"):
                _spin_until(node, lambda s=s, ns=ns: ns in s.answered, spec.get("answer", 60))
        _spin_until(node, lambda: False, period)
    _spin_until(node, lambda: False, spec.get("linger", 0.5))  # let the last messages go out
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
