"""The whole-frame signature kernels against the plain numpy path."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import _ordered, signatures_from_labels
from rgbd_rbf.features.colour import hsv_to_cartesian, rgb_to_hsv
from rgbd_rbf.features.signature import signatures_from_order
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import segment_frame
from rgbd_rbf.segmentation._components import region_order


def _cart_by_table(rgb):
    out = np.empty((len(rgb), 3))
    order = np.arange(len(rgb))
    starts = np.array([0, len(rgb)])
    pts = np.zeros((len(rgb), 3))
    _ordered._ordered_moments(pts, rgb, order, starts, out, *_ordered._hue_tables())
    return out


def test_table_hue_equals_the_trigonometric_conversion():
    rng = np.random.default_rng(0)
    edge = np.array(
        [[0, 0, 0], [255, 255, 255], [128, 128, 128], [255, 0, 0], [0, 255, 0], [0, 0, 255],
         [255, 255, 0], [0, 255, 255], [255, 0, 255], [255, 0, 1], [1, 0, 255], [200, 200, 10]],
        np.uint8,
    )  # fmt: skip
    rgb = np.vstack([edge, rng.integers(0, 256, (100_000, 3)).astype(np.uint8)])
    expected = hsv_to_cartesian(rgb_to_hsv(rgb))
    np.testing.assert_allclose(_cart_by_table(rgb), expected, rtol=0, atol=1e-14)


def test_ordered_signatures_equal_grouped_numpy_on_a_synthetic_frame():
    rng = np.random.default_rng(1)
    xyz = rng.normal(size=(20, 30, 3)) * 0.1 + [0, 0, 1]
    rgb = rng.integers(0, 256, (20, 30, 3)).astype(np.uint8)
    labels = rng.integers(0, 5, (20, 30))
    labels[labels == 3] = 0  # an empty region: NaN row
    fast = signatures_from_labels(xyz, rgb, labels)
    slow = signatures_from_labels(xyz, rgb, labels, engine="numpy")
    assert np.isnan(fast[2]).all() and np.isnan(slow[2]).all()
    np.testing.assert_allclose(fast, slow, rtol=1e-9, atol=1e-12)


def test_a_nan_point_inside_a_region_is_refused():
    xyz = np.zeros((2, 2, 3), np.float32)
    xyz[0, 0, 1] = np.nan
    with pytest.raises(InputError, match="xyz must be finite wherever labels > 0"):
        signatures_from_labels(xyz, np.zeros((2, 2, 3), np.uint8), np.ones((2, 2), int))


def test_gather_regions_lays_out_the_pixels_in_order():
    pts = np.arange(15, dtype=np.float32).reshape(5, 3)
    rgb = np.arange(15, dtype=np.uint8).reshape(5, 3)
    out_p, out_c = np.empty((3, 3), np.float32), np.empty((3, 3), np.uint8)
    _ordered.gather_regions(pts, rgb, np.array([4, 0, 2]), out_p, out_c)
    np.testing.assert_array_equal(out_p, pts[[4, 0, 2]])
    np.testing.assert_array_equal(out_c, rgb[[4, 0, 2]])


@pytest.mark.parametrize("seed", range(3))
def test_gather_regions_copies_stretches_of_consecutive_pixels_exactly(seed):
    # runs of consecutive pixels (a region's rows) of every length, with jumps between them
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(900, 3)).astype(np.float32)
    rgb = rng.integers(0, 256, (900, 3), dtype=np.uint8)
    starts = rng.choice(880, 40)
    order = np.concatenate([np.arange(a, a + rng.integers(1, 20)) for a in starts])
    out_p, out_c = (
        np.full((order.size + 2, 3), -1, np.float32),
        np.zeros((order.size + 2, 3), np.uint8),
    )
    _ordered.gather_regions(pts, rgb, order, out_p, out_c)
    np.testing.assert_array_equal(out_p[: order.size], pts[order])
    np.testing.assert_array_equal(out_c[: order.size], rgb[order])
    assert (out_p[order.size :] == -1).all()  # nothing written past the order


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize(
    "name",
    ["pcl-test-kinect/milk_cartoon_all_small_clorox.pcd", "osd-mosd-pcl/test/test33.pcd"],
)
def test_frame_signatures_equal_the_numpy_reference_on_real_frames(shared_data, name):
    cloud = read_pcd(shared_data / name)
    labels = segment_frame(cloud.xyz).labels
    fast = signatures_from_labels(cloud.xyz, cloud.rgb, labels)
    slow = signatures_from_labels(cloud.xyz, cloud.rgb, labels, engine="numpy")
    assert fast.shape == (labels.max(), 12) and labels.max() >= 1
    np.testing.assert_allclose(fast, slow, rtol=1e-8, atol=1e-12)
    order, starts = region_order(labels.ravel(), int(labels.max()))
    by_order = signatures_from_order(cloud.xyz.reshape(-1, 3), cloud.rgb.reshape(-1, 3), order,
                                     starts, "paper")  # fmt: skip
    np.testing.assert_allclose(by_order[:, :3], slow[:, :3] * 1e3, rtol=1e-8)


def test_compact_hue_tables_hold_the_full_tables_values_bit_for_bit():
    # the table as first written: indexed [n + 255, c], |n| <= c, c clipped to 1 from below
    n = np.arange(-255, 256, dtype=np.float64)[:, None]
    c = np.maximum(np.arange(256, dtype=np.float64), 1.0)[None, :]
    angle = np.pi / 3.0 * (n / c)
    trig, scale = _ordered._hue_tables()
    for chroma in (0, 1, 2, 17, 128, 255):
        at = chroma * chroma + chroma + np.arange(-chroma, chroma + 1)
        rows = np.arange(-chroma, chroma + 1) + 255
        np.testing.assert_array_equal(trig[at, 0], np.cos(angle[rows, chroma]))
        np.testing.assert_array_equal(trig[at, 1], np.sin(angle[rows, chroma]))
    assert trig.shape == (256 * 256, 2)
    v = np.arange(256, dtype=np.float64)
    np.testing.assert_array_equal(scale[:, 0], 1.0 / np.maximum(v, 1.0))
    np.testing.assert_array_equal(scale[:, 1], v / 255.0)
