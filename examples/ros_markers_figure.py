"""Draw the markers ``rgbd-rbf node`` publishes, as RViz would show them over the camera image.

Run in the ROS environment (``make ros``)::

    .venv-ros/bin/pip install -e ".[plot]"   # matplotlib, once
    .venv-ros/bin/python examples/ros_markers_figure.py docs/figures/ros_markers.png

It starts ``rgbd-rbf node`` (a model trained on the shipped sample), publishes one shipped desk
frame as a camera driver would, receives the node's ``markers`` (``MarkerArray``) over DDS —
on the loopback, in a random domain — and draws what they say: each ``CUBE`` box projected
into the image with the camera's intrinsics, in its marker's colour, and each ``TEXT`` label
(the track and its fused label set) at its place. Only the received messages are drawn.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rgbd_rbf.datasets import load_sample_manifest, sample_path
from rgbd_rbf.ros import fastdds_profile

FRAME = sample_path() / "uw-scenes-v1/rgbd-dataset/desk/desk_1/desk_1_25"
K = (570.3, 570.3, 319.0, 239.0)
CUBE, TEXT = 1, 9  # visualization_msgs/Marker types
EDGES = [(a, b) for a in range(8) for b in range(a + 1, 8) if bin(a ^ b).count("1") == 1]


def _quaternion_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _project(points: np.ndarray) -> np.ndarray:
    fx, fy, cx, cy = K
    return np.stack(
        [fx * points[:, 0] / points[:, 2] + cx, fy * points[:, 1] / points[:, 2] + cy], 1
    )


def _corners(marker) -> np.ndarray:
    signs = np.array([[(i >> 2) & 1, (i >> 1) & 1, i & 1] for i in range(8)]) - 0.5
    s, p = marker.scale, marker.pose.position
    local = signs * [s.x, s.y, s.z]
    return local @ _quaternion_matrix(marker.pose.orientation).T + [p.x, p.y, p.z]


def _draw(markers, rgb: np.ndarray, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(rgb)
    for m in markers.markers:
        colour = (m.color.r, m.color.g, m.color.b)
        if m.type == CUBE and m.action == 0:
            uv = _project(_corners(m))
            for a, b in EDGES:
                ax.plot(uv[[a, b], 0], uv[[a, b], 1], color=colour, lw=1.2)
        elif m.type == TEXT and m.action == 0:
            p = m.pose.position
            ((u, v),) = _project(np.array([[p.x, p.y, p.z]]))
            if not (0 <= u < rgb.shape[1] and 0 <= v < rgb.shape[0]):
                continue  # a label above an object at the top of the view
            ax.text(u, v, m.text, color="white", fontsize=6, ha="center", clip_on=True,
                    bbox={"facecolor": colour, "alpha": 0.8, "pad": 1, "lw": 0})  # fmt: skip
    ax.set_xlim(0, rgb.shape[1])
    ax.set_ylim(rgb.shape[0], 0)
    ax.set_axis_off()
    fig.savefig(out, dpi=100)
    from PIL import Image

    with Image.open(out) as image:  # a palette PNG: a small file in the repository
        small = image.convert("RGB").quantize(colors=96)
    small.save(out, optimize=True)


def main(out: Path) -> int:
    import rclpy
    from PIL import Image
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import CameraInfo
    from sensor_msgs.msg import Image as ImageMsg
    from visualization_msgs.msg import MarkerArray

    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                      ROS_DOMAIN_ID=str(random.randint(1, 101)),
                      FASTRTPS_DEFAULT_PROFILES_FILE=str(fastdds_profile()))  # fmt: skip
    depth = np.asarray(Image.open(f"{FRAME}_depth.png")).astype(np.uint16)
    rgb = np.asarray(Image.open(f"{FRAME}.png").convert("RGB"))
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "model.npz"
        subprocess.run([sys.executable, "-m", "rgbd_rbf", "train", str(load_sample_manifest().path),
                        "-o", str(model), "-q"], check=True, capture_output=True)  # fmt: skip
        node = subprocess.Popen([sys.executable, "-m", "rgbd_rbf", "node", "--model", str(model)])
        rclpy.init()
        me = rclpy.create_node("rgbd_rbf_markers_figure")
        got: list = []
        me.create_subscription(MarkerArray, "/markers", got.append, 10)
        pubs = [me.create_publisher(t, name, QoSProfile(depth=1)) for t, name in (
            (CameraInfo, "/depth/camera_info"), (ImageMsg, "/color/image"),
            (ImageMsg, "/depth/image"))]  # fmt: skip
        try:
            while not all(p.get_subscription_count() for p in pubs) or not me.count_publishers(
                "/markers"
            ):
                rclpy.spin_once(me, timeout_sec=0.1)
            rclpy.spin_once(me, timeout_sec=0.5)
            info = CameraInfo(height=480, width=640, distortion_model="plumb_bob")
            info.d, info.k = [0.0] * 5, [K[0], 0.0, K[2], 0.0, K[1], K[3], 0.0, 0.0, 1.0]
            colour = ImageMsg(height=480, width=640, encoding="rgb8", step=1920, data=rgb.tobytes())
            deep = ImageMsg(
                height=480, width=640, encoding="16UC1", step=1280, data=depth.tobytes()
            )
            sec, nanosec = divmod(time.time_ns(), 1_000_000_000)
            for msg, pub in zip((info, colour, deep), pubs, strict=True):
                msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
                msg.header.frame_id = "camera"
                pub.publish(msg)
            end = time.monotonic() + 120
            while not got and time.monotonic() < end:
                rclpy.spin_once(me, timeout_sec=0.1)
        finally:
            node.terminate()
            node.wait(timeout=10)
    if not got:
        print("no markers received", file=sys.stderr)
        return 1
    _draw(got[0], rgb, out)
    print(f"{out}: {sum(m.type == CUBE for m in got[0].markers)} boxes drawn")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1] if len(sys.argv) > 1 else "ros_markers.png")))
