"""The further supports' height windows and bookkeeping: compiled passes equal to numpy."""

import numpy as np
import pytest

from rgbd_rbf.segmentation._support_heights import fullest_height, fullest_height_compiled
from rgbd_rbf.segmentation._support_kernels import height_window, keep_listed, without_tried
from rgbd_rbf.segmentation._support_patch import refit_patch, refit_patch_into


def _heights(rng, m):
    """Heights piled at a few surfaces (metres) with noise, and cells of a few mm²."""
    levels = rng.choice([-0.62, -0.31, -0.255, 0.1], size=m)
    heights = levels + rng.normal(0, 0.004, m)
    return heights, rng.uniform(1e-6, 2e-5, m)


@pytest.mark.parametrize(("m", "distance"), [(1, 0.01), (7, 0.01), (5000, 0.01), (5000, 0.003)])
def test_the_compiled_window_equals_the_numpy_reference(m, distance):
    rng = np.random.default_rng(m)
    heights, cells = _heights(rng, m)
    for min_area in (0.0, 0.01, 0.04, 10.0):
        want = fullest_height(heights, cells, distance, min_area)
        assert fullest_height_compiled(heights, cells, distance, min_area) == want
    assert fullest_height(heights, cells, distance, 0.0) is not None
    assert fullest_height(heights, cells, distance, 10.0) is None  # no window holds 10 m²


def test_the_compiled_window_sums_each_bin_in_the_pixels_order():
    # cells of very different sizes: a different order of the additions would round apart
    rng = np.random.default_rng(3)
    heights = np.repeat([0.0, 0.004, 0.05], 4000) + rng.uniform(0, 0.004, 12000)
    cells = 10.0 ** rng.uniform(-12, -2, 12000)
    want = np.bincount(np.floor((heights - heights.min()) / 0.01).astype(np.int64), weights=cells)
    from rgbd_rbf.segmentation._support_kernels import height_area

    got = np.zeros(want.size)
    height_area(heights, cells, float(heights.min()), 0.01, got)
    np.testing.assert_array_equal(got, want)
    assert fullest_height_compiled(heights, cells, 0.01, 0.0) == fullest_height(
        heights, cells, 0.01, 0.0
    )


def test_keep_listed_compacts_as_a_boolean_index():
    rng = np.random.default_rng(1)
    for m in (0, 1, 100, 10_000):
        index = np.sort(rng.choice(10**6, size=m, replace=False)).astype(np.int64)
        keep = rng.random(m) < 0.4
        want = index[keep]
        k = keep_listed(keep, index)
        np.testing.assert_array_equal(index[:k], want)


def test_height_window_and_without_tried_equal_the_numpy_expressions():
    rng = np.random.default_rng(2)
    m, size = 3000, 20_000
    cand = np.sort(rng.choice(size, size=m, replace=False)).astype(np.int64)
    heights, cells = _heights(rng, m)
    lo, hi = -0.33, -0.28
    inside, near = np.empty(m, bool), np.empty(size, np.int64)
    k = height_window(cand, heights, lo, hi, inside, near)
    want_inside = (heights >= lo) & (heights < hi)
    np.testing.assert_array_equal(inside, want_inside)
    np.testing.assert_array_equal(near[:k], cand[want_inside])
    assert 0 < k < m
    taken = rng.random(size) < 0.1
    tried = taken[cand] | inside
    want = cand[~tried], heights[~tried], cells[~tried]
    n = without_tried(cand, heights, cells, taken, inside)
    for got, expected in zip((cand[:n], heights[:n], cells[:n]), want, strict=True):
        np.testing.assert_array_equal(got, expected)


def test_refit_into_a_kept_room_equals_the_refit_of_the_gathered_points():
    rng = np.random.default_rng(4)
    flat = rng.normal(0, 0.3, (5000, 3)).astype(np.float32)
    flat[:, 1] = 0.3 + 0.1 * flat[:, 0] + rng.normal(0, 0.002, 5000).astype(np.float32)
    idx = np.sort(rng.choice(5000, size=1200, replace=False)).astype(np.int64)
    room = np.empty((5000, 3))
    normal, offset = refit_patch_into(flat, idx, room[: idx.size])
    want_normal, want_offset = refit_patch(flat[idx])
    np.testing.assert_array_equal(normal, want_normal)
    assert offset == want_offset and offset > 0


@pytest.mark.parametrize("m", [1, 3, 1200, 150_001])
def test_gather_centred_is_numpy_gather_mean_and_subtract(m):
    from rgbd_rbf.segmentation._support_kernels import gather_centred

    rng = np.random.default_rng(m)
    flat = (rng.normal(0, 0.4, (m + 10, 3)) + np.array([0.1, 0.5, 1.2])).astype(np.float32)
    flat[: m // 2, 1] = -0.0  # signed zeros sum as numpy sums them, from 0.0
    idx = np.sort(rng.choice(m + 10, size=m, replace=False)).astype(np.int64)
    room, centroid = np.empty((m, 3)), np.empty(3)
    gather_centred(flat, idx, room, centroid)
    want = flat[idx].astype(np.float64)
    want_centroid = want.mean(axis=0)
    want -= want_centroid
    assert centroid.tobytes() == want_centroid.tobytes()
    assert room.tobytes() == want.tobytes()


def test_gather_centred_of_negative_zeros_is_numpy_mean():
    from rgbd_rbf.segmentation._support_kernels import gather_centred

    flat = np.full((4, 3), -0.0, np.float32)
    room, centroid = np.empty((4, 3)), np.empty(3)
    gather_centred(flat, np.arange(4), room, centroid)
    want = flat.astype(np.float64).mean(axis=0)
    assert centroid.tobytes() == want.tobytes() and room.tobytes() == (flat - want).tobytes()


def test_set_between_lists_the_span_as_flatnonzero():
    from rgbd_rbf.segmentation._support_kernels import set_between

    rng = np.random.default_rng(5)
    mask = np.zeros(50_000, bool)
    mask[rng.integers(12_000, 30_000, 900)] = True
    idx = np.flatnonzero(mask)
    out = np.empty(mask.size, np.int64)
    k = set_between(mask, int(idx[0]), int(idx[-1]) + 1, out)
    np.testing.assert_array_equal(out[:k], idx)
    assert set_between(mask, 0, 12_000, out) == 0
