"""`_support_kernels`' walks give the components `label_components` gives over the frame.

The reference route is what `supports` did before the walks: label every component of the
mask over the whole frame, then choose with ``np.bincount``/``np.argmax``.
"""

import numpy as np
import pytest

from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import remove_support_planes
from rgbd_rbf.segmentation._components import label_components
from rgbd_rbf.segmentation._support_kernels import band_touching, every_nth, largest_patch

GAP = 0.01


def _labels(xyz, mask):
    labels = np.empty(mask.shape, np.int32)
    parent = np.empty(mask.size + 1, np.int32)
    label_components(xyz, mask, True, np.float32(GAP), False, False, 1, -1, labels, parent)
    return labels


def _largest_reference(xyz, mask):
    labels = _labels(xyz, mask)
    counts = np.bincount(labels.ravel())
    counts[0] = 0
    return labels == int(np.argmax(counts))


def _touching_reference(xyz, band, seed):
    labels = _labels(xyz, band)
    overlap = np.bincount(labels[seed], minlength=int(labels.max()) + 1)
    overlap[0] = 0
    return np.zeros_like(band) if overlap.max() == 0 else labels == int(np.argmax(overlap))


def _largest(xyz, mask):
    idx = np.flatnonzero(mask)
    queue = np.empty(mask.size, np.int64)
    start, size = largest_patch(
        xyz.reshape(-1), mask.ravel().copy(), idx, mask.shape[1], np.float32(GAP), queue
    )
    out = np.zeros(mask.size, bool)
    out[queue[start : start + size]] = True
    return out.reshape(mask.shape)


def _touching(xyz, valid, normal, offset, seed):
    queue = np.empty(valid.size, np.int64)
    seen = np.zeros(valid.size, bool)
    flat_seed = seed.ravel()
    start, size = band_touching(
        xyz.reshape(-1), valid.ravel(), normal, offset, GAP, flat_seed, np.flatnonzero(flat_seed),
        valid.shape[1], np.float32(GAP), queue, seen,
    )  # fmt: skip
    assert not seen.any()  # the scratch is left clear for the next call
    out = np.zeros(valid.size, bool)
    out[queue[start : start + size]] = True
    return out.reshape(valid.shape)


def _band(xyz, valid, normal, offset):
    dist = np.abs(xyz.astype(np.float64) @ normal + offset)
    return valid & (dist <= GAP)


def _flat_grid(h, w):
    """A floor plane y = 0.5 seen from above, 3 mm cells (every neighbour within the gap)."""
    xyz = np.zeros((h, w, 3), np.float32)
    xyz[..., 0] = np.arange(w) * 0.003
    xyz[..., 2] = 1.0 + np.arange(h)[:, None] * 0.003
    xyz[..., 1] = 0.5
    return xyz


def test_largest_patch_ties_go_to_the_first_in_raster_order():
    xyz = _flat_grid(10, 12)
    mask = np.zeros((10, 12), bool)
    mask[6:8, 1:4] = True  # 6 pixels, first pixel later in raster order ...
    mask[1:3, 8:11] = True  # ... than this one of the same size
    mask[4, 5] = True
    got = _largest(xyz, mask)
    assert np.array_equal(got, _largest_reference(xyz, mask))
    assert got[1, 8] and not got[6, 1]


def test_band_touching_picks_most_overlap_then_first_component():
    xyz = _flat_grid(10, 12)
    xyz[:, 6, 1] = 0.4  # a ridge out of the band parts the floor into two components
    valid = np.ones((10, 12), bool)
    normal, offset = np.array([0.0, -1.0, 0.0]), 0.5
    seed = np.zeros((10, 12), bool)
    seed[8, 9:11] = True  # two seed pixels right of the ridge ...
    seed[7, 1:3] = True  # ... and two left of it: a tie, the left part starts first
    got = _touching(xyz, valid, normal, offset, seed)
    assert np.array_equal(got, _touching_reference(xyz, _band(xyz, valid, normal, offset), seed))
    assert got[0, 0] and not got[0, 11]
    seed[0, 11] = True  # now the right part holds more
    got = _touching(xyz, valid, normal, offset, seed)
    assert got[0, 11] and not got[0, 0]
    assert np.array_equal(got, _touching_reference(xyz, _band(xyz, valid, normal, offset), seed))


def test_band_touching_without_a_seed_in_the_band_is_empty():
    xyz = _flat_grid(6, 6)
    seed = np.zeros((6, 6), bool)
    seed[2, 2] = True
    got = _touching(xyz, np.ones((6, 6), bool), np.array([0.0, -1.0, 0.0]), 0.3, seed)
    assert not got.any()


@pytest.mark.parametrize("name", ["osd-mosd-pcl/test/test0.pcd", "osd-mosd-pcl/learn/learn35.pcd"])
def test_walks_equal_the_frame_labelling_on_real_frames(shared_data, name):
    xyz = np.ascontiguousarray(read_pcd(shared_data / name).xyz, dtype=np.float32)
    finite = np.isfinite(xyz).all(axis=2)
    rng = np.random.default_rng(3)
    for keep in (0.3, 0.6, 0.9):  # scattered masks: many components, many ties of size 1
        mask = finite & (rng.random(finite.shape) < keep)
        assert np.array_equal(_largest(xyz, mask), _largest_reference(xyz, mask))
    # bands of planes parallel to the frame's table: the table's own, and 3 cm above it
    table = remove_support_planes(xyz).planes[0]
    for lift in (0.0, 0.03):
        offset = table.offset - lift
        band = _band(np.where(finite[..., None], xyz, 0), finite, table.normal, offset)
        seed = band & (rng.random(band.shape) < 0.05)
        assert _labels(xyz, band).max() > 1  # several components to choose from
        got = _touching(xyz, finite, table.normal, offset, seed)
        assert got.any()
        assert np.array_equal(got, _touching_reference(xyz, band, seed))


@pytest.mark.parametrize("step", [1, 2, 7, 50])
def test_every_nth_equals_flatnonzero_strided(step):
    mask = np.random.default_rng(step).random(1000) < 0.3
    want = np.flatnonzero(mask)[::step]
    got = np.full(want.size, -1, np.int64)
    every_nth(mask, step, got)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("size", [0, 5, 8, 1003])
@pytest.mark.parametrize("step", [1, 3, 8, 9, 64])
def test_every_nth_equals_flatnonzero_strided_on_runs_and_ragged_ends(size, step):
    # long runs of set and unset pixels (a support's mask), a size that is no multiple of 8
    rng = np.random.default_rng(size + step)
    mask = np.repeat(rng.random(size) < 0.5, rng.integers(1, 40, size))[:size]
    want = np.flatnonzero(mask)[::step]
    got = np.full(want.size, -1, np.int64)
    every_nth(mask, step, got)
    assert np.array_equal(got, want)


def test_every_nth_stops_after_the_last_pixel_taken():
    # set pixels in a short span of a long mask: the same indices, none written past them
    mask = np.zeros(100_003, bool)
    mask[40_001:40_950:3] = True
    for step in (1, 4, 317):
        want = np.flatnonzero(mask)[::step]
        got = np.full(want.size + 1, -1, np.int64)  # one slot more than the pixels taken
        every_nth(mask, step, got[:-1])
        assert np.array_equal(got[:-1], want) and got[-1] == -1
