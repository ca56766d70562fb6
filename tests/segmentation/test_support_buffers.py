"""Kept `SupportBuffers`: the same supports as `remove_support_planes`, no frame-sized array."""

import tracemalloc

import numpy as np
import pytest

from rgbd_rbf.segmentation import remove_support_planes
from rgbd_rbf.segmentation._support_buffers import SupportBuffers
from rgbd_rbf.segmentation.supports import remove_support_planes_into


def _scene(h=120, w=160, table=(20, 70, 20, 140), bowl=False, tilt=0.0):
    """A floor 0.6 m below the camera seen from above (3 mm cells), a table top 0.3 m high
    over ``table`` (rows r0:r1, cols c0:c1), optionally tilted or with a walled bowl on it."""
    xyz = np.zeros((h, w, 3), np.float32)
    xyz[..., 0] = (np.arange(w) - w / 2) * 0.003
    xyz[..., 2] = 1.4 - np.arange(h)[:, None] * 0.003
    xyz[..., 1] = 0.6
    r0, r1, c0, c1 = table
    rows = np.arange(r0, r1)[:, None]
    xyz[r0:r1, c0:c1, 1] = 0.3 + (rows - r0) * 0.003 * np.tan(np.radians(tilt))
    if bowl:  # a wall 5 cm high around an inner bottom 4 mm above the table, a 2-px neck
        xyz[35:55, 60:100, 1] = 0.25
        xyz[38:52, 63:97, 1] = 0.296
        xyz[52:55, 79:81, 1] = 0.3
    xyz[5:9, 5:9] = np.nan  # a hole
    return xyz


def _assert_same(got, want):
    np.testing.assert_array_equal(got.valid, want.valid)
    np.testing.assert_array_equal(got.up, want.up)
    assert got.reused == want.reused and len(got.planes) == len(want.planes)
    for a, b in zip(got.planes, want.planes, strict=True):
        np.testing.assert_array_equal(a.normal, b.normal)
        np.testing.assert_array_equal(a.mask, b.mask)
        assert (a.offset, a.area, a.dominant) == (b.offset, b.area, b.dominant)


SCENES = [
    dict(),
    dict(bowl=True),
    dict(tilt=30.0),
    dict(table=(30, 60, 40, 90)),
]


def test_kept_buffers_give_the_allocating_supports_frame_after_frame():
    buffers = SupportBuffers((120, 160))
    for options in SCENES + SCENES[::-1]:  # each frame overwrites the previous one's masks
        xyz = _scene(**options)
        want = remove_support_planes(xyz, min_area=0.01)
        _assert_same(remove_support_planes_into(buffers, xyz, min_area=0.01), want)


def test_kept_masks_are_views_of_the_buffers_and_returned_ones_are_new():
    buffers = SupportBuffers((120, 160))
    found = remove_support_planes_into(buffers, _scene(), min_area=0.01)
    assert found.valid is buffers.valid and found.planes[0].mask is buffers.removed
    assert found.planes[1].mask is buffers.mask(0)
    first, second = (remove_support_planes(_scene(), min_area=0.01) for _ in range(2))
    for a, b in zip(first.planes, second.planes, strict=True):
        assert not np.shares_memory(a.mask, b.mask)
    assert not np.shares_memory(first.valid, second.valid)


def test_no_frame_sized_allocation_after_the_first_frame():
    h, w = 480, 640
    xyz = _scene(h, w, table=(200, 230, 300, 360))  # the floor and a small table
    buffers = SupportBuffers((h, w))
    found = remove_support_planes_into(buffers, xyz, min_area=0.01)
    assert len(found.planes) == 2  # the walks, the patch and the band all ran
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        again = remove_support_planes_into(buffers, xyz, min_area=0.01)
        peak = tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()
    assert len(again.planes) == 2
    # one (H, W) bool mask is H·W bytes; what is left scales with the pixels facing up
    assert peak < h * w, f"{peak} bytes traced at the peak"
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        remove_support_planes(xyz, min_area=0.01)  # the public path makes what it returns
        allocating = tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()
    assert allocating > 3 * h * w  # so the measure above can see frame-sized arrays


