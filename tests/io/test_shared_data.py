"""Every PCD, depth and colour image under ``../shared/data`` loads, with plausible values."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.io import KINECT_V1, read_color, read_depth, read_pcd, read_rgbd

pytestmark = [pytest.mark.shared, pytest.mark.real]


def _header_value(path: Path, key: str) -> int:
    head = path.read_bytes()[:2048].decode("ascii", errors="replace")
    return int(re.search(rf"^{key} (\d+)", head, re.MULTILINE).group(1))


def _depth_encoding(path: Path) -> str | None:
    """The encoding of a depth image in ../shared/data (each folder's SOURCE.md), or None."""
    name = path.name
    special = {"TUM_depth.png": "tum", "SUN_depth.png": "sun", "NYU_depth.pgm": "nyu"}
    if name in special:
        return special[name]
    if name.endswith("-depth.png"):
        return "ycb"  # PoseCNN / YCB-Video
    if name.endswith(("_depthcrop.png", "_depth.png", "_depth.tiff")) or (
        "extras_depth_only" in path.parts
    ):
        return "mm"
    return None


def _images(shared_data: Path) -> list[Path]:
    exts = {".png", ".jpg", ".ppm", ".pgm", ".tiff"}
    return sorted(p for p in shared_data.rglob("*") if p.suffix.lower() in exts)


def test_every_pcd_loads_with_header_counts_and_plausible_ranges(shared_data):
    paths = sorted(shared_data.rglob("*.pcd"))
    assert len(paths) >= 84
    for path in paths:
        cloud = read_pcd(path)
        width, height = _header_value(path, "WIDTH"), _header_value(path, "HEIGHT")
        assert cloud.n_points == _header_value(path, "POINTS") == width * height, path
        assert cloud.xyz.shape == ((height, width, 3) if height > 1 else (width, 3)), path
        valid = cloud.xyz[cloud.valid]
        assert len(valid) > 0.1 * cloud.n_points and np.abs(valid).max() < 10.0, path
        # camera frame has depth along z, the UW point clouds along y (their SOURCE notes)
        depth_axis = 1 if "uw-rgbd-object-pcd" in str(path) else 2
        assert valid[:, depth_axis].min() > 0.3 and valid[:, depth_axis].max() < 3.0, path
        assert cloud.rgb is not None or path.name == "milk.pcd", path


def test_mosd_valid_points_match_the_index(shared_data):
    folder = shared_data / "osd-mosd-pcl"
    with (folder / "frames_index.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 57
    for row in rows[::7]:  # every file is loaded by the walk above; the labels on a subset
        cloud = read_pcd(folder / row["file"])
        assert cloud.n_valid == int(row["valid_points"]), row["file"]
        labels = cloud.fields["label"]
        assert labels.shape == (480, 640) and labels.dtype == np.uint32
        n_objects = len(np.unique(labels[labels >= 10] // 10))
        assert n_objects == int(row["n_objects"]), row["file"]


def test_uw_point_clouds_match_the_index(shared_data):
    folder = shared_data / "uw-rgbd-object-pcd-cap1-tp2savi"
    with (folder / "objects_index.csv").open() as f:
        rows = list(csv.DictReader(f))
    for row in rows[::5]:
        cloud = read_pcd(folder / row["file"])
        assert cloud.n_points == int(row["n_points"]), row["file"]
        mean_rgb = [float(v) for v in row["mean_rgb"].split()]
        np.testing.assert_allclose(cloud.rgb.mean(axis=0), mean_rgb, atol=1.0, err_msg=row["file"])


def test_pcl_scene_counts(shared_data):
    cloud = read_pcd(shared_data / "pcl-test-kinect" / "milk_cartoon_all_small_clorox.pcd")
    assert cloud.is_organized and cloud.xyz.shape == (480, 640, 3)
    assert cloud.n_points - cloud.n_valid == 65793  # SOURCE.md: 65,793 NaN points
    z = cloud.xyz[..., 2]
    assert (round(float(np.nanmin(z)), 2), round(float(np.nanmax(z)), 2)) == (0.5, 2.06)


def test_every_depth_and_colour_image_loads(shared_data):
    n_depth = n_colour = 0
    for path in _images(shared_data):
        encoding = _depth_encoding(path)
        if encoding is None:
            image = read_color(path)  # colour crops, frames, and the 1-bit UW masks
            assert image.ndim == 3 and image.shape[2] == 3 and image.dtype == np.uint8
            n_colour += 1
            continue
        depth = read_depth(path, encoding)
        finite = depth[np.isfinite(depth)]
        assert finite.size > 0, path
        assert finite.min() > 0.2 and finite.max() < 10.5, (path, finite.min(), finite.max())
        n_depth += 1
    # 1907 UW depth crops + 300 extras + 49 desk + 5 YCB + TUM/SUN/NYU + TIFF
    assert n_depth >= 2258 and n_colour >= 1906 + 1906 + 49 + 5 + 4


def test_registered_pairs_have_the_same_size(shared_data):
    o3d = shared_data / "open3d-testdata-rgbd"
    pairs = [
        (o3d / "TUM_depth.png", o3d / "TUM_color.png", "tum"),
        (o3d / "SUN_depth.png", o3d / "SUN_color.jpg", "sun"),
        (o3d / "NYU_depth.pgm", o3d / "NYU_color.ppm", "nyu"),
    ]
    tiff = shared_data / "pcl-test-kinect" / "grabber_sequences" / "tiff"
    for depth in tiff.glob("*_depth.tiff"):
        pairs.append((depth, depth.with_name(depth.name.replace("_depth", "_rgb")), "mm"))
    for depth in (shared_data / "posecnn-demo-ycb-objects").glob("*-depth.png"):
        pairs.append((depth, depth.with_name(depth.name.replace("-depth", "-color")), "ycb"))
    desk = shared_data / "uw-rgbd-scenes-v1-desk1-cv2015" / "rgbd-dataset" / "desk" / "desk_1"
    for depth in sorted(desk.glob("*_depth.png"))[::6]:
        pairs.append((depth, depth.with_name(depth.name.replace("_depth", "")), "mm"))
    for depth_path, color_path, encoding in pairs:
        frame = read_rgbd(depth_path, color_path, intrinsics=KINECT_V1, depth_encoding=encoding)
        assert frame.shape == (480, 640) and frame.color.shape == (480, 640, 3)
    assert len(pairs) >= 3 + 1 + 5 + 8


def test_uw_crops_pair_with_their_depth(shared_data):
    crops = sorted((shared_data / "uw-rgbd-object-cv2015").rglob("*_crop.png"))[::50]
    for crop in crops:
        depth = read_depth(crop.with_name(crop.name.replace("_crop", "_depthcrop")), "mm")
        assert read_color(crop).shape[:2] == depth.shape, crop
