"""The live node under a 30 Hz camera: latency, rate held on one core, and a long soak.

Run with the ROS environment (``make ros``), niced, on a quiet machine if you have one::

    nice -n 10 .venv-ros/bin/python benchmarks/bench_ros_node.py            # 50,000 frames
    nice -n 10 .venv-ros/bin/python benchmarks/bench_ros_node.py --frames 1800   # a minute

A player in this process (pinned to the second core) publishes the four shipped desk_1 frames
in turn as a driver would — ``depth/image`` 16UC1, ``color/image`` rgb8, ``depth/camera_info``
— at 30 Hz, stamped with the wall clock; ``rgbd-rbf node`` runs as its own process pinned to
one core (``sched_setaffinity``). DDS stays on the loopback (``ROS_AUTOMATIC_DISCOVERY_RANGE=
LOCALHOST``, a random ``ROS_DOMAIN_ID``) with the shipped Fast DDS camera profile.

Figures, per block of 5,000 input frames and overall:

* latency = arrival of ``detections`` here − the input's header stamp (the whole path:
  driver → node → subscriber), p50 / p95;
* the node's own figures from ``/diagnostics``: its time per answered frame (decode,
  recognition, tracking, messages: "the pipeline's own time"), input and output rates, drops;
* the node's resident memory (``/proc/<pid>/status`` VmRSS).

Target (issue): p95 latency ≤ the pipeline's own p95 time per frame + 10 ms, judged per block
(both p95 of the same block; the node's is over its last 300 answers); the 30 Hz input held by
dropping (output rate = what one core allows, no queue: latency does not grow); memory flat
over the soak. Writes ``benchmarks/bench_ros_node.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import random
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rgbd_rbf.datasets import load_sample_manifest, sample_path
from rgbd_rbf.ros import fastdds_profile

HERE = Path(__file__).resolve().parent
DESK = Path("uw-scenes-v1/rgbd-dataset/desk/desk_1")
FRAMES = (25, 29, 61, 65)
UW_K = (570.3, 570.3, 319.0, 239.0)
BLOCK = 5000
MARGIN_MS = 10.0  # the target: p95 latency ≤ the pipeline's own p95 time + this


def _environment() -> dict[str, str]:
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 101))
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
    os.environ.setdefault("RGBD_RBF_KERNELS", "manual")
    return dict(os.environ)


def _train(folder: Path) -> Path:
    model = folder / "model.npz"
    cmd = [sys.executable, "-m", "rgbd_rbf", "train", str(load_sample_manifest().path),
           "-o", str(model), "-q"]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True)
    return model


def _frames() -> list[tuple[np.ndarray, np.ndarray]]:
    from PIL import Image

    folder = sample_path() / DESK
    out = []
    for n in FRAMES:
        depth = np.asarray(Image.open(folder / f"desk_1_{n}_depth.png")).astype(np.uint16)
        rgb = np.asarray(Image.open(folder / f"desk_1_{n}.png").convert("RGB"))
        out.append((depth, rgb))
    return out


class Camera:
    """The player and the observer: publishers of a driver, subscribers of the outputs."""

    def __init__(self, frames: list[tuple[np.ndarray, np.ndarray]]) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile
        from sensor_msgs.msg import CameraInfo, Image
        from vision_msgs.msg import Detection3DArray

        rclpy.init()
        self.rclpy = rclpy
        self.node = rclpy.create_node("rgbd_rbf_bench_camera")
        qos = QoSProfile(depth=1)
        self.pubs = [
            self.node.create_publisher(CameraInfo, "/depth/camera_info", qos),
            self.node.create_publisher(Image, "/color/image", qos),
            self.node.create_publisher(Image, "/depth/image", qos),
        ]
        self.messages = [self._messages(Image, CameraInfo, d, c) for d, c in frames]
        self.latencies: list[float] = []
        self.diagnostics: list[dict[str, str]] = []
        self.node.create_subscription(Detection3DArray, "/detections", self._on_detections, 10)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, 10)

    @staticmethod
    def _messages(image_type, info_type, depth, rgb) -> list:
        fx, fy, cx, cy = UW_K
        info = info_type(height=depth.shape[0], width=depth.shape[1], distortion_model="plumb_bob")
        info.d = [0.0] * 5
        info.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        out = [info]
        for array, encoding in ((rgb, "rgb8"), (depth, "16UC1")):
            msg = image_type(height=array.shape[0], width=array.shape[1], encoding=encoding)
            msg.step = array.strides[0]
            msg.data = np.ascontiguousarray(array).tobytes()
            out.append(msg)
        for msg in out:
            msg.header.frame_id = "camera"
        return out

    def _on_detections(self, msg) -> None:
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        self.latencies.append((time.time_ns() - stamp) / 1e6)

    def _on_diag(self, msg) -> None:
        for status in msg.status:
            if status.name.endswith(": recognizer"):
                self.diagnostics.append({kv.key: kv.value for kv in status.values})

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.rclpy.spin_once(self.node, timeout_sec=left)

    def wait_for_node(self, timeout: float = 120) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if all(p.get_subscription_count() for p in self.pubs):
                return
            self.spin_for(0.05)
        raise SystemExit("the node did not subscribe")

    def publish(self, index: int) -> None:
        ns = time.time_ns()
        sec, nanosec = divmod(ns, 1_000_000_000)
        for pub, msg in zip(self.pubs, self.messages[index % len(self.messages)], strict=True):
            msg.header.stamp.sec, msg.header.stamp.nanosec = sec, nanosec
            pub.publish(msg)


def _rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"p50": float("nan"), "p95": float("nan")}
    p50, p95 = np.percentile(values, [50, 95])
    return {"p50": round(float(p50), 1), "p95": round(float(p95), 1)}


def _block(camera: Camera, node_pid: int, start: int, n_in: int, seconds: float) -> dict:
    diag = camera.diagnostics[-1] if camera.diagnostics else {}
    return {
        "first_frame": start,
        "frames_in": n_in,
        "seconds": round(seconds, 1),
        "answers": len(camera.latencies),
        "output_hz": round(len(camera.latencies) / seconds, 2),
        "latency_ms": _percentiles(camera.latencies),
        "node_pipeline_ms": {
            "p50": float(diag.get("pipeline_p50_ms", "nan")),
            "p95": float(diag.get("pipeline_p95_ms", "nan")),
        },
        "node_dropped_total": int(diag.get("dropped_frames", 0)),
        "rss_mib": round(_rss_mib(node_pid), 1),
    }


def _run(camera: Camera, node_pid: int, n_frames: int, rate: float) -> list[dict]:
    period, blocks = 1.0 / rate, []
    t_start = time.monotonic()
    block_start, block_t0 = 0, t_start
    for i in range(n_frames):
        camera.publish(i)
        camera.spin_for(max(t_start + (i + 1) * period - time.monotonic(), 0.0))
        if (i + 1) % BLOCK == 0 or i + 1 == n_frames:
            now = time.monotonic()
            blocks.append(_block(camera, node_pid, block_start, i + 1 - block_start,
                                 now - block_t0))  # fmt: skip
            print(json.dumps(blocks[-1]), flush=True)
            camera.latencies.clear()
            block_start, block_t0 = i + 1, now
    return blocks


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=50_000)
    p.add_argument("--rate", type=float, default=30.0)
    p.add_argument("--warmup", type=int, default=300, help="frames before the figures start")
    p.add_argument("--out", type=Path, default=HERE / "bench_ros_node.json")
    args = p.parse_args()
    env = _environment()
    os.sched_setaffinity(0, {1})  # the player on the second core, the node on the first
    with tempfile.TemporaryDirectory() as tmp:
        model = _train(Path(tmp))
        node = subprocess.Popen(
            [sys.executable, "-m", "rgbd_rbf", "node", "--model", str(model)],
            env=env, stderr=subprocess.DEVNULL,
            preexec_fn=lambda: os.sched_setaffinity(0, {0}),  # the node on one core
        )  # fmt: skip
        camera = Camera(_frames())
        try:
            camera.wait_for_node()
            _run(camera, node.pid, args.warmup, args.rate)  # compiled code loads, caches warm
            camera.latencies.clear()
            t0 = time.time()
            blocks = _run(camera, node.pid, args.frames, args.rate)
            seconds = time.time() - t0
        finally:
            node.terminate()
            node.wait(timeout=10)
    _write(args, blocks, seconds)
    return 0


def _summary(blocks: list[dict]) -> dict:
    """The target per block (latency p95 against the node's own p95 of the same block)."""
    for b in blocks:
        b["target_latency_p95_ms"] = round(b["node_pipeline_ms"]["p95"] + MARGIN_MS, 1)
        b["target_met"] = bool(b["latency_ms"]["p95"] <= b["target_latency_p95_ms"])
    gaps = [b["latency_ms"]["p50"] - b["node_pipeline_ms"]["p50"] for b in blocks]
    rss = [b["rss_mib"] for b in blocks]
    return {
        "target_margin_ms": MARGIN_MS,
        "n_blocks": len(blocks),
        "blocks_meeting_target": sum(b["target_met"] for b in blocks),
        "latency_minus_own_time_p50_ms_median": round(float(np.median(gaps)), 1),
        "latency_p50_ms_first_last": [
            blocks[0]["latency_ms"]["p50"],
            blocks[-1]["latency_ms"]["p50"],
        ],
        "rss_mib_first_last": [rss[0], rss[-1]],
        "rss_growth_mib": round(rss[-1] - rss[0], 1),
    }


def _write(args: argparse.Namespace, blocks: list[dict], seconds: float) -> None:
    answers = sum(b["answers"] for b in blocks)
    doc = {
        "what": "rgbd-rbf node on one core, fed the shipped desk_1 frames at 30 Hz over DDS",
        "command": "nice -n 10 .venv-ros/bin/python benchmarks/bench_ros_node.py"
        + (f" --frames {args.frames}" if args.frames != 50_000 else ""),
        "input_hz": args.rate,
        "frames_in": args.frames,
        "seconds": round(seconds, 1),
        "answers": answers,
        "output_hz": round(answers / seconds, 2),
        "dropped": blocks[-1]["node_dropped_total"],
        **_summary(blocks),
        "load_average_at_end": [round(v, 2) for v in os.getloadavg()],
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "blocks": blocks,
    }
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({k: v for k, v in doc.items() if k != "blocks"}, indent=1))


if __name__ == "__main__":
    sys.exit(main())
