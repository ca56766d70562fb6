"""``rgbd-rbf fuse-node`` over real DDS: two robots see the same desk from two poses.

Two recognizer nodes run in the namespaces ``robot1`` and ``robot2``; the player publishes the
shipped desk_1 frame 25 to robot1 and the same desk seen by a camera turned 8° about its centre
(`_moving_camera.render_turned`, exact) to robot2, each camera's pose in ``map`` on ``/tf``.
The fuse node looks both cameras up in ``map`` and follows the objects there: an object both
robots see is one world object, so the fused array holds one object per physical object — as
many as the union of the two robots' objects, each pair seen at one place counted once.
"""

from __future__ import annotations

import numpy as np
import pytest
from _live import SKIP_REASON, UW_K, run_player, sample_frame, stamp_of, turned, write_frames

pytest.importorskip("rclpy", reason=SKIP_REASON)

TURN_DEG, N_FRAMES, GATE = 8.0, 2, 0.1
ROBOT1_IN_MAP = np.array([[0, 0, 1, 0.2], [-1, 0, 0, 0], [0, -1, 0, 0.8], [0, 0, 0, 1.0]])


@pytest.fixture(scope="module")
def views(tmp_path_factory):
    folder = tmp_path_factory.mktemp("two-robots")
    depth, rgb = sample_frame(25)
    d2, c2, cam2_in_cam1 = turned(depth, rgb, TURN_DEG)
    pose1, pose2 = ROBOT1_IN_MAP, ROBOT1_IN_MAP @ cam2_in_cam1
    one = write_frames(folder / "robot1.npz", [depth] * N_FRAMES, [rgb] * N_FRAMES, [pose1] * 2)
    two = write_frames(folder / "robot2.npz", [d2] * N_FRAMES, [c2] * N_FRAMES, [pose2] * 2)
    return one, two, {"robot1": pose1, "robot2": pose2}


def _world(msg, pose=None) -> list[np.ndarray]:
    """Centres in map of an array's objects of ≥ 8 cm (small fragments split and merge as
    the view turns, which is the segmentation's doing); the robots' arrays are in their camera
    frame, the fused one in map (``pose`` None)."""
    pose = np.eye(4) if pose is None else pose
    return [
        pose[:3, :3] @ [d.bbox.center.position.x, d.bbox.center.position.y,
                        d.bbox.center.position.z] + pose[:3, 3]
        for d in msg.detections if max(d.bbox.size.x, d.bbox.size.y, d.bbox.size.z) >= 0.08
    ]  # fmt: skip


@pytest.fixture(scope="module")
def run(views, sample_model_path, start_node, observer, ros_domain, tmp_path_factory):
    from vision_msgs.msg import Detection3DArray

    one, two, _ = views
    model = str(sample_model_path)
    # every region followed (the background tests are the recognizer's, tested with it), so
    # that the two views share enough objects to count
    for robot in ("robot1", "robot2"):
        start_node(
            ["node", "--model", model, "--ros-args", "-r", f"__ns:=/{robot}",
             "-p", "background:=keep"]
        )  # fmt: skip
    fuser = start_node(
        ["fuse-node", "--model", model, "--ros-args", "-p", "robots:=[robot1,robot2]",
         "-p", "fixed_frame:=map", "-p", f"gate:={GATE}"]
    )  # fmt: skip
    got = {r: observer.collect(Detection3DArray, f"/{r}/detections") for r in ("robot1", "robot2")}
    fused = observer.collect(Detection3DArray, "/detections")
    for topic in ("/robot1/detections", "/robot2/detections", "/detections"):
        observer.wait_for_publisher(topic)
    spec = {
        "k": UW_K, "fixed_frame": "map", "paced": True, "rate": 2.0, "tf_subscribers": 3,
        "streams": [{"ns": "robot1", "frames": str(one)}, {"ns": "robot2", "frames": str(two)}],
    }  # fmt: skip
    sent = run_player(spec, tmp_path_factory.mktemp("player") / "spec.json", ros_domain)
    last = max(f["stamp_ns"] for f in sent)
    observer.spin_until(lambda: any(stamp_of(m) == last for m in fused), 30)
    return fuser, sent, got, fused


def test_every_robot_array_is_fused(run):
    fuser, sent, _, fused = run
    assert len(sent) == 2 * N_FRAMES
    assert {stamp_of(m) for m in fused} == {f["stamp_ns"] for f in sent}
    assert {m.header.frame_id for m in fused} == {"map"}
    assert fuser.alive()


def test_one_world_object_per_physical_object(run, views):
    _, _, got, fused = run
    _, _, poses = views
    one = _world(got["robot1"][-1], poses["robot1"])
    two = _world(got["robot2"][-1], poses["robot2"])
    world = _world(fused[-1])
    # the objects both robots see: each one's nearest in the other view, both ways, within
    # 2 cm — one physical object seen twice
    pairs = []
    for p in one:
        q = min(two, key=lambda q: np.linalg.norm(p - q))
        if np.linalg.norm(p - q) < 0.02 and min(one, key=lambda r: np.linalg.norm(q - r)) is p:
            pairs.append((p, q))
    assert len(pairs) >= 3, "the two views share objects"
    for p, q in pairs:  # one world object where the two robots saw one object
        near = [w for w in world if np.linalg.norm(w - (p + q) / 2) < 0.03]
        assert len(near) == 1, (p, q, near)
    assert len(world) < len(one) + len(two)  # seen twice, kept once
    ids = [d.id for d in fused[-1].detections]
    assert len(set(ids)) == len(ids)  # distinct ids


def test_world_objects_keep_their_ids(run):
    _, _, _, fused = run
    first, last = fused[1], fused[-1]  # after both robots' first arrays, and at the end
    first_ids = {d.id for d in first.detections}
    assert first_ids <= {d.id for d in last.detections}
