"""Open3D / numpy interop: round trips exact, with real Open3D when installed and a fake one."""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.interop import (
    cloud_from_numpy,
    cloud_to_numpy,
    frame_from_open3d,
    frame_to_open3d,
    from_open3d,
    to_open3d,
)
from rgbd_rbf.io import KINECT_V1, CameraIntrinsics, PointCloud, RGBDFrame, read_pcd


def _fake_open3d() -> types.ModuleType:
    """The few Open3D names interop uses, on plain numpy (Open3D's conventions)."""

    class FakeCloud:
        def __init__(self):
            self.points = np.zeros((0, 3))
            self.colors = np.zeros((0, 3))

    class RGBDImage:
        @staticmethod
        def create_from_color_and_depth(color, depth, **kw):
            assert kw["depth_scale"] == 1.0 and kw["convert_rgb_to_intensity"] is False
            return types.SimpleNamespace(color=color, depth=depth)

    class Pinhole:
        def __init__(self, w, h, fx, fy, cx, cy):
            self.width, self.height, self.k = w, h, (fx, fy, cx, cy)

        def get_focal_length(self):
            return self.k[:2]

        def get_principal_point(self):
            return self.k[2:]

    fake = types.ModuleType("open3d")
    fake.geometry = types.SimpleNamespace(
        PointCloud=FakeCloud, Image=lambda a: np.array(a), RGBDImage=RGBDImage
    )
    fake.utility = types.SimpleNamespace(Vector3dVector=lambda a: np.array(a, dtype=np.float64))
    fake.camera = types.SimpleNamespace(PinholeCameraIntrinsic=Pinhole)
    return fake


@pytest.fixture(params=["fake", "open3d"])
def o3d(request, monkeypatch):
    if request.param == "fake":
        monkeypatch.setitem(sys.modules, "open3d", _fake_open3d())
        return sys.modules["open3d"]
    return pytest.importorskip("open3d")


def _cloud():
    rng = np.random.default_rng(0)
    xyz = rng.normal(size=(4, 5, 3)).astype(np.float32)
    xyz[0, 0] = np.nan
    rgb = rng.integers(0, 256, size=(4, 5, 3), dtype=np.uint8)
    return PointCloud(xyz, rgb)


def test_cloud_round_trip_is_exact(o3d):
    cloud = _cloud()
    pcd = to_open3d(cloud)
    assert len(np.asarray(pcd.points)) == 19  # the NaN point is dropped
    back = from_open3d(pcd)
    points, colors = cloud_to_numpy(cloud)
    np.testing.assert_array_equal(back.xyz, points)
    np.testing.assert_array_equal(back.rgb, colors)


def test_real_pcd_round_trip(o3d, test_data):
    path = next(iter(sorted((test_data / "pcd").glob("*.pcd"))))
    cloud = read_pcd(path)
    back = from_open3d(to_open3d(cloud))
    points, colors = cloud_to_numpy(cloud)
    np.testing.assert_array_equal(back.xyz, points)
    if colors is not None:
        np.testing.assert_array_equal(back.rgb, colors)


def test_array_without_colour(o3d):
    back = from_open3d(to_open3d(np.array([[0.0, 0.0, 1.0], [1.0, 2.0, 3.0]])))
    assert back.rgb is None and back.xyz.tolist() == [[0, 0, 1], [1, 2, 3]]


def test_frame_round_trip_is_exact(o3d):
    depth = np.linspace(0.5, 3.0, 48, dtype=np.float32).reshape(6, 8)
    depth[2, 3] = np.nan
    color = np.arange(6 * 8 * 3, dtype=np.uint8).reshape(6, 8, 3)
    cam = CameraIntrinsics(570.3, 570.3, 3.5, 2.5, 8, 6)
    back = frame_from_open3d(*frame_to_open3d(RGBDFrame(depth, color, cam)))
    np.testing.assert_array_equal(back.depth, depth)
    np.testing.assert_array_equal(back.color, color)
    assert back.intrinsics == cam


def test_frame_without_colour_gets_black(o3d):
    rgbd, _ = frame_to_open3d(RGBDFrame(np.ones((480, 640), np.float32), None, KINECT_V1))
    assert not np.asarray(rgbd.color).any()


def test_frame_from_open3d_refuses_intensity_and_integer_depth():
    pin = types.SimpleNamespace(width=2, height=1)
    gray = types.SimpleNamespace(depth=np.ones((1, 2), np.float32), color=np.ones((1, 2)))
    with pytest.raises(InputError, match=r"convert_rgb_to_intensity=False"):
        frame_from_open3d(gray, pin)
    mm = types.SimpleNamespace(depth=np.ones((1, 2), np.uint16), color=np.ones((1, 2, 3)))
    with pytest.raises(InputError, match=r"depth must be float metres; got uint16"):
        frame_from_open3d(mm, pin)


def test_numpy_helpers():
    cloud = cloud_from_numpy(np.zeros((2, 3)), np.array([[0.0, 1.0, 0.5], [1, 1, 1]]))
    assert cloud.rgb.tolist() == [[0, 255, 128], [255, 255, 255]]
    with pytest.raises(InputError, match=r"floats in \[0, 1\]"):
        cloud_from_numpy(np.zeros((1, 3)), [[0.0, 2.0, 0.0]])


def test_missing_open3d_names_the_package(monkeypatch):
    monkeypatch.setitem(sys.modules, "open3d", None)  # import open3d -> ImportError
    with pytest.raises(ImportError, match=r"pip install open3d"):
        to_open3d(np.zeros((1, 3)))


def test_frame_to_open3d_refuses_a_cloud_frame():
    from rgbd_rbf.io import Frame

    cloud = Frame(xyz=np.ones((2, 3, 3), np.float32))
    with pytest.raises(InputError, match=r"frame_to_open3d takes a depth frame .* to_open3d"):
        frame_to_open3d(cloud)
