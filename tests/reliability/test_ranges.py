"""Numbers out of any physical range are refused in one line, before they overflow.

Intrinsics of 1e308 or 1e-308 pixels, a bag camera whose K says 1e300, and options such as
``--max-gap 1e300`` or ``--limit -1`` were accepted (exit 0, numpy warnings, no regions).
Also: what the CLI prints stays on one line whatever a file name or a label holds.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from _cli import assert_refused, organized_pcd, run, scene_xyz, small_model


@pytest.fixture(scope="module")
def frame(tmp_path_factory):
    return organized_pcd(tmp_path_factory.mktemp("frame") / "frame.pcd")


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    return small_model(tmp_path_factory.mktemp("model") / "m.npz")


@pytest.mark.parametrize("fx", [1e308, 1e-308, 0.5])
def test_intrinsics_out_of_range(tmp_path, capsys, fx):
    from PIL import Image

    depth = tmp_path / "d.png"
    Image.fromarray(np.full((480, 640), 900, np.uint16)).save(depth)
    cam = tmp_path / "cam.json"
    cam.write_text(json.dumps({"fx": fx, "fy": 525.0, "cx": 319.5, "cy": 239.5}))
    result = run(["segment", depth, "--intrinsics", cam, "-o", tmp_path / "out"], capsys)
    assert_refused(result, 2, cam, problem="fx must lie in [1, 1e+06] pixels")
    assert not (tmp_path / "out").exists()


def test_bag_camera_info_out_of_range(tmp_path, model, capsys):
    pytest.importorskip("rosbags")
    from _bag_writer import ROS_TOPICS, RawFrame, write_bag

    depth = (scene_xyz(48, 64)[..., 2] * 1000).astype(np.uint16)
    frames = [RawFrame(0, depth, np.zeros((48, 64, 3), np.uint8))]
    bag = write_bag(tmp_path / "b.bag", frames, camera_k=(1e300, 1e300, 31.5, 23.5))
    result = run(["watch", bag, "-m", model, "-q"], capsys)
    assert_refused(result, 2, bag, ROS_TOPICS["info"], problem="must lie in [1, 1e+06] pixels")


@pytest.mark.parametrize(
    ("option", "value", "problem"),
    [
        ("--max-gap", "1e300", "max_gap must lie in (0, 100] m"),
        ("--max-gap", "0", "max_gap must lie in (0, 100] m"),
        ("--min-size", "0", "min_size must be an integer in"),
        ("--limit", "-1", "limit must be an integer in"),
        ("--gate", "inf", "gate must lie in (0, 1000] m"),
        ("--max-missed", "-3", "max_missed must be an integer in"),
        ("--tolerance", "x", "expected a number; got 'x'"),
    ],
)
def test_watch_option_out_of_range(frame, model, capsys, option, value, problem):
    result = run(["watch", frame.parent, "-m", model, option, value], capsys)
    assert_refused(result, 2, f"argument {option}", problem=problem)


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "M.csv", "-o", "m.npz", "--sigma-coef", "0"],
        ["sweep", "M.csv", "-o", "out", "--coef-num", "0"],
        ["sweep", "M.csv", "-o", "out", "--coef-max", "-1"],
        ["evaluate", "m.npz", "M.csv", "--fuse-views", "0"],
        ["manifest", ".", "--layout", "mosd", "-o", "m.csv", "--seed", "-1"],
        ["segment", "f.pcd", "-o", "out", "--max-gap", "nan"],
    ],
    ids=lambda argv: f"{argv[0]}{argv[-2]}",
)
def test_option_out_of_range_is_blamed_on_the_option(tmp_path, capsys, argv):
    result = run(argv, capsys)  # refused while parsing: the files are never looked at
    assert_refused(result, 2, f"argument {argv[-2]}", problem="must")


def test_a_file_name_with_a_newline_gives_one_line(tmp_path, model, capsys):
    odd = tmp_path / "two\nlines.pcd"
    odd.write_bytes(b"not a pcd")
    result = run(["classify", model, odd], capsys)
    line = assert_refused(result, 2, "two\\nlines.pcd")
    assert "\n" not in line


def test_labels_with_control_characters_are_escaped(tmp_path, frame, capsys):
    from rgbd_rbf import RBFSetClassifier, save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    x = np.random.default_rng(0).normal(size=(20, 12))
    fitted = RBFSetClassifier().fit(x, ["cup\nevil", "mug\u202elive"] * 10)
    odd = save_model(fitted, tmp_path / "o", settings=DEFAULT_SETTINGS)
    # the region classified whatever the learned background score makes of the synthetic box
    result = run(["classify", odd, frame, "--background", "keep"], capsys)
    assert result.code == 0, result.err
    assert "\u202e" not in result.out
    assert "cup\\nevil" in result.out and "mug\\u202elive" in result.out, result.out
    assert all(line.startswith(("  region", str(frame))) for line in result.out.splitlines())
