"""Helpers of the tests over real DDS: the observer node, node processes, frames, the player."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
SAMPLE_DESK = Path("uw-scenes-v1/rgbd-dataset/desk/desk_1")
UW_K = [570.3, 570.3, 319.0, 239.0]
SKIP_REASON = "ROS 2 tests over DDS: run `make test-ros` (rclpy and the messages of .venv-ros)"


class Observer:
    """Subscribes to the nodes' outputs and publishes test input, in the test process."""

    def __init__(self, rclpy) -> None:
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("rgbd_rbf_test_observer", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def collect(self, msgtype, topic: str, qos=10) -> list:
        """Every message arriving on ``topic`` from now on, in a list."""
        got: list = []
        self.node.create_subscription(msgtype, topic, got.append, qos)
        return got

    def wait_for_publisher(self, topic: str, timeout: float = 60) -> None:
        """Until a node publishes ``topic`` (discovered), and a moment for the match."""
        assert self.spin_until(lambda: self.node.count_publishers(topic) > 0, timeout), topic
        self.spin_until(lambda: False, 0.5)

    def spin_until(self, done, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(done())

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.rclpy.shutdown(context=self.context)


class NodeProcess:
    """``python -m rgbd_rbf <command> … --ros-args …`` with its stderr kept in a file."""

    def __init__(self, args: list[str], env: dict[str, str], log: Path) -> None:
        self.log = log
        self._err = log.open("w")
        cmd = [sys.executable, "-m", "rgbd_rbf", *args]
        self.proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=self._err)

    def lines(self) -> list[str]:
        self._err.flush()
        return self.log.read_text().splitlines()

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig: int = signal.SIGTERM, timeout: float = 10.0) -> float:
        """Send ``sig``; return the seconds the process took to exit."""
        t0 = time.monotonic()
        self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
                self.proc.wait()
            self._err.close()
        return time.monotonic() - t0


def sample_frame(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(depth_mm (480, 640) uint16, rgb (480, 640, 3) uint8)`` of a shipped desk_1 frame."""
    from PIL import Image

    from rgbd_rbf.datasets import sample_path

    folder = sample_path() / SAMPLE_DESK
    depth = np.asarray(Image.open(folder / f"desk_1_{n}_depth.png")).astype(np.uint16)
    rgb = np.asarray(Image.open(folder / f"desk_1_{n}.png").convert("RGB"))
    return depth, rgb


def turned(depth: np.ndarray, rgb: np.ndarray, degrees: float) -> tuple[np.ndarray, ...]:
    """The frame seen by the camera turned about its vertical axis, and ``cam2cam0``."""
    from _bag_writer import RawFrame
    from _moving_camera import orbit_pose, render_turned

    pose = orbit_pose(degrees, 0.0)
    d, c = render_turned(RawFrame(0, depth, rgb), pose, tuple(UW_K))
    return d, c, pose


def write_frames(path: Path, depth: list, rgb: list, cam2world: list) -> Path:
    np.savez(path, depth_mm=np.stack(depth), rgb=np.stack(rgb), cam2world=np.stack(cam2world))
    return path


def run_player(spec: dict, path: Path, env: dict[str, str], timeout: float = 300) -> list[dict]:
    """Run the player process on ``spec``; return the frames it published."""
    path.write_text(json.dumps(spec))
    done = subprocess.run(
        [sys.executable, str(HERE / "_player.py"), str(path)],
        env=env, capture_output=True, text=True, timeout=timeout, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stdout + done.stderr
    return [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]


def stamp_of(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
