from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.datasets import (
    LabelledObject,
    ManifestRow,
    load_manifest,
    load_object,
    load_sample_manifest,
    load_samples,
    sample_path,
)
from rgbd_rbf.errors import InputError
from rgbd_rbf.io import PointCloud, read_pcd, write_pcd, write_ply

pytestmark = pytest.mark.real

DESK = sample_path() / "uw-scenes-v1" / "rgbd-dataset" / "desk" / "desk_1"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_uw_crop_row_gives_the_cleaned_object(test_data):
    row = ManifestRow(test_data / "uw" / "banana_1_1_50_crop.png", "banana")
    raw, _ = load_object(row, clean=False)
    points, colors = load_object(row)
    assert points.dtype == np.float64 and colors.dtype == np.uint8
    assert points.shape == colors.shape and points.shape[1] == 3
    # the UW mask holds far background; cleaning drops it (module features.cleaning)
    assert raw[:, 2].max() > 3.0 > 1.0 > points[:, 2].max()
    assert len(points) < len(raw)


def test_object_pcd_in_uw_coords_is_turned_into_the_camera_frame(test_data):
    pcd = test_data / "pcd" / "cap_1_2_61.pcd"
    stored = read_pcd(pcd).xyz.reshape(-1, 3)
    points, _ = load_object(ManifestRow(pcd, "cap", coords="uw"))
    assert len(points) == np.isfinite(stored).all(axis=1).sum()
    # UW clouds: y is depth, z is up; camera frame: z is depth, y is down
    np.testing.assert_allclose(points[:, 2], stored[:, 1], rtol=1e-6)
    np.testing.assert_allclose(points[:, 1], -stored[:, 2], rtol=1e-6)
    assert 0.5 < np.median(points[:, 2]) < 1.0
    as_is, _ = load_object(ManifestRow(pcd, "cap"))
    np.testing.assert_allclose(as_is, stored.astype(np.float64), rtol=1e-6)


def test_object_ply(tmp_path, test_data):
    cloud = read_pcd(test_data / "pcd" / "cap_1_2_61.pcd")
    ply = write_ply(tmp_path / "cap.ply", PointCloud(cloud.xyz, cloud.rgb))
    points, colors = load_object(ManifestRow(ply, "cap"))
    np.testing.assert_array_equal(colors, cloud.rgb.reshape(-1, 3))
    assert points.shape == (cloud.xyz.reshape(-1, 3).shape[0], 3)


def labelled_frame(tmp_path: Path) -> Path:
    """A 4×5 organized cloud: table 1, object parts 20 and 21, object 30, one NaN."""
    xyz = np.zeros((4, 5, 3), np.float32)
    xyz[..., 2] = 1.0
    xyz[0, 0] = np.nan
    label = np.ones((4, 5), np.uint32)
    label[0, :2], label[1, :2], label[3, 3:] = 20, 21, 30
    rgb = np.zeros((4, 5, 3), np.uint8)
    rgb[label == 30] = [255, 0, 0]
    return write_pcd(tmp_path / "frame.pcd", PointCloud(xyz, rgb, {"label": label}))


def test_labelled_frame_takes_the_region_values(tmp_path):
    pcd = labelled_frame(tmp_path)
    points, _ = load_object(ManifestRow(pcd, "box", region="20-29"))
    assert len(points) == 3  # 2 + 2 points of labels 20 and 21, minus the NaN
    points, colors = load_object(ManifestRow(pcd, "box", region="30"))
    assert len(points) == 2 and (colors == [255, 0, 0]).all()
    with pytest.raises(InputError, match="the object is empty"):
        load_object(ManifestRow(pcd, "box", region="40-49"))


def test_depth_frame_box_gives_the_main_region():
    manifest = load_sample_manifest()
    row = next(r for r in manifest if r.view == "desk_1_61" and r.label == "coffee_mug")
    points, colors = load_object(row)
    # a mug is about 10 cm across, 0.8–1.5 m from the camera
    extent = np.percentile(points, 98, axis=0) - np.percentile(points, 2, axis=0)
    assert 0.05 < extent[0] < 0.15
    assert 0.6 < np.median(points[:, 2]) < 1.5
    assert len(points) > 500 and colors.shape == points.shape


def test_box_outside_the_frame_and_empty_box_are_bad_rows(tmp_path):
    depth = np.zeros((480, 640), np.uint16)  # no reading anywhere
    Image.fromarray(depth).save(tmp_path / "f_depth.png")
    Image.fromarray(np.zeros((480, 640, 3), np.uint8)).save(tmp_path / "f.png")
    text = 'path,label,region\nf_depth.png,cup,"box:0,0,10,10"\nf_depth.png,cup,"box:0,0,481,10"\n'
    manifest = load_manifest(write(tmp_path / "m.csv", text), strict=True)
    objects, report = load_samples(manifest)
    assert objects == []
    lines = {p.line: p.message for p in report.problems}
    assert "the object is empty" in lines[2]
    assert "outside the 480×640 frame" in lines[3]
    with pytest.raises(InputError, match=r"m\.csv: line 2: f_depth\.png: the object is empty"):
        load_samples(manifest, strict=True)


def test_intrinsics_json_column(tmp_path):
    from rgbd_rbf.datasets.samples import row_intrinsics
    from rgbd_rbf.io import KINECT_V1, CameraIntrinsics, write_intrinsics

    write_intrinsics(tmp_path / "cam.json", CameraIntrinsics(500.0, 500.0, 319.5, 239.5))
    row = ManifestRow(tmp_path / "d.png", "cup", intrinsics="cam.json")
    assert row_intrinsics(row, tmp_path).fx == 500.0
    assert row_intrinsics(ManifestRow(tmp_path / "d.png", "cup")) == KINECT_V1


def test_load_samples_on_the_sample():
    objects, report = load_samples(load_sample_manifest())
    assert report.n_skipped == 0 and len(objects) == 88
    first = objects[0]
    assert isinstance(first, LabelledObject)
    assert (first.label, first.object, first.split) == ("apple", "apple_1", "train")
    assert first.signature.shape == (12,) and np.isfinite(first.signature).all()
    assert first.signature is first.signature  # computed once
