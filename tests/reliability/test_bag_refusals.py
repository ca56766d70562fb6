"""``watch`` on recordings that give no frame, or a damaged one: one line naming bag and topic.

Each recording is written with rosbags' own writer from a synthetic scene (a table and a box
at 1 m), then damaged as a faulty driver or a cut recording would: colour never near the
depth, an image with no data, a row ``step`` shorter than a row, a size of 100,000²
pixels, a CameraInfo with K = 0, a CameraInfo or an image that changes size alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from _cli import assert_refused, run, scene_xyz, small_model, snapshot

from _bag_writer import ROS_TOPICS, RawFrame, write_bag, write_images

H, W = 480, 640
K = (525.0, 525.0, 319.5, 239.5)
T0 = 1_000_000_000
DEPTH_MM = (scene_xyz(H, W)[..., 2] * 1000).astype(np.uint16)
COLOUR = np.full((H, W, 3), 128, np.uint8)


@pytest.fixture
def model_file(tmp_path: Path) -> Path:
    return small_model(tmp_path / "m.npz")


def _watch(bag: Path, model_file: Path, capsys, *extra: object):
    before = snapshot(bag, model_file)
    result = run(["watch", bag, "-m", model_file, "-q", *extra], capsys)
    assert snapshot(bag, model_file) == before
    return result


@pytest.mark.parametrize("storage", ["ros1", "mcap"])
def test_depth_and_colour_that_never_pair_say_why(tmp_path, model_file, capsys, storage):
    pytest.importorskip("rosbags")
    frames = [RawFrame(T0 + k * 33_333_333, DEPTH_MM, COLOUR) for k in range(3)]
    name = "late.bag" if storage == "ros1" else "late"
    bag = write_bag(tmp_path / name, frames, storage=storage, camera_k=K,
                    color_offset_ns=500_000_000)  # fmt: skip
    record, rrd = tmp_path / "out", tmp_path / "out.rrd"
    result = _watch(bag, model_file, capsys, "--record", record, "--rerun", rrd)
    line = assert_refused(
        result, 2, bag, ROS_TOPICS["depth"], ROS_TOPICS["color"], problem="within ±20 ms"
    )
    assert "--tolerance" in line and "3 depth and 3 colour image(s)" in line, line
    assert "the nearest 433 ms apart" in line, line  # 1.5 s − 1.067 s
    assert result.out == ""  # no "0 frames" summary as if the recording were empty
    assert not record.exists() and not rrd.exists()  # no empty outputs left behind
    # the tolerance the message points to is the fix
    ok = run(["watch", bag, "-m", model_file, "-q", "--tolerance", "0.6"], capsys)
    assert ok.code == 0, ok.err
    assert any(line.startswith("3 frames in") for line in ok.out.splitlines()), ok.out


def test_colour_topic_without_images_is_named(tmp_path, model_file, capsys):
    bag = write_images(tmp_path / "nocolour.bag", [(T0, DEPTH_MM, None)], [(T0, K, H, W)])
    result = _watch(bag, model_file, capsys)
    assert_refused(result, 2, bag, ROS_TOPICS["color"], problem="holds no message")


def _zero_length(_k: int, msg) -> None:
    msg.data = np.zeros(0, np.uint8)


def _short_step(_k: int, msg) -> None:
    msg.step = 10


def _huge(_k: int, msg) -> None:
    msg.height, msg.width, msg.step = 100_000, 100_000, 200_000


@pytest.mark.parametrize(
    ("damage", "problem"),
    [
        (_zero_length, "got step 1280 and 0 bytes"),
        (_short_step, "got step 10 and 614400 bytes"),
        (_huge, "16UC1 image of 100000×100000 needs"),
    ],
    ids=["zero-length data", "short step", "huge size"],
)
def test_damaged_depth_image_names_bag_topic_and_stamp(
    tmp_path, model_file, capsys, damage, problem
):
    bag = write_images(tmp_path / "damaged.bag", [(T0, DEPTH_MM, COLOUR)], [(T0 - 1, K, H, W)],
                       damage=damage)  # fmt: skip
    result = _watch(bag, model_file, capsys)
    line = assert_refused(result, 2, bag, ROS_TOPICS["depth"], problem=problem)
    assert "at t=1.000000 s" in line, line


def test_camera_info_with_k_zero_is_named(tmp_path, model_file, capsys):
    bag = write_images(tmp_path / "k0.bag", [(T0, DEPTH_MM, COLOUR)], [(T0 - 1, (0.0,) * 4, H, W)])
    result = _watch(bag, model_file, capsys)
    assert_refused(result, 2, bag, ROS_TOPICS["info"], problem="fx must be a finite number > 0")


HALF = (K[0] / 2, K[1] / 2, 159.5, 119.5)


@pytest.mark.parametrize(
    ("infos", "sizes", "said"),
    [
        # the CameraInfo says 320 × 240 from 1.5 s on; the images stay 640 × 480
        ([(T0 - 1, K, H, W), (T0 + T0 // 2, HALF, H // 2, W // 2)], [1, 1, 1],
         "is 640 × 480 (W × H) but the CameraInfo in force on /camera/depth/camera_info "
         "describes 320 × 240"),
        # the images shrink to 320 × 240 after the first; the CameraInfo stays 640 × 480
        ([(T0 - 1, K, H, W)], [1, 2, 2],
         "is 320 × 240 (W × H) but the CameraInfo in force on /camera/depth/camera_info "
         "describes 640 × 480"),
    ],
    ids=["CameraInfo resized", "images resized"],
)  # fmt: skip
def test_image_and_camera_info_changing_size_apart_are_refused(
    tmp_path, model_file, capsys, infos, sizes, said
):
    images = [
        (T0 * (k + 1), DEPTH_MM[::s, ::s].copy(), COLOUR[::s, ::s].copy())
        for k, s in enumerate(sizes)
    ]
    bag = write_images(tmp_path / "resized.bag", images, infos)
    result = _watch(bag, model_file, capsys)
    assert result.out.startswith("t=1.000000: ")  # the first frame was recognized
    line = assert_refused(result, 2, bag, ROS_TOPICS["depth"], problem=said)
    assert "at t=2.000000 s" in line, line
