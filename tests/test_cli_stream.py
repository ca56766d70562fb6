"""``rgbd-rbf stream`` (module rgbd_rbf.cli.stream), driven through its own subparser."""

import argparse
import json

import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.cli import stream
from rgbd_rbf.cli._common import add_common
from rgbd_rbf.datasets import DEFAULT_SETTINGS
from rgbd_rbf.errors import InputError
from rgbd_rbf.io import CameraIntrinsics, PointCloud, write_pcd
from rgbd_rbf.models.persistence import save_model


def _parser():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    stream.register(sub)
    for action in sub.choices.values():
        add_common(action)
    return parser


@pytest.fixture
def files(tmp_path):
    from rgbd_rbf.geometry import backproject

    depth = np.full((60, 80), 1.0, np.float32)
    depth[20:35, 30:50] = 0.8
    xyz = backproject(depth, CameraIntrinsics(100.0, 100.0, 39.5, 29.5))
    rgb = np.full((60, 80, 3), 90, np.uint8)
    frames = []
    for k in range(2):
        frames.append(tmp_path / f"f{k}.pcd")
        write_pcd(frames[-1], PointCloud(xyz=xyz, rgb=rgb), data="binary")
    rng = np.random.default_rng(0)
    model = tmp_path / "model.npz"
    clf = RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)
    save_model(clf, model, settings=DEFAULT_SETTINGS)
    return model, frames


def test_stream_prints_one_json_line_per_frame_and_the_summary(files, capsys):
    model, frames = files
    args = _parser().parse_args(["stream", str(model), *map(str, frames), "--json",
                                 "--min-size", "50"])  # fmt: skip
    assert args.func(args) == 0
    out, err = capsys.readouterr()
    lines = [json.loads(line) for line in out.splitlines()]
    assert [line["input"] for line in lines] == [str(f) for f in frames]
    assert all(len(line["objects"]) == 1 for line in lines)
    assert "2 frames" in err and "plane reused on 1" in err


def test_stream_names_the_frame_that_fails(files, tmp_path):
    model, frames = files
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"")
    args = _parser().parse_args(["stream", str(model), str(frames[0]), str(bad)])
    with pytest.raises(InputError, match=r"bad\.png: a stream file must be \.pcd or \.ply"):
        args.func(args)
