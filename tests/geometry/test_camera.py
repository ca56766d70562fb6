from types import SimpleNamespace

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.geometry import backproject, backproject_reference
from rgbd_rbf.io import KINECT_V1, CameraIntrinsics

K = SimpleNamespace(fx=500.0, fy=400.0, cx=1.0, cy=0.5)


def test_backproject_follows_the_pinhole_formula_with_zero_based_pixels():
    depth = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], np.float32)
    pts = backproject(depth, K)
    rows, cols = np.mgrid[0:2, 0:3]
    assert pts.dtype == np.float32 and pts.shape == (2, 3, 3)
    np.testing.assert_allclose(pts[..., 0], (cols - 1.0) * depth / 500.0, rtol=1e-6)
    np.testing.assert_allclose(pts[..., 1], (rows - 0.5) * depth / 400.0, rtol=1e-6)
    np.testing.assert_array_equal(pts[..., 2], depth)


def test_backproject_no_reading_is_nan_in_all_coordinates():
    depth = np.array([[np.nan, 0.0, -1.0, 1.0]])
    pts = backproject(depth, K)
    assert np.isnan(pts[0, :3]).all() and np.isfinite(pts[0, 3]).all()
    assert depth[0, 1] == 0.0  # input untouched


def test_backproject_with_the_kinect_preset_centre_pixel():
    depth = np.full((480, 640), 2.0, np.float32)
    pts = backproject(depth, KINECT_V1)
    np.testing.assert_allclose(pts[239, 319], [-0.5 * 2 / 525, -0.5 * 2 / 525, 2.0], rtol=1e-6)


def test_backproject_rejects_intrinsics_of_another_resolution():
    k = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, width=640, height=480)
    with pytest.raises(InputError, match=r"depth is 4×2 but the intrinsics are for 640×480"):
        backproject(np.ones((2, 4)), k)


@pytest.mark.parametrize(
    ("depth", "k", "match"),
    [
        (np.ones((2, 2, 2)), K, r"depth must be a \(H, W\) array"),
        (np.ones((2, 2)), SimpleNamespace(fx=0.0, fy=1.0, cx=0, cy=0), r"intrinsics.fx must be"),
    ],
)
def test_backproject_rejects_bad_input(depth, k, match):
    with pytest.raises(InputError, match=match):
        backproject(depth, k)


# compiled paths against their numpy references


@pytest.mark.real
@pytest.mark.shared
def test_backproject_kernel_equals_the_numpy_reference_on_a_real_depth(shared_data):
    from rgbd_rbf.io import read_pcd

    xyz = read_pcd(shared_data / "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd").xyz
    depth = xyz[..., 2].copy()
    depth[0, :5] = [0.0, -1.0, np.inf, 2.0, np.nan]  # no reading, negative, inf, valid, NaN
    out = np.empty((*depth.shape, 3), np.float32)
    got = backproject(depth, KINECT_V1, out=out)
    assert got is out
    np.testing.assert_array_equal(got, backproject_reference(depth, KINECT_V1))


@pytest.mark.parametrize("shape", [(1, 1), (3, 7), (17, 33)])
def test_backproject_kernel_equals_the_numpy_reference_on_scattered_holes(shape):
    # the branch-free pass selects the products: every kind of no reading, at any pixel
    rng = np.random.default_rng(shape[1])
    depth = rng.uniform(0.3, 4.0, shape).astype(np.float32)
    kinds = np.array([0.0, -0.0, -1.0, np.inf, -np.inf, np.nan, 1e-30], np.float32)
    holes = rng.random(shape) < 0.4
    depth[holes] = rng.choice(kinds, size=int(holes.sum()))
    got = backproject(depth, K)
    with np.errstate(invalid="ignore"):  # inf depth on the centre column: inf · 0
        want = backproject_reference(depth, K)
    assert got.tobytes() == want.tobytes()  # NaN positions and signed zeros too


def test_backproject_rejects_a_wrong_out_buffer():
    k = SimpleNamespace(fx=1.0, fy=1.0, cx=0.0, cy=0.0)
    with pytest.raises(InputError, match=r"out must be a C-contiguous float32 array of shape"):
        backproject(np.ones((2, 2)), k, out=np.empty((2, 2, 3)))
