"""The convexity segmentation's reused buffers and the box of usable pixels."""

import numpy as np
import pytest

from rgbd_rbf.segmentation._convexity_buffers import ConvexityBuffers, usable_box


def test_crops_are_contiguous_views_of_one_set_of_buffers():
    buffers = ConvexityBuffers(100)
    small, large = buffers.crop(2, 3), buffers.crop(10, 10)
    for arrays in (small, large):
        for name in ("points", "mask", "ok", "rows", "labels", "normals", "queue", "todo",
                     "taken", "links_a", "links_b", "links_join", "keys"):  # fmt: skip
            assert getattr(arrays, name).flags.c_contiguous
    assert np.shares_memory(small.points, large.points)
    assert not np.shares_memory(large.points, large.normals)
    assert not np.shares_memory(large.rows, large.labels)
    assert not np.shares_memory(large.links_a, large.links_b)
    assert large.links_a.size == large.keys.size == 2 * large.todo.size == 200


def test_a_crop_larger_than_the_buffers_raises():
    with pytest.raises(ValueError, match="a crop of 11×10 pixels does not fit buffers of 100"):
        ConvexityBuffers(100).crop(11, 10)


def test_the_box_holds_every_masked_or_finite_pixel():
    xyz = np.full((6, 8, 3), np.nan, np.float32)
    assert usable_box(xyz, None) is None
    xyz[2, 5] = xyz[4, 1] = 1.0
    assert usable_box(xyz, None) == (2, 5, 1, 6)
    mask = np.zeros((6, 8), bool)
    assert usable_box(xyz, mask) is None
    mask[0, 7] = True
    assert usable_box(xyz, mask) == (0, 1, 7, 8)


def test_carved_arrays_are_aligned_apart_and_of_their_dtype():
    from rgbd_rbf.segmentation._convexity_buffers import ALIGN, carved

    parts = {"a": (7, np.int64), "b": (5, np.bool_), "c": (9, np.float32), "d": (0, np.int32)}
    arrays = carved(parts)
    assert list(arrays) == list(parts)
    for name, (count, dtype) in parts.items():
        assert arrays[name].shape == (count,)
        assert arrays[name].dtype == dtype
        assert arrays[name].flags.c_contiguous and arrays[name].flags.writeable
        assert count == 0 or arrays[name].ctypes.data % ALIGN == 0
    for a in "abc":
        arrays[a][:] = 1
        for b in "abc":
            assert a == b or not np.shares_memory(arrays[a], arrays[b])


def test_the_arrays_of_a_crop_overlap_none_of_the_others():
    crop = ConvexityBuffers(50).crop(5, 10)
    arrays = [getattr(crop, name) for name in crop.__dataclass_fields__]
    for i, a in enumerate(arrays):
        for b in arrays[i + 1 :]:
            assert not np.shares_memory(a, b)