def test_the_scratch_starts_clear_and_the_masks_kept_are_arrays_of_their_own():
    buffers = SupportBuffers((6, 7))
    assert not buffers.members.any() and not buffers.seen.any()  # "all False between uses"
    scratch = [buffers.queue, buffers.members, buffers.seen, buffers.patch, buffers.support,
               buffers.patch_index, buffers.index, buffers.normals, buffers.normals64,
               buffers.dots, buffers.facing, buffers.cells, buffers.near]  # fmt: skip
    for i, a in enumerate(scratch):
        assert a.shape[0] == 42 and a.flags.c_contiguous
        for b in scratch[i + 1 :]:
            assert not np.shares_memory(a, b)
    # what a caller may keep holds no view of the scratch's block (it is freed with them)
    for mask in (buffers.valid, buffers.inliers, buffers.removed, buffers.mask(0)):
        assert mask.base is None


def test_a_buffer_mask_is_made_once_per_index():
    buffers = SupportBuffers((3, 4))
    assert buffers.mask(2) is buffers.mask(2) and buffers.mask(0) is not buffers.mask(1)


@pytest.mark.parametrize("max_planes", [0, 1])
def test_few_planes_into_buffers_equal_the_allocating_path(max_planes):
    buffers = SupportBuffers((120, 160))
    xyz = _scene()
    want = remove_support_planes(xyz, max_planes=max_planes)
    _assert_same(remove_support_planes_into(buffers, xyz, max_planes=max_planes), want)


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("name", ["test/test60.pcd", "learn/learn22.pcd"])
def test_facing_up_into_buffers_equals_the_allocating_pass_on_real_frames(shared_data, name):
    from rgbd_rbf.io import read_pcd
    from rgbd_rbf.segmentation.supports import _facing_up

    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl" / name).xyz, np.float32)
    valid = np.isfinite(xyz).all(axis=2)
    buffers = SupportBuffers(valid.shape)
    table = remove_support_planes(xyz).up  # the frame's table faces this way
    for up in (table, np.array([0.0, -1.0, 0.0])):
        want = _facing_up(xyz, valid, up, 0.01, 6, 10.0)
        np.testing.assert_array_equal(_facing_up(xyz, valid, up, 0.01, 6, 10.0, buffers), want)
        assert up is not table or want.size > 1000


def test_kept_buffers_take_every_option_and_refuse_unknown_ones():
    buffers = SupportBuffers((120, 160))
    xyz = _scene(bowl=True)
    options = dict(
        distance=0.012, max_planes=2, min_area=0.01, max_tilt=12.0, max_up_angle=50.0,
        normal_step=4, random_state=3, enclosed=0.8, neck=3,
    )  # fmt: skip
    want = remove_support_planes(xyz, **options)
    _assert_same(remove_support_planes_into(buffers, xyz, **options), want)
    with pytest.raises(TypeError, match="min_aera"):
        remove_support_planes_into(buffers, xyz, min_aera=0.01)


@pytest.mark.real
@pytest.mark.shared
def test_a_cluttered_frame_allocates_no_frame_sized_array_after_the_first(shared_data, monkeypatch):
    # test60: 40,000 pixels face up once the table is out (box tops, a shelf of clutter);
    # what scaled with them (heights, cells, the window's pixels, the refit's copies) is kept
    from rgbd_rbf.io import read_pcd

    xyz = np.ascontiguousarray(
        read_pcd(shared_data / "osd-mosd-pcl" / "test" / "test60.pcd").xyz, np.float32
    )
    h, w = xyz.shape[:2]
    buffers = SupportBuffers((h, w))
    assert remove_support_planes_into(buffers, xyz).planes  # the buffers made
    svd = _OwnPeakApart(np.linalg.svd)
    monkeypatch.setattr(np.linalg, "svd", svd)
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        again = remove_support_planes_into(buffers, xyz)
        peak = max(svd.peaks_between, default=0, key=int)
        peak = max(peak, tracemalloc.get_traced_memory()[1]) - start
    finally:
        tracemalloc.stop()
    monkeypatch.undo()
    _assert_same(again, remove_support_planes(xyz))
    assert svd.calls  # the refit ran, and its SVD's own working arrays are counted apart
    assert peak < h * w, f"{peak} bytes traced at the peak, the SVD's own working arrays apart"


class _OwnPeakApart:
    """Wraps a numpy function: the traced peak is read before each call and reset after it.

    The peak of the code around the call is then ``max(peaks_between, the final peak)``,
    without the function's own working arrays: numpy's SVD copies its input once in 2.2 and
    three times in 2.5, an allocation of the library's that grows with the patch refitted.
    """

    def __init__(self, function):
        self.function, self.calls, self.peaks_between = function, 0, []

    def __call__(self, *args, **kwargs):
        self.peaks_between.append(tracemalloc.get_traced_memory()[1])
        out = self.function(*args, **kwargs)
        self.calls += 1
        tracemalloc.reset_peak()
        return out
