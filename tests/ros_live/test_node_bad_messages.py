"""``rgbd-rbf node`` given bad messages: it stays up, says so once, and answers the next frame.

Each case sends its bad message three times within a second, waits a second, then sends a
good frame (the shipped desk_1 frame 25): the node logs one line naming the topic and the
problem (the warning is throttled per topic and problem), and answers the good frame.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from _live import SKIP_REASON, UW_K, sample_frame, stamp_of

pytest.importorskip("rclpy", reason=SKIP_REASON)

REPEATS = 3


class Camera:
    """Publishes raw or compressed images and CameraInfo from the test process."""

    def __init__(self, observer, compressed: bool) -> None:
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import CameraInfo, CompressedImage, Image
        from vision_msgs.msg import Detection3DArray

        self.Image, self.CompressedImage, self.CameraInfo = Image, CompressedImage, CameraInfo
        node, qos = observer.node, QoSProfile(depth=10)
        self.observer = observer
        self.compressed = compressed
        color = "/color/image/compressed" if compressed else "/color/image"
        self.pub_color = node.create_publisher(CompressedImage if compressed else Image, color, qos)
        self.pub_depth = node.create_publisher(Image, "/depth/image", qos)
        self.pub_info = node.create_publisher(CameraInfo, "/depth/camera_info", qos)
        self.answers = observer.collect(Detection3DArray, "/detections")
        self.depth, self.rgb = sample_frame(25)

    def wait_for_node(self) -> None:
        pubs = (self.pub_color, self.pub_depth, self.pub_info)
        assert self.observer.spin_until(
            lambda: all(p.get_subscription_count() for p in pubs), 60
        ), "the node did not subscribe"

    def _stamp(self, msg, ns: int) -> None:
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        msg.header.frame_id = "camera"

    def info(self, ns: int, shape=(480, 640)) -> None:
        fx, fy, cx, cy = UW_K
        msg = self.CameraInfo(height=shape[0], width=shape[1], distortion_model="plumb_bob")
        msg.d = [0.0] * 5
        msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        self._stamp(msg, ns)
        self.pub_info.publish(msg)

    def image(self, pub, array: np.ndarray, encoding: str, ns: int) -> None:
        msg = self.Image(height=array.shape[0], width=array.shape[1], encoding=encoding)
        msg.step = array.strides[0]
        msg.data = np.ascontiguousarray(array).tobytes()
        self._stamp(msg, ns)
        pub.publish(msg)

    def color(self, ns: int, data: bytes | None = None) -> None:
        if not self.compressed:
            self.image(self.pub_color, self.rgb, "rgb8", ns)
            return
        if data is None:
            import io

            from PIL import Image

            buf = io.BytesIO()
            Image.fromarray(self.rgb).save(buf, format="PNG")
            data = buf.getvalue()
        msg = self.CompressedImage(format="rgb8; png compressed rgb8", data=data)
        self._stamp(msg, ns)
        self.pub_color.publish(msg)

    def good_frame(self) -> int:
        ns = time.time_ns()
        self.info(ns)
        self.color(ns)
        self.image(self.pub_depth, self.depth, "16UC1", ns)
        return ns

    def answered(self, ns: int, timeout: float = 60) -> bool:
        return self.observer.spin_until(lambda: ns in {stamp_of(m) for m in self.answers}, timeout)


def _send(camera: Camera, bad) -> None:
    for _ in range(REPEATS):
        bad(time.time_ns())
        camera.observer.spin_until(lambda: False, 0.2)
    # past the node's wait for a late CameraInfo or /tf (tf_timeout, 0.5 s)
    camera.observer.spin_until(lambda: False, 1.0)


def _check(node, camera: Camera, bad, words: tuple[str, ...]) -> None:
    before = len(node.lines())
    _send(camera, bad)
    assert camera.answered(camera.good_frame()), "the good frame after the bad ones"
    assert node.alive()
    lines = [line for line in node.lines()[before:] if "skipped:" in line]
    assert len(lines) == 1, lines
    assert all(w in lines[0] for w in words), lines[0]


@pytest.fixture(scope="module")
def raw_node(sample_model_path, start_node, observer):
    node = start_node(["node", "--model", str(sample_model_path)])
    camera = Camera(observer, compressed=False)
    camera.wait_for_node()
    return node, camera


def test_missing_camera_info(raw_node):
    node, cam = raw_node

    def bad(ns):  # depth + colour before any CameraInfo
        cam.color(ns)
        cam.image(cam.pub_depth, cam.depth, "16UC1", ns)

    _check(node, cam, bad, ("/depth/image", "no CameraInfo"))


def test_wrong_depth_encoding(raw_node):
    node, cam = raw_node

    def bad(ns):
        cam.color(ns)
        cam.image(cam.pub_depth, (cam.depth // 16).astype(np.uint8), "mono8", ns)

    _check(node, cam, bad, ("/depth/image", "mono8"))


def test_size_disagreeing_with_camera_info(raw_node):
    node, cam = raw_node

    def bad(ns):
        cam.info(ns, shape=(240, 320))
        cam.color(ns)
        cam.image(cam.pub_depth, cam.depth, "16UC1", ns)

    _check(node, cam, bad, ("/depth/image", "640×480", "320×240"))


def test_all_nan_depth(raw_node):
    node, cam = raw_node

    def bad(ns):
        cam.info(ns)
        cam.color(ns)
        cam.image(cam.pub_depth, np.full(cam.depth.shape, np.nan, np.float32), "32FC1", ns)

    _check(node, cam, bad, ("/depth/image", "no valid depth"))


def test_broken_compressed_image(sample_model_path, start_node, observer, raw_node):
    raw_node[0].stop()  # one node on these topics at a time
    node = start_node(
        ["node", "--model", str(sample_model_path), "--ros-args", "-p",
         "color_transport:=compressed"]
    )  # fmt: skip
    cam = Camera(observer, compressed=True)
    cam.wait_for_node()

    def bad(ns):
        cam.info(ns)
        cam.color(ns, data=b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 4)
        cam.image(cam.pub_depth, cam.depth, "16UC1", ns)

    _check(node, cam, bad, ("/color/image/compressed", "cannot decode"))
