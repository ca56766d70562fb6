"""How fast ``rgbd-rbf node`` stops on SIGTERM and SIGINT while a camera streams into it.

Run with the ROS environment (``make ros``)::

    nice -n 10 .venv-ros/bin/python benchmarks/bench_node_stop.py [--runs 5]

Each run starts the node on a model trained on the shipped sample, waits until it subscribes,
publishes the shipped desk_1 frame 25 (``depth/image`` 16UC1, ``color/image`` rgb8,
``depth/camera_info``) at 30 Hz for two seconds, then sends the signal while the frames keep
coming, and times the signal → process exit (wall clock, ``Popen.wait``). Alternately SIGTERM
and SIGINT. DDS stays on the loopback, in a random domain. Target (issue): every stop within
one second, exit code 0. Writes ``benchmarks/bench_node_stop.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rgbd_rbf.datasets import load_sample_manifest, sample_path
from rgbd_rbf.ros import fastdds_profile

HERE = Path(__file__).resolve().parent
FRAME = Path("uw-scenes-v1/rgbd-dataset/desk/desk_1/desk_1_25")
UW_K = (570.3, 570.3, 319.0, 239.0)
TARGET_S = 1.0
STREAM_S = 2.0


def _messages() -> list:
    """CameraInfo, colour and depth messages of the shipped desk frame."""
    from PIL import Image as PILImage
    from sensor_msgs.msg import CameraInfo, Image

    base = sample_path() / FRAME
    depth = np.asarray(PILImage.open(f"{base}_depth.png")).astype(np.uint16)
    rgb = np.asarray(PILImage.open(f"{base}.png").convert("RGB"))
    h, w = depth.shape
    fx, fy, cx, cy = UW_K
    info = CameraInfo(height=h, width=w, distortion_model="plumb_bob")
    info.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    colour = Image(height=h, width=w, encoding="rgb8", step=3 * w, data=rgb.tobytes())
    depth_msg = Image(height=h, width=w, encoding="16UC1", step=2 * w, data=depth.tobytes())
    return [info, colour, depth_msg]


def _stamp(messages: list) -> None:
    sec, nanosec = divmod(time.time_ns(), 1_000_000_000)
    for msg in messages:
        msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
        msg.header.frame_id = "camera"


def _one_stop(rclpy, node_handle, pubs, messages, model: Path, env, sig: int) -> dict:
    proc = subprocess.Popen([sys.executable, "-m", "rgbd_rbf", "node", "--model", str(model)],
                            env=env, stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        end = time.monotonic() + 120
        while not all(p.get_subscription_count() for p in pubs) and time.monotonic() < end:
            rclpy.spin_once(node_handle, timeout_sec=0.05)
        if not all(p.get_subscription_count() for p in pubs):
            raise SystemExit("the node did not subscribe within 120 s")
        sent_until = time.monotonic() + STREAM_S
        signalled = None
        while proc.poll() is None:
            _stamp(messages)
            for pub, msg in zip(pubs, messages, strict=True):
                pub.publish(msg)
            if signalled is None and time.monotonic() >= sent_until:
                signalled = time.monotonic()
                proc.send_signal(sig)
            if signalled is not None and time.monotonic() - signalled > 30:
                break
            rclpy.spin_once(node_handle, timeout_sec=1 / 30)
        code = proc.wait(timeout=30)
        stopped = time.monotonic()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert signalled is not None
    return {"signal": signal.Signals(sig).name, "seconds": round(stopped - signalled, 3),
            "exit_code": code}  # fmt: skip


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=6)
    p.add_argument("--out", type=Path, default=HERE / "bench_node_stop.json")
    args = p.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 101))
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
    import rclpy
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import CameraInfo, Image

    rclpy.init()
    handle = rclpy.create_node("rgbd_rbf_bench_stop_camera")
    qos = QoSProfile(depth=1)
    pubs = [handle.create_publisher(CameraInfo, "/depth/camera_info", qos),
            handle.create_publisher(Image, "/color/image", qos),
            handle.create_publisher(Image, "/depth/image", qos)]  # fmt: skip
    messages = _messages()
    load_before = [round(v, 2) for v in os.getloadavg()]
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "model.npz"
        subprocess.run([sys.executable, "-m", "rgbd_rbf", "train",
                        str(load_sample_manifest().path), "-o", str(model), "-q"],
                       check=True, capture_output=True)  # fmt: skip
        sigs = [signal.SIGTERM, signal.SIGINT]
        runs = [_one_stop(rclpy, handle, pubs, messages, model, dict(os.environ),
                          sigs[i % 2]) for i in range(args.runs)]  # fmt: skip
    handle.destroy_node()
    rclpy.shutdown()
    seconds = [r["seconds"] for r in runs]
    doc = {
        "what": "rgbd-rbf node stopped by SIGTERM / SIGINT while a 30 Hz camera streams into it",
        "command": "nice -n 10 .venv-ros/bin/python benchmarks/bench_node_stop.py"
        + (f" --runs {args.runs}" if args.runs != 6 else ""),
        "target_seconds": TARGET_S,
        "runs": runs,
        "max_seconds": max(seconds),
        "median_seconds": round(float(np.median(seconds)), 3),
        "all_exit_0": all(r["exit_code"] == 0 for r in runs),
        "target_met": max(seconds) <= TARGET_S and all(r["exit_code"] == 0 for r in runs),
        "load_average_before": load_before,
        "load_average_after": [round(v, 2) for v in os.getloadavg()],
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
    }
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
