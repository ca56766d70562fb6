"""`rgbd_rbf.io.tf`: a tf tree from /tf and /tf_static, looked up at image times."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.geometry.quaternions import pose_matrix
from rgbd_rbf.io import BagPoses, TransformBuffer

S = 1_000_000_000


def _yaw(deg: float) -> list[float]:
    a = np.deg2rad(deg) / 2
    return [0.0, 0.0, np.sin(a), np.cos(a)]


def test_chain_and_interpolation():
    buf = TransformBuffer()
    buf.add("map", "odom", 0, [10.0, 0, 0], _yaw(90), static=True)
    buf.add("odom", "base_link", 0, [0, 0, 0], _yaw(0))
    buf.add("/odom", "base_link", 2 * S, [2.0, 0, 0], _yaw(40))  # leading '/' as ROS 1 writes
    buf.add("base_link", "camera", 0, [0, 0, 1.0], _yaw(0), static=True)
    mid = buf.lookup("odom", "camera", S)
    assert np.allclose(mid, pose_matrix([1.0, 0, 1.0], _yaw(20)))  # lerp + slerp halfway
    in_map = buf.lookup("map", "camera", S)
    assert np.allclose(in_map, pose_matrix([10, 0, 0], _yaw(90)) @ mid)
    # the inverse way round, and between two leaves of the tree
    assert np.allclose(buf.lookup("camera", "map", S), np.linalg.inv(in_map))
    assert np.allclose(buf.lookup("camera", "camera", S), np.eye(4))
    assert np.allclose(buf.lookup("odom", "camera", 2 * S), pose_matrix([2, 0, 1], _yaw(40)))


def test_lookup_errors():
    buf = TransformBuffer()
    buf.add("odom", "base_link", S, [0, 0, 0], _yaw(0))
    buf.add("odom", "base_link", 2 * S, [1, 0, 0], _yaw(0))
    with pytest.raises(InputError, match=r"no /tf from 'odom' to 'base_link' at t=3\.000000 s"):
        buf.lookup("odom", "base_link", 3 * S)  # no extrapolation
    with pytest.raises(InputError, match=r"no /tf chain from 'camera' to 'odom'; frames in /tf"):
        buf.lookup("odom", "camera", S)


def test_cache_keeps_a_bounded_history():
    buf = TransformBuffer(cache=1.0)
    for k in range(10_000):
        buf.add("odom", "base_link", k * S // 100, [k / 100, 0, 0], _yaw(0))
    edge = buf.edges["base_link"]
    assert len(edge.stamps) <= 102  # one second at 100 Hz
    assert np.isclose(buf.lookup("odom", "base_link", 9_999 * S // 100)[0, 3], 99.99)


@pytest.mark.shared
@pytest.mark.real
def test_bag_poses_follow_the_images(shared_data, tmp_path):
    pytest.importorskip("rosbags")
    from _bag_writer import desk1_frames, write_bag

    frames = desk1_frames(shared_data)
    poses = [pose_matrix([0.1 * k, 0, 0], _yaw(5 * k)) for k in range(len(frames))]
    bag = write_bag(tmp_path / "b", frames, storage="mcap", poses=poses)
    follower = BagPoses(bag, "odom")
    try:
        for f, pose in zip(frames, poses, strict=True):
            assert np.allclose(follower.cam2world("camera", f.stamp_ns), pose)
    finally:
        follower.close()
    plain = write_bag(tmp_path / "plain", frames, storage="mcap")
    with pytest.raises(InputError, match=r"--fixed-frame odom needs /tf in the bag"):
        BagPoses(plain, "odom")


def test_fixed_frame_needs_a_bag(sample_model_path, tmp_path, capsys):
    from rgbd_rbf.cli import main

    args = ["watch", str(tmp_path), "--model", str(sample_model_path), "--fixed-frame", "odom"]
    assert main(args) == 2
    assert "--fixed-frame needs a bag with /tf, not a folder of frames" in capsys.readouterr().err
