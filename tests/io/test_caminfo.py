"""io._caminfo: the CameraInfo in force at each frame, when a calibration changes mid-recording."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from rgbd_rbf.io._caminfo import _KEPT, CameraInfos, info_key, one_late
from rgbd_rbf.io._undistort import undistortion

W, H = 640, 480
K_B = (540.0, 541.0, 322.0, 236.0)  # a second calibration of the UW Kinect's (570.3, 319, 239)


def test_the_message_in_force_is_the_latest_at_or_before_the_stamp():
    infos = CameraInfos(None, ["/c"])
    for stamp, name in [(10, "a"), (30, "c"), (20, "b"), (30, "c2")]:  # late; then re-sent
        infos.add("/c", stamp, name)
    assert [infos.at("/c", t) for t in (5, 10, 19, 20, 29, 30, 99)] == [
        "a", "a", "a", "b", "b", "c2", "c2",
    ]  # fmt: skip
    assert infos.at("/c", 15) == "c2"  # time moved on: what was superseded is gone


def test_a_topic_with_no_message_yet_takes_its_first():
    bag = SimpleNamespace(first=lambda topic: f"first of {topic}")
    infos = CameraInfos(bag, ["/c"])
    assert infos.at("/c", 100) == "first of /c"
    infos.add("/c", 200, "later")
    assert infos.at("/c", 150) == "first of /c" and infos.at("/c", 200) == "later"


def test_messages_kept_are_bounded():
    infos = CameraInfos(None, ["/c", "/unused"])
    for stamp in range(10_000):  # one per frame, read by frames (pruned as they go)
        infos.add("/c", stamp, stamp)
        assert infos.at("/c", stamp) == stamp
        infos.add("/unused", stamp, stamp)  # never asked for: bounded all the same
    assert len(infos._kept["/c"]) == 1
    assert len(infos._kept["/unused"]) == _KEPT


def test_one_late():
    made = []

    def items():
        for i in range(3):
            made.append(i)
            yield i

    seen = []
    for item in one_late(items()):
        seen.append((item, len(made)))
    assert seen == [(0, 2), (1, 3), (2, 3)]  # item i is given once item i + 1 is made
    assert list(one_late([])) == []


def test_info_key_tells_calibrations_apart():
    base = dict(k=[570.3, 0, 319, 0, 570.3, 239, 0, 0, 1], d=[0.0] * 5, r=list(np.eye(3).ravel()),
                p=[0.0] * 12, distortion_model="plumb_bob", width=W, height=H)  # fmt: skip
    key = info_key(SimpleNamespace(**base))
    assert key == info_key(SimpleNamespace(**base))
    for field, value in [("d", [0.1, 0, 0, 0, 0]), ("width", 320), ("distortion_model", "x")]:
        assert info_key(SimpleNamespace(**{**base, field: value})) != key
    ros1 = {name.upper() if len(name) == 1 else name: v for name, v in base.items()}
    assert info_key(SimpleNamespace(**ros1)) == key  # ROS 1 spells K, D, R, P


def _frames(shared_data, n: int):
    from _bag_writer import desk1_frames

    (real,) = desk1_frames(shared_data, numbers=(1,))
    from _bag_writer import RawFrame

    return real, [
        RawFrame(real.stamp_ns + i * 33_000_000, real.depth_mm, real.rgb) for i in range(n)
    ]


@pytest.mark.real
@pytest.mark.shared
def test_frames_follow_a_calibration_that_changes(shared_data, tmp_path):
    """A CameraInfo per frame (realsense-ros's way, written after its image), the calibration
    changed at frame 3: frames 0–2 are read with the first, frames 3–5 with the second, and
    an unchanged CameraInfo costs no new map."""
    from _bag_writer import write_bag
    from rgbd_rbf.io import read_bag_stamped

    _, frames = _frames(shared_data, 6)
    d = (0.1, -0.2, 0.0, 0.0, 0.0)
    bag = write_bag(tmp_path / "recal", frames, storage="mcap", distortion=d,
                    info_every_frame=True, info_changes={3: {"camera_k": K_B}})  # fmt: skip
    undistortion.cache_clear()
    read = list(read_bag_stamped(bag))
    cams = [(f.intrinsics.fx, f.intrinsics.cy) for _, _, f in read]
    assert cams == [(570.3, 239.0)] * 3 + [(540.0, 236.0)] * 3
    assert undistortion.cache_info().misses == 2  # one map per calibration, not per frame
    # depth alone: each image is read before the CameraInfo written after it, yet frame 3
    # gets the new calibration (the reader looks one frame ahead)
    alone = [f.intrinsics.fx for _, _, f in read_bag_stamped(bag, color_topic=False)]
    assert alone == [570.3] * 3 + [540.0] * 3
    assert [stamp for stamp, _, _ in read] == [f.stamp_ns for f in frames]
    # the frames read with the second calibration are undistorted with it
    from rgbd_rbf.io._undistort import undistortion as make

    second = make("plumb_bob", d, (540.0, 0, 322.0, 0, 541.0, 236.0, 0, 0, 1),
                  tuple(np.eye(3).ravel()), (0.0,) * 12, W, H)  # fmt: skip
    depth = frames[4].depth_mm.astype(np.float32) / np.float32(1000)
    depth[frames[4].depth_mm == 0] = np.nan
    expected = second.apply(depth, np.nan)
    np.testing.assert_array_equal(read[4][2].depth, expected)


@pytest.mark.real
@pytest.mark.shared
def test_colour_camera_calibration_followed_when_aligning(shared_data, tmp_path):
    """Colour from its own camera (frame ``rgb``, identity /tf_static): both cameras
    recalibrated at frame 2 stay aligned pixel for pixel; either recalibrated alone, the
    alignment is off from frame 2 (each camera's CameraInfo in force is used)."""
    from test_undistort import _near_original

    from _bag_writer import write_bag
    from rgbd_rbf.io import read_bag_frames

    real, frames = _frames(shared_data, 4)
    tf = [("camera", "rgb", np.eye(4))]
    both = write_bag(tmp_path / "both", frames, storage="mcap", color_frame_id="rgb",
                     static_tf=tf, info_changes={2: {"camera_k": K_B}})  # fmt: skip
    for _, frame in list(read_bag_frames(both)):
        coloured = np.isfinite(frame.depth) & (frame.color.sum(axis=-1) > 0)
        assert _near_original(frame.color, real.rgb)[coloured].mean() > 0.99
    # one camera recalibrated, the other not: the images no longer meet after the change,
    # which shows each camera's CameraInfo in force is the one used
    for name in ("info", "color_info"):
        change = {2: {"camera_k": K_B, "topics": (name,)}}
        one = write_bag(tmp_path / name, frames, storage="mcap", color_frame_id="rgb",
                        static_tf=tf, info_changes=change)  # fmt: skip
        for i, (_, frame) in enumerate(read_bag_frames(one)):
            coloured = np.isfinite(frame.depth) & (frame.color.sum(axis=-1) > 0)
            near = _near_original(frame.color, real.rgb)[coloured].mean()
            assert near > 0.99 if i < 2 else near < 0.5, (name, i, near)
