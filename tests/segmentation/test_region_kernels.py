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


def _runs_of_labels(seed, n):
    """(H, W) int32 labels 0..n in runs of every length 1..40 along the raster (labels recur)."""
    rng = np.random.default_rng(seed)
    flat = np.repeat(rng.integers(0, n + 1, 400), rng.integers(1, 41, 400))
    return flat[: 48 * 61].astype(np.int32).reshape(48, 61)


@pytest.mark.parametrize(("seed", "n", "min_size"), [(0, 3, 1), (1, 7, 30), (2, 25, 60)])
def test_finish_regions_equals_the_reference_on_runs(seed, n, min_size):
    from rgbd_rbf.segmentation._convexity_reference import finish_reference
    from rgbd_rbf.segmentation._region_kernels import finish_regions

    labels = _runs_of_labels(seed, n)
    want = finish_reference(labels, min_size)
    got = labels.copy()
    kept = finish_regions(got.ravel(), n, min_size)
    np.testing.assert_array_equal(got, want)
    assert kept == int(want.max())


@pytest.mark.parametrize(("seed", "n"), [(3, 1), (4, 6), (5, 30)])
def test_region_order_into_sorts_runs_as_a_stable_argsort(seed, n):
    from rgbd_rbf.segmentation._components import region_order_into

    flat = _runs_of_labels(seed, n).ravel()
    order = np.full(flat.size, -1, np.int64)
    starts = region_order_into(flat, n, order)
    by_label = np.argsort(flat, kind="stable")
    labelled = by_label[flat[by_label] > 0]
    assert starts.tolist() == [0, *np.cumsum(np.bincount(flat, minlength=n + 1)[1:]).tolist()]
    np.testing.assert_array_equal(order[: starts[-1]], labelled)


@pytest.mark.parametrize("seed", range(3))
def test_relabel_by_runs_equals_the_table_lookup(seed):
    from rgbd_rbf.segmentation._region_kernels import relabel

    labels = _runs_of_labels(seed, 9).ravel()
    table = np.random.default_rng(seed).integers(0, 5, 10).astype(np.int32)
    out = np.full(labels.size, -3, np.int32)
    largest = relabel(labels, table, out)
    np.testing.assert_array_equal(out, table[labels])
    assert largest == int(out.max())


@pytest.mark.parametrize(("seed", "n", "min_size"), [(6, 4, 1), (7, 12, 40), (8, 30, 90)])
def test_finish_of_a_join_equals_relabel_then_finish(seed, n, min_size):
    from rgbd_rbf.segmentation._occlusion import join_table
    from rgbd_rbf.segmentation._region_kernels import (
        finish_joined_regions,
        finish_regions,
        relabel,
    )

    labels = _runs_of_labels(seed, n).ravel()
    rng = np.random.default_rng(seed)
    pairs = [tuple(sorted(p)) for p in rng.integers(1, n + 1, (n // 2, 2)).tolist()]
    table = join_table([p for p in pairs if p[0] != p[1]], n)
    want = np.empty_like(labels)
    largest = relabel(labels, table, want)
    kept_want = finish_regions(want, largest, min_size)
    got = labels.copy()
    kept = finish_joined_regions(got, table, min_size)
    np.testing.assert_array_equal(got, want)
    assert kept == kept_want == int(want.max())
    assert largest == int(table[labels].max())  # relabel's count: the largest value written
