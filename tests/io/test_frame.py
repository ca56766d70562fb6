"""The Frame type, its reader read_frame, and the intrinsics presets (rgbd_rbf.io)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import (
    INTRINSICS_PRESETS,
    KINECT_V1,
    UW_KINECT,
    CameraIntrinsics,
    Frame,
    PointCloud,
    RGBDFrame,
    as_frame,
    read_frame,
    read_pcd,
    read_rgbd,
    resolve_intrinsics,
    write_pcd,
    write_ply,
)
from rgbd_rbf.io.uw import UW_CENTER, UW_FOCAL


def _organized(h=4, w=6, seed=0):
    rng = np.random.default_rng(seed)
    xyz = rng.uniform(0.5, 2.0, size=(h, w, 3)).astype(np.float32)
    xyz[0, 0] = np.nan
    rgb = rng.integers(0, 256, size=(h, w, 3), dtype=np.uint8)
    return PointCloud(xyz, rgb)


# ------------------------------------------------------------------------------- the type


def test_depth_frame_and_cloud_frame():
    depth = np.full((3, 4), 1.25, np.float64)
    frame = Frame(depth, None, CameraIntrinsics(100.0, 100.0, 1.5, 1.0))
    assert frame.xyz is None and frame.depth.dtype == np.float32 and frame.shape == (3, 4)
    assert frame.z is frame.depth
    cloud = _organized()
    cframe = Frame.from_cloud(cloud)
    assert cframe.depth is None and cframe.intrinsics is None and cframe.shape == (4, 6)
    assert cframe.xyz is cloud.xyz and cframe.color is cloud.rgb  # shared, not copied
    np.testing.assert_array_equal(cframe.z, cloud.xyz[..., 2])


def test_a_depth_frame_without_intrinsics_gets_kinect_v1_a_cloud_frame_none():
    assert Frame(np.ones((480, 640), np.float32)).intrinsics is KINECT_V1
    assert Frame(xyz=np.ones((2, 2, 3), np.float32)).intrinsics is None
    cam = CameraIntrinsics(1.0, 1.0, 0.0, 0.0)
    assert Frame.from_cloud(_organized(), cam).intrinsics is cam


def test_rgbdframe_is_the_same_type():
    assert RGBDFrame is Frame
    frame = RGBDFrame(np.ones((2, 3), np.float32), None, CameraIntrinsics(1.0, 1.0, 0.0, 0.0))
    assert isinstance(frame, Frame)


def test_frame_errors():
    with pytest.raises(InputError, match=r"give either depth .* not neither"):
        Frame()
    with pytest.raises(InputError, match=r"give either depth .* not both"):
        Frame(np.ones((2, 2), np.float32), xyz=np.ones((2, 2, 3), np.float32))
    with pytest.raises(InputError, match=r"organized cloud \(H, W, 3\); got points of shape"):
        Frame(xyz=np.ones((5, 3), np.float32))
    with pytest.raises(InputError, match=r"organized cloud .* classify it directly"):
        Frame.from_cloud(PointCloud(np.ones((5, 3), np.float32)))
    with pytest.raises(InputError, match=r"colour image is \(2, 2\) \(H, W\) but depth is"):
        Frame(xyz=np.ones((2, 3, 3), np.float32), color=np.zeros((2, 2, 3), np.uint8))
    with pytest.raises(InputError, match="intrinsics must be a CameraIntrinsics, got dict"):
        Frame(xyz=np.ones((2, 3, 3), np.float32), intrinsics={"fx": 1})  # type: ignore[arg-type]


def test_as_frame():
    frame = Frame(xyz=np.ones((2, 3, 3), np.float32))
    assert as_frame(frame) is frame
    cloud = _organized()
    assert as_frame(cloud).xyz is cloud.xyz
    with pytest.raises(InputError, match=r"PointCloud .* or an RGBDFrame .*; got ndarray"):
        as_frame(np.zeros((2, 2, 3)))  # type: ignore[arg-type]


# ------------------------------------------------------------------------------ presets


def test_presets_hold_the_uw_numbers_once():
    assert INTRINSICS_PRESETS["kinect_v1"] is KINECT_V1
    assert INTRINSICS_PRESETS["uw"] is UW_KINECT
    # io/uw.py back-projects crops with the same camera: centre 1-based there, 0-based here
    assert (UW_KINECT.fx, (UW_KINECT.cx + 1, UW_KINECT.cy + 1)) == (UW_FOCAL, UW_CENTER)
    assert (UW_KINECT.fx, UW_KINECT.fy, UW_KINECT.cx, UW_KINECT.cy) == (570.3, 570.3, 319, 239)
    with pytest.raises(TypeError):
        INTRINSICS_PRESETS["mine"] = KINECT_V1  # type: ignore[index]


def test_resolve_intrinsics(tmp_path):
    cam = CameraIntrinsics(500.0, 501.0, 10.0, 20.0)
    assert resolve_intrinsics(cam) is cam
    assert resolve_intrinsics(None) is KINECT_V1 and resolve_intrinsics("") is KINECT_V1
    assert resolve_intrinsics("UW") is UW_KINECT  # any case, as in a manifest
    (tmp_path / "cam.json").write_text(json.dumps(cam.to_dict()))
    assert resolve_intrinsics(tmp_path / "cam.json") == cam
    assert resolve_intrinsics("cam.json", tmp_path) == cam  # relative to a manifest's folder
    with pytest.raises(FileNotFoundError, match=r"kinect_v2: no such file .* kinect_v1, uw"):
        resolve_intrinsics("kinect_v2")


# ------------------------------------------------------------------------------- reader


def test_read_frame_of_clouds_is_read_pcd(tmp_path):
    cloud = _organized()
    write_pcd(tmp_path / "f.PCD", cloud, data="binary")
    frame = read_frame(tmp_path / "f.PCD")
    assert isinstance(frame, Frame) and frame.depth is None
    np.testing.assert_array_equal(frame.xyz, cloud.xyz)
    np.testing.assert_array_equal(frame.color, cloud.rgb)
    cam = CameraIntrinsics(5.0, 5.0, 2.5, 1.5)  # recorded on the frame, checked against it
    assert read_frame(tmp_path / "f.PCD", intrinsics=cam).intrinsics is cam
    with pytest.raises(InputError, match=r"intrinsics are for \(H, W\) = \(480, 640\)"):
        read_frame(tmp_path / "f.PCD", intrinsics="uw")
    # a PLY file has no pixel grid: it is read (a .ply is a cloud, not a depth image) and
    # refused as a frame, as segmenting it always was
    write_ply(tmp_path / "f.ply", cloud)
    with pytest.raises(InputError, match="organized cloud"):
        read_frame(tmp_path / "f.ply")


def test_read_frame_of_depth_images_is_read_rgbd(tmp_path, test_data):
    images = test_data / "images"
    frame = read_frame(images / "000002-depth.png", None, images / "camera_LOV.json",
                       depth_encoding="ycb")  # fmt: skip
    assert frame.intrinsics is not None and frame.intrinsics.fx == pytest.approx(1066.778)
    same = read_rgbd(images / "000002-depth.png", intrinsics=frame.intrinsics,
                     depth_encoding="ycb")  # fmt: skip
    np.testing.assert_array_equal(frame.depth, same.depth)
    Image.fromarray(np.full((480, 640), 900, np.uint16)).save(tmp_path / "d.png")
    Image.fromarray(np.zeros((480, 640, 3), np.uint8)).save(tmp_path / "c.png")
    frame = read_frame(tmp_path / "d.png", color=tmp_path / "c.png", intrinsics="uw")
    assert frame.intrinsics is UW_KINECT and frame.color.shape == (480, 640, 3)
    assert frame.depth[0, 0] == np.float32(0.9)
    assert read_frame(tmp_path / "d.png").intrinsics is KINECT_V1


def test_read_frame_errors(tmp_path, test_data):
    cloud = _organized()
    write_pcd(tmp_path / "f.pcd", cloud)
    with pytest.raises(InputError, match=r"f\.pcd: a cloud frame carries its own colour"):
        read_frame(tmp_path / "f.pcd", color=tmp_path / "c.png")
    with pytest.raises(InputError, match="organized cloud"):
        read_frame(test_data / "pcd" / "milk_color.pcd")
    with pytest.raises(InputError, match="depth_encoding must be one of"):
        read_frame(test_data / "images" / "TUM_depth.png", depth_encoding="cm")
    with pytest.raises(FileNotFoundError, match="no such file"):
        read_frame(tmp_path / "missing.png")


@pytest.mark.real
@pytest.mark.shared
def test_read_frame_of_the_real_kinect_frame(shared_data):
    path = shared_data / "pcl-test-kinect" / "milk_cartoon_all_small_clorox.pcd"
    frame, cloud = read_frame(path), read_pcd(path)
    assert frame.shape == (480, 640)
    np.testing.assert_array_equal(frame.xyz, cloud.xyz)
    np.testing.assert_array_equal(frame.color, cloud.rgb)
