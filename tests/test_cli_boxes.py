"""Centroid and 3-D box in metres in ``classify --json`` and in ``segment``'s regions.json."""

from __future__ import annotations

import json

import numpy as np

from rgbd_rbf.cli import main
from rgbd_rbf.datasets import load_sample_manifest


def _scene():
    folder = load_sample_manifest().path.parent
    depth = sorted(folder.rglob("*_depth.png"))[0]
    return depth, depth.with_name(depth.name.replace("_depth.png", ".png"))


def _check_box(centroid, box):
    size, centre = np.array(box["size"]), np.array(box["center"])
    q = np.array(box["orientation_xyzw"])
    assert np.isclose(np.linalg.norm(q), 1, atol=1e-5) and q[3] >= 0
    assert (size >= 0).all() and size.max() < 3.0
    # the centroid lies inside its box (in the box frame, within the half sizes)
    from rgbd_rbf.geometry.quaternions import quaternion_to_matrix

    local = quaternion_to_matrix(q).T @ (np.array(centroid) - centre)
    assert (np.abs(local) <= size / 2 + 1e-4).all()


def test_classify_json_has_centroid_and_box(sample_model_path, capsys):
    depth, color = _scene()
    args = ["classify", str(sample_model_path), str(depth), "--intrinsics", "uw", "--json"]
    if color.is_file():
        args += ["--color", str(color)]
    assert main(args) == 0
    objects = json.loads(capsys.readouterr().out)["results"][0]["objects"]
    assert objects
    for obj in objects:
        _check_box(obj["centroid_m"], obj["box_m"])
        assert 0.3 < obj["centroid_m"][2] < 5.0  # metres from a Kinect


def test_regions_json_has_box_in_metres(tmp_path, capsys):
    depth, _ = _scene()
    args = ["segment", str(depth), "--intrinsics", "uw", "-o", str(tmp_path)]
    assert main(args) == 0
    stem = depth.name.split(".")[0]
    regions = json.loads((tmp_path / f"{stem}.regions.json").read_text())["regions"]
    assert regions
    for region in regions:
        assert len(region["box"]) == 4  # the pixel box is still there
        _check_box(region["centroid_m"], region["box_m"])
