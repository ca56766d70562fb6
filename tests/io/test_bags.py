"""ROS 1 / ROS 2 (sqlite3, MCAP) / RealSense bags → RGB-D frames, written with rosbags' writers."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("rosbags")

from _bag_writer import REALSENSE_TOPICS, ROS_TOPICS, UW_K, desk1_frames, write_bag
from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import CameraIntrinsics, read_rgbd
from rgbd_rbf.io.bags import bag_topics, image_to_array, read_bag_frames

UW = CameraIntrinsics(*UW_K, 640, 480)
pytestmark = [pytest.mark.shared, pytest.mark.real]


@pytest.fixture(scope="module")
def frames(shared_data):
    return desk1_frames(shared_data)


def _bag_name(tmp_path, storage):
    return tmp_path / ("desk.bag" if storage == "ros1" else f"desk_{storage}")


@pytest.mark.parametrize("storage", ["ros1", "sqlite3", "mcap"])
@pytest.mark.parametrize("color_encoding", ["rgb8", "bgr8"])
def test_bag_frames_are_bit_identical_to_the_pngs(tmp_path, frames, storage, color_encoding):
    bag = write_bag(
        _bag_name(tmp_path, storage), frames, storage=storage, color_encoding=color_encoding
    )
    got = list(read_bag_frames(bag))
    assert [t for t, _ in got] == [f.stamp_ns / 1e9 for f in frames]
    for (_, frame), raw in zip(got, frames, strict=True):
        want = read_rgbd(*raw.paths, intrinsics=UW)
        assert frame.intrinsics == UW
        np.testing.assert_array_equal(frame.depth, want.depth)  # NaN where the PNG has 0
        assert frame.depth.dtype == np.float32
        np.testing.assert_array_equal(frame.color, want.color)


def test_32fc1_depth_in_metres(tmp_path, frames):
    bag = write_bag(tmp_path / "f.bag", frames[:2], depth_encoding="32FC1")
    (_, frame), _ = list(read_bag_frames(bag))
    np.testing.assert_array_equal(frame.depth, read_rgbd(*frames[0].paths).depth)


def test_mcap_storage_file_is_accepted(tmp_path, frames):
    bag = write_bag(tmp_path / "m", frames[:1], storage="mcap")
    (mcap,) = bag.glob("*.mcap")
    assert len(list(read_bag_frames(mcap))) == 1


def test_realsense_layout_and_depth_units(tmp_path, frames):
    bag = write_bag(tmp_path / "rs.bag", frames[:2], topics=REALSENSE_TOPICS, depth_units=0.001)
    topics = bag_topics(bag)
    assert topics.depth == REALSENSE_TOPICS["depth"]
    assert topics.info == REALSENSE_TOPICS["info"]  # the depth sensor's, not the colour's
    assert topics.depth_units == REALSENSE_TOPICS["units"]
    (_, frame), _ = list(read_bag_frames(bag))
    np.testing.assert_array_equal(frame.depth, read_rgbd(*frames[0].paths).depth)


def test_realsense_other_depth_units_scale_the_depth(tmp_path, frames):
    bag = write_bag(tmp_path / "rs.bag", frames[:1], topics=REALSENSE_TOPICS, depth_units=0.0005)
    ((_, frame),) = list(read_bag_frames(bag))
    mm = frames[0].depth_mm
    np.testing.assert_allclose(frame.depth[mm > 0], mm[mm > 0] / 2000.0, rtol=1e-6)


def test_pairing_tolerance(tmp_path, frames):
    bag = write_bag(tmp_path / "late.bag", frames, color_offset_ns=10_000_000)  # 10 ms late
    assert len(list(read_bag_frames(bag, tolerance=0.02))) == 3
    # no colour close enough: the recording gives no frame, and says why
    with pytest.raises(
        InputError,
        match=r"late.bag: no depth image on .* within ±5 ms .*: "
        r"3 depth and 3 colour image\(s\), the nearest 10 ms apart",
    ):
        list(read_bag_frames(bag, tolerance=0.005))


def test_pairing_picks_the_nearest_colour(tmp_path, frames):
    # colour 20 ms late: frame k's colour is 13 ms before frame k+1's depth, 20 ms after its own
    bag = write_bag(tmp_path / "near.bag", frames, color_offset_ns=20_000_000)
    got = list(read_bag_frames(bag, tolerance=0.025))
    np.testing.assert_array_equal(got[0][1].color, frames[0].rgb)
    np.testing.assert_array_equal(got[1][1].color, frames[0].rgb)  # 13 ms beats 20 ms


def test_depth_only_and_given_intrinsics(tmp_path, frames):
    bag = write_bag(tmp_path / "d.bag", frames[:1])
    cam = CameraIntrinsics(500.0, 500.0, 320.0, 240.0)
    ((_, frame),) = list(read_bag_frames(bag, color_topic=False, intrinsics=cam))
    assert frame.color is None and frame.intrinsics == cam


def test_ambiguous_colour_topic_lists_the_candidates(tmp_path, frames):
    bag = write_bag(tmp_path / "two.bag", frames[:1], extra_color_topics=("/other/image",))
    with pytest.raises(
        InputError, match=r"several colour image topics.*color_topic=.*/other/image"
    ):
        list(read_bag_frames(bag))
    got = list(read_bag_frames(bag, color_topic="/other/image"))
    assert len(got) == 1


def test_unknown_topic_is_named(tmp_path, frames):
    bag = write_bag(tmp_path / "t.bag", frames[:1])
    with pytest.raises(InputError, match=r"depth_topic='/nope' is not a depth image topic"):
        bag_topics(bag, depth_topic="/nope")
    with pytest.raises(InputError, match=r"info_topic=False needs intrinsics"):
        list(read_bag_frames(bag, info_topic=False))


def test_no_camera_info(tmp_path, frames):
    topics = {k: v for k, v in ROS_TOPICS.items() if "info" not in k}
    bag = write_bag(tmp_path / "i.bag", frames[:1], topics=topics)
    with pytest.raises(InputError, match=r"no sensor_msgs/CameraInfo topic; pass intrinsics="):
        list(read_bag_frames(bag))
    assert len(list(read_bag_frames(bag, intrinsics=UW))) == 1
    with pytest.raises(InputError, match=r"info_topic='/x' is not a camera-info topic"):
        bag_topics(bag, info_topic="/x")


def test_bad_paths_and_tolerance(tmp_path):
    with pytest.raises(FileNotFoundError):
        bag_topics(tmp_path / "missing.bag")
    (tmp_path / "notes.txt").write_text("hi")
    with pytest.raises(FileFormatError, match=r"expected a ROS 1 bag"):
        bag_topics(tmp_path / "notes.txt")
    (tmp_path / "junk.bag").write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 40)
    with pytest.raises(FileFormatError, match=r"cannot be read as a ROS bag"):
        bag_topics(tmp_path / "junk.bag")
    with pytest.raises(InputError, match=r"tolerance must be a time"):
        next(read_bag_frames(tmp_path / "junk.bag", tolerance=-1))


def test_image_to_array_checks():
    msg = SimpleNamespace(height=2, width=2, encoding="16UC1", is_bigendian=1, step=4,
                          data=np.array([0, 1, 0, 2, 0, 3, 0, 4], np.uint8))  # fmt: skip
    assert image_to_array(msg).tolist() == [[1, 2], [3, 4]]
    with pytest.raises(InputError, match=r"encoding 'yuv422' is not supported"):
        image_to_array(SimpleNamespace(**{**vars(msg), "encoding": "yuv422"}))
    with pytest.raises(InputError, match=r"needs 2 rows of ≥ 4 bytes"):
        image_to_array(SimpleNamespace(**{**vars(msg), "data": np.zeros(3, np.uint8)}))


def test_unregistered_colour_is_refused(tmp_path, frames):
    small = [type(f)(f.stamp_ns, f.depth_mm, f.rgb[::2, ::2].copy()) for f in frames[:1]]
    bag = write_bag(tmp_path / "u.bag", small)
    with pytest.raises(InputError, match=r"not registered.*color_topic=False"):
        list(read_bag_frames(bag))
