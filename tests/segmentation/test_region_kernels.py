"""`label_seeds` and `label_leftovers` label components as `label_components` does."""

import numpy as np
import pytest

from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation._components import label_components
from rgbd_rbf.segmentation._region_kernels import label_leftovers, label_seeds

GAP = np.float32(0.01)


def _reference(xyz, ok, labels, n):
    """What `segment_convex` did before: label the mask ``ok & (labels == 0)``, add ``n``."""
    left = np.empty(labels.shape, np.int32)
    parent = np.empty(labels.size + 1, np.int32)
    k = label_components(xyz, ok & (labels == 0), True, GAP, False, False, 1, -1, left, parent)
    return np.where(left > 0, left + n, labels), k


def _leftovers(xyz, ok, labels, n):
    out = labels.copy()
    queue = np.empty(labels.size, np.int64)
    k = label_leftovers(xyz.reshape(-1), ok.ravel(), out.ravel(), labels.shape[1], GAP, n, queue)
    return out, k


def test_leftovers_on_a_small_grid():
    xyz = np.zeros((4, 6, 3), np.float32)
    xyz[..., 0] = np.arange(6) * 0.001
    xyz[:, 3, 2] = 1.0  # a wall of far points parts the rows' left and right halves
    ok = np.ones((4, 6), bool)
    ok[0, 0] = False
    labels = np.zeros((4, 6), np.int32)
    labels[3, 4:] = 1  # already labelled: stays as it is
    got, k = _leftovers(xyz, ok, labels, 1)
    want, k_want = _reference(xyz, ok, labels, 1)
    assert k == k_want == 3 and np.array_equal(got, want)
    assert got[0, 0] == 0 and got[3, 5] == 1


@pytest.mark.parametrize(
    "name", ["osd-mosd-pcl/test/test0.pcd", "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd"]
)
def test_leftovers_equal_label_components_on_real_frames(shared_data, name):
    xyz = np.ascontiguousarray(read_pcd(shared_data / name).xyz, dtype=np.float32)
    ok = np.isfinite(xyz).all(axis=2)
    rng = np.random.default_rng(5)
    labels = np.where(rng.random(ok.shape) < 0.5, rng.integers(1, 4, ok.shape), 0).astype(np.int32)
    got, k = _leftovers(xyz, ok, labels, 3)
    want, k_want = _reference(xyz, ok, labels, 3)
    assert k == k_want > 100
    assert np.array_equal(got, want)


def _seeds(xyz, mask, min_size):
    labels = np.full(mask.shape, 7, np.int32)  # written whole
    queue = np.empty(mask.size, np.int64)
    k = label_seeds(
        xyz.reshape(-1), mask.ravel(), labels.ravel(), mask.shape[1], GAP, min_size, queue
    )
    return labels, k


def _seeds_reference(xyz, mask, min_size):
    labels = np.empty(mask.shape, np.int32)
    parent = np.empty(mask.size + 1, np.int32)
    k = label_components(xyz, mask, True, GAP, False, False, min_size, -1, labels, parent)
    return labels, k


@pytest.mark.parametrize("min_size", [1, 3, 50])
def test_seeds_equal_label_components_with_the_size_filter(shared_data, min_size):
    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl/test/test0.pcd").xyz)
    mask = np.isfinite(xyz).all(axis=2) & (
        np.random.default_rng(min_size).random(xyz.shape[:2]) < 0.6
    )
    got, k = _seeds(xyz, mask, min_size)
    want, k_want = _seeds_reference(xyz, mask, min_size)
    assert k == k_want > 0
    assert np.array_equal(got, want)


def test_seeds_drop_small_components_between_kept_ones():
    xyz = np.zeros((3, 9, 3), np.float32)
    mask = np.zeros((3, 9), bool)
    mask[:, 0:3] = True  # 9 pixels
    mask[1, 4] = True  # 1 pixel, dropped
    mask[:, 6:9] = True  # 9 pixels
    got, k = _seeds(xyz, mask, 2)
    assert k == 2 and got[1, 4] == 0 and got[0, 0] == 1 and got[0, 8] == 2
    assert np.array_equal(got, _seeds_reference(xyz, mask, 2)[0])
