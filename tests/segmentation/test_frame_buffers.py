import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation import FrameBuffers, segment_frame


def _box_on_table():
    xyz = np.zeros((40, 40, 3), np.float32)
    xyz[..., 0], xyz[..., 1] = np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40))
    xyz[..., 2] = 1.0
    xyz[5:20, 5:20] *= 0.8
    xyz[30, 30] = np.nan
    return xyz


def test_buffers_match_segment_frame_with_and_without_plane():
    xyz = _box_on_table()
    buffers = FrameBuffers((40, 40))
    for remove in (True, False):
        n, plane, reused = buffers.segment(xyz, max_gap=0.05, min_size=10, remove_plane=remove)
        expected = segment_frame(xyz, max_gap=0.05, min_size=10, remove_plane=remove)
        np.testing.assert_array_equal(buffers.labels, expected.labels)
        np.testing.assert_array_equal(buffers.valid, expected.valid)
        assert n == expected.labels.max() and not reused
        assert (plane is None) == (not remove)
    assert not buffers.valid[30, 30]  # NaN pixel never valid


def test_buffers_reject_a_frame_of_another_size():
    with pytest.raises(InputError, match=r"frame is \(40, 40\) but the buffers are for \(4, 4\)"):
        FrameBuffers((4, 4)).segment(_box_on_table())


def test_a_frame_without_plane_keeps_every_finite_point():
    xyz = np.random.default_rng(0).uniform(0, 1, (30, 30, 3)).astype(np.float32)
    xyz[0, 0] = np.nan
    buffers = FrameBuffers((30, 30))
    _, plane, _ = buffers.segment(xyz, min_size=1)
    assert plane is None
    assert buffers.valid.sum() == 899 and not buffers.valid[0, 0]
