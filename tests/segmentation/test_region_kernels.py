"""`label_leftovers` labels components as `label_components` does."""

import numpy as np
import pytest

from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation._components import label_components
from rgbd_rbf.segmentation._region_kernels import label_leftovers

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


@pytest.mark.parametrize("seed", [0, 1])
def test_leftovers_from_a_list_equal_the_scan(seed):
    from rgbd_rbf.segmentation._region_kernels import label_leftovers_listed

    rng = np.random.default_rng(seed)
    xyz = rng.normal(0, 0.004, (30, 40, 3)).astype(np.float32)
    xyz[..., 2] += 1.0
    xyz[:, 20, 2] = 2.0  # a far column parts the left and right halves
    ok = rng.random((30, 40)) > 0.1
    labels = np.where(rng.random(ok.shape) < 0.3, rng.integers(1, 4, ok.shape), 0).astype(np.int32)
    # the list holds every usable pixel at 0, and some already labelled (skipped), in order
    listed = np.flatnonzero(ok & ((labels == 0) | (rng.random(ok.shape) < 0.5))).astype(np.int32)
    got = labels.copy()
    queue = np.empty(labels.size, np.int64)
    k = label_leftovers_listed(
        xyz.reshape(-1), ok.ravel(), got.ravel(), 40, GAP, 3, queue, listed, listed.size
    )
    want, k_want = _leftovers(xyz, ok, labels, 3)
    assert k == k_want > 1
    assert np.array_equal(got, want)
