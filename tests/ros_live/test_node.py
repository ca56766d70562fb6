"""``rgbd-rbf node`` over real DDS: a player publishes a moving camera's real frames.

The frames are the shipped desk_1 frame 25 seen by a camera that turns about its centre by 6°
a frame (`_moving_camera.render_turned`: exact, no parallax), its pose in ``map`` on ``/tf``.
The node answers each frame once, stamped with the frame's depth header, with the label sets
``rgbd-rbf classify`` gives on the same frames; with ``fixed_frame:=map`` an object keeps its
track while the camera turns (in the camera frame it moves ≈ 15 cm a frame, past the 10 cm
gate: without /tf its track would break).
"""

from __future__ import annotations

import json
import signal

import numpy as np
import pytest
from _live import (
    SKIP_REASON,
    UW_K,
    run_player,
    sample_frame,
    stamp_of,
    turned,
    write_frames,
)

from rgbd_rbf.cli import main

pytest.importorskip("rclpy", reason=SKIP_REASON)

N_FRAMES, STEP_DEG = 4, 6.0
BASE = np.array([[0, 0, 1, 0.2], [-1, 0, 0, 0], [0, -1, 0, 0.8], [0, 0, 0, 1.0]])  # map←cam0


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    """The rendered frames as an .npz for the player and as PNG pairs for classify."""
    from PIL import Image

    folder = tmp_path_factory.mktemp("moving")
    depth0, rgb0 = sample_frame(25)
    depths, rgbs, poses = [], [], []
    for i in range(N_FRAMES):
        d, c, cam2cam0 = turned(depth0, rgb0, i * STEP_DEG)
        depths.append(d)
        rgbs.append(c)
        poses.append(BASE @ cam2cam0)
        Image.fromarray(d).save(folder / f"f{i}_depth.png")
        Image.fromarray(c).save(folder / f"f{i}.png")
    return write_frames(folder / "frames.npz", depths, rgbs, poses), folder, poses


def _classify(model, folder, i, capsys) -> list[list[str]]:
    argv = ["classify", str(model), str(folder / f"f{i}_depth.png"), "--color",
            str(folder / f"f{i}.png"), "--intrinsics", "uw", "--json", "-q",
            "--background", "keep"]  # fmt: skip
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    (result,) = doc["results"]
    # the node follows and reports the object-like regions (background gets no label set)
    return [sorted(obj["labels"]) for obj in result["objects"] if obj["is_object"]]


@pytest.fixture(scope="module")
def run(frames, sample_model_path, start_node, observer, ros_domain, tmp_path_factory):
    """The node with fixed_frame:=map, the player's frames, the detections received."""
    from vision_msgs.msg import Detection3DArray

    npz, _, _ = frames
    # every region classified: the tracks and the sets are the node's, whatever the learned
    # background score makes of these frames (the marks are the recognizer's, tested with it)
    node = start_node(
        ["node", "--model", str(sample_model_path), "--ros-args", "-p", "fixed_frame:=map",
         "-p", "background:=keep"]
    )  # fmt: skip
    got = observer.collect(Detection3DArray, "/detections")
    observer.wait_for_publisher("/detections")
    spec = {
        "k": UW_K, "fixed_frame": "map", "paced": True, "rate": 5.0,
        "streams": [{"ns": "", "frames": str(npz)}],
    }  # fmt: skip
    sent = run_player(spec, tmp_path_factory.mktemp("player") / "spec.json", ros_domain)
    stamps = {f["stamp_ns"] for f in sent}
    observer.spin_until(lambda: stamps <= {stamp_of(m) for m in got}, 30)
    return node, sent, got


def test_one_answer_per_frame_with_the_input_stamp(run):
    node, sent, got = run
    assert len(sent) == N_FRAMES
    assert [stamp_of(m) for m in got] == [f["stamp_ns"] for f in sent]
    assert {m.header.frame_id for m in got} == {"camera"}
    assert node.alive()


def test_label_sets_are_those_of_classify(run, frames, sample_model_path, capsys):
    _, _, got = run
    _, folder, _ = frames
    for i, msg in enumerate(got):
        node_sets = [sorted(r.hypothesis.class_id for r in d.results) for d in msg.detections]
        assert node_sets == _classify(sample_model_path, folder, i, capsys), f"frame {i}"


def test_objects_keep_their_track_in_the_fixed_frame(run, frames):
    _, _, got = run
    _, _, poses = frames

    def world(msg, pose):  # objects ≥ 8 cm: small fragments split and merge as the view turns
        return {
            d.id: pose[:3, :3] @ [d.bbox.center.position.x, d.bbox.center.position.y,
                                  d.bbox.center.position.z] + pose[:3, 3]
            for d in msg.detections if max(d.bbox.size.x, d.bbox.size.y, d.bbox.size.z) >= 0.08
        }  # fmt: skip

    first, last = world(got[0], poses[0]), world(got[-1], poses[-1])
    pairs = _mutual_nearest(first, last, within=0.02)
    assert len(pairs) >= 3, "objects at the same world place in the first and last frame"
    assert all(a == b for a, b in pairs), [
        p for p in pairs if p[0] != p[1]
    ]  # the same place in map → the same track


def _mutual_nearest(a: dict, b: dict, within: float) -> list[tuple[str, str]]:
    def nearest(p, pool):
        return min(pool, key=lambda k: np.linalg.norm(p - pool[k]))

    pairs = []
    for ka, pa in a.items():
        kb = nearest(pa, b)
        if nearest(b[kb], a) == ka and np.linalg.norm(pa - b[kb]) < within:
            pairs.append((ka, kb))
    return pairs


def test_sigterm_stops_the_node_cleanly(run):
    # a node that does not stop is killed after 10 s (exit code -9); how fast it stops under a
    # streaming camera is measured by benchmarks/bench_node_stop.py, not timed here
    node, _, _ = run
    node.stop(signal.SIGTERM)
    assert node.proc.returncode == 0, node.lines()[-5:]
