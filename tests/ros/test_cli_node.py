"""``rgbd-rbf node`` / ``fuse-node`` where rclpy is missing: one line naming ``make ros``."""

from __future__ import annotations

import importlib.util

import pytest

from rgbd_rbf.cli import main


@pytest.mark.skipif(importlib.util.find_spec("rclpy") is not None, reason="rclpy is installed here")
@pytest.mark.parametrize("command", ["node", "fuse-node"])
def test_without_rclpy_one_line_names_make_ros(command, sample_model_path, capsys):
    argv = [command, "--model", str(sample_model_path), "--ros-args", "-p", "gate:=0.2"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("rgbd-rbf: error: ") and "make ros" in err[0]


def test_ros_args_are_not_parsed_as_options(capsys):
    # argparse never sees what follows --ros-args: '-r' is not an option of `node`
    assert main(["node", "--help", "--ros-args", "-r", "a:=b"]) == 0
    assert "--ros-args" in capsys.readouterr().out
