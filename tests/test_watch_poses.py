"""``watch --fixed-frame``: a camera moving with known poses (in /tf) through a real scene.

The recording is made from a real UW desk_1 frame: a virtual camera with the Kinect's
intrinsics turns about its centre by 3° a frame (`_moving_camera.render_turned`), and each
pose is written to ``/tf`` (``odom → base_link`` per frame, ``base_link → camera`` static).
In the camera frame the objects move ≈ 6 cm a frame, more than the 5 cm gate: without the
poses the tracks break; with ``--fixed-frame odom`` every object in view keeps one track, at
its place in odom, with the fused set the static camera gives.

Objects are the regions of ≥ 600 pixels whose centroid stays ≥ 120 px inside the image in
every pose: the small far regions (≤ 600 px at ~1.8 m) split and merge when the image is
resampled, which is the segmentation's doing, not the poses'. The default segmentation also
merges some neighbouring regions of the clutter behind the monitor in one pose and not in the
next; the tracker takes such a region as the objects it holds seen merged, so their tracks
keep every view.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from rgbd_rbf.cli import main

N_FRAMES, STEP_DEG, GATE, MIN_SIZE = 4, 3.0, "0.05", "600"
CAMERA_ON_BASE = np.array([[0, 0, 1, 0.2], [-1, 0, 0, 0], [0, -1, 0, 0.8], [0, 0, 0, 1.0]])


def _odom_poses(n: int) -> list[np.ndarray]:
    """``base_link`` in ``odom``: the robot drove 1 m forward and turned 30° before."""
    a = np.deg2rad(30)
    base = np.eye(4)
    base[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    base[:3, 3] = [1.0, 0.5, 0.0]
    return [base] * n


def _watch(args: list[str], capsys) -> list[dict]:
    # the default segmentation, as a user runs it
    argv = ["watch", *args, "--json", "-q", "--gate", GATE, "--min-size", MIN_SIZE]
    assert main(argv) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines() if line.strip()]


def _in_view(point_cam0: np.ndarray, turns: list[np.ndarray]) -> bool:
    from _bag_writer import UW_K

    fx, fy, cx, cy = UW_K
    for turn in turns:
        q = np.linalg.inv(turn) @ np.r_[point_cam0, 1.0]
        u, v = fx * q[0] / q[2] + cx, fy * q[1] / q[2] + cy
        if not (120 < u < 640 - 120 and 100 < v < 480 - 100):
            return False
    return True


@pytest.fixture(scope="module")
def recordings(shared_data, tmp_path_factory):
    pytest.importorskip("rosbags")
    from _bag_writer import RawFrame, desk1_frames, write_bag
    from _moving_camera import orbit

    tmp = tmp_path_factory.mktemp("moving")
    raw = desk1_frames(shared_data, numbers=(1,))[0]
    frames, turns = orbit(raw, N_FRAMES, STEP_DEG, pivot_z=0.0)
    odom = _odom_poses(N_FRAMES)
    # base_link moves (here: stands) in odom, the camera turns on its mount
    base_poses = [o @ CAMERA_ON_BASE @ t @ np.linalg.inv(CAMERA_ON_BASE) for o, t in zip(
        odom, turns, strict=True)]  # fmt: skip
    moving = write_bag(
        tmp / "moving", frames, storage="mcap", poses=base_poses,
        pose_frames=("odom", "base_link"), frame_id="camera_depth_optical_frame",
        static_tf=[("base_link", "camera_depth_optical_frame", CAMERA_ON_BASE)],
    )  # fmt: skip
    static_frames = [RawFrame(f.stamp_ns, frames[0].depth_mm, frames[0].rgb) for f in frames]
    static = write_bag(tmp / "static", static_frames, storage="mcap")
    cam0_in_odom = odom[0] @ CAMERA_ON_BASE
    return moving, static, turns, cam0_in_odom, frames


def _scene_model(frames, turns, sample_model_path, path):
    """A model whose classes are the scene's objects (so that the sets are not all empty):
    an object is a region of frame 0 in view in every pose, its training views its regions in
    the rendered frames (found at its place through the known poses)."""
    from _bag_writer import UW_K
    from rgbd_rbf import RBFSetClassifier
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.io import CameraIntrinsics, RGBDFrame
    from rgbd_rbf.models.persistence import load_model, save_model
    from rgbd_rbf.recognition.pipeline import recognize

    cam = CameraIntrinsics(*UW_K, 640, 480)
    sample = load_model(sample_model_path)
    views = []
    for raw, turn in zip(frames, turns, strict=True):
        depth = np.where(raw.depth_mm > 0, raw.depth_mm / np.float32(1000), np.nan)
        objs = recognize(RGBDFrame(depth.astype(np.float32), raw.rgb, cam), sample,
                         min_size=int(MIN_SIZE))  # fmt: skip
        views.append([(o.signature, (turn @ np.r_[o.box().centroid, 1])[:3]) for o in objs])
    names = [p for _, p in views[0] if _in_view(p, turns)]
    xs, ys = [], []
    for view in views:
        for sig, where in view:
            distance = [np.linalg.norm(where - p) for p in names]
            if min(distance) < 0.02:
                xs.append(sig)
                ys.append(f"object{int(np.argmin(distance))}")
    # the signatures recognize computed with the default settings: recorded with the model
    save_model(RBFSetClassifier().fit(np.array(xs), np.array(ys)), path, settings=DEFAULT_SETTINGS)
    return path


@pytest.mark.shared
@pytest.mark.real
def test_moving_camera_keeps_one_track_per_object(
    recordings, sample_model_path, capsys, monkeypatch, tmp_path
):
    from rgbd_rbf.features import score

    # the subject is the poses, not which regions are objects: the hand-set background tests
    # leave enough object regions on these frames to count tracks (the shipped score fewer)
    monkeypatch.setattr(score, "DEFAULT_SCORE_FILE", tmp_path / "no_score.npz")
    score.default_background_score.cache_clear()
    try:
        _moving_camera_tracks(recordings, sample_model_path, capsys)
    finally:
        score.default_background_score.cache_clear()  # the shipped score again for the rest


def _moving_camera_tracks(recordings, sample_model_path, capsys):
    moving, static, turns, cam0_in_odom, frames = recordings
    scene = _scene_model(frames, turns, sample_model_path, moving.parent / "scene.npz")
    model = ["--model", str(scene)]
    still = _watch([str(static), *model], capsys)[-1]["summary"]["objects"]
    fixed = _watch([str(moving), *model, "--fixed-frame", "odom"], capsys)
    loose = _watch([str(moving), *model], capsys)[-1]["summary"]["objects"]
    tracks = fixed[-1]["summary"]["objects"]
    positions = np.array([t["position_m"] for t in tracks])
    in_view = [o for o in still if _in_view(np.array(o["position_m"]), turns)]
    assert len(in_view) >= 4 and all(o["views"] == N_FRAMES for o in in_view)
    for obj in in_view:
        where = (cam0_in_odom @ np.r_[obj["position_m"], 1.0])[:3]
        distance = np.linalg.norm(positions - where, axis=1)
        track = tracks[int(distance.argmin())]
        assert distance.min() < 0.035, obj  # placed where the object is in odom
        assert track["views"] == N_FRAMES, obj  # one track, seen in every frame
        assert track["labels"] == obj["labels"]  # fused as with a static camera
    assert sum(bool(o["labels"]) for o in in_view) >= 3  # … and not only empty sets
    # the same recording without the poses: objects of the same regions break into tracks
    full_loose = sum(t["views"] == N_FRAMES for t in loose)
    full_fixed = sum(t["views"] == N_FRAMES for t in tracks)
    assert full_loose < full_fixed - 3
    assert len(loose) > len(tracks)


@pytest.mark.shared
@pytest.mark.real
def test_two_robots_one_set_of_world_objects(recordings, sample_model_path, tmp_path, capsys):
    """The same views split between two recordings (robots a and b, each its own camera and
    base frames, odom shared): ``watch a b --fixed-frame odom`` merges them by stamp into the
    objects one recording gives."""
    from _bag_writer import write_bag

    moving, _, turns, _, frames = recordings
    odom = _odom_poses(N_FRAMES)
    bags = []
    for robot, picks in (("a", (0, 2)), ("b", (1, 3))):
        base_poses = [odom[k] @ CAMERA_ON_BASE @ turns[k] @ np.linalg.inv(CAMERA_ON_BASE)
                      for k in picks]  # fmt: skip
        bags.append(write_bag(
            tmp_path / robot, [frames[k] for k in picks], storage="mcap", poses=base_poses,
            pose_frames=("odom", f"{robot}/base_link"), frame_id=f"{robot}/camera",
            static_tf=[(f"{robot}/base_link", f"{robot}/camera", CAMERA_ON_BASE)],
        ))  # fmt: skip
    scene = _scene_model(frames, turns, sample_model_path, tmp_path / "scene.npz")
    model = ["--model", str(scene), "--fixed-frame", "odom"]
    one = _watch([str(moving), *model], capsys)[-1]["summary"]["objects"]
    docs = _watch([*map(str, bags), *model], capsys)
    two = docs[-1]["summary"]["objects"]
    assert [d["name"] for d in docs[:-1]] == sorted(d["name"] for d in docs[:-1])  # by stamp
    key = sorted((o["views"], tuple(o["labels"]), tuple(np.round(o["position_m"], 3)))
                 for o in one)  # fmt: skip
    assert key == sorted((o["views"], tuple(o["labels"]), tuple(np.round(o["position_m"], 3)))
                         for o in two)  # fmt: skip
