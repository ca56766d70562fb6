"""Compiled plane removal, segmentation and region sort against their numpy references, on
real frames (the PCL Kinect scene and mOSD frames)."""

import numpy as np
import pytest

from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import FrameBuffers, remove_support_plane, segment_frame
from rgbd_rbf.segmentation._components import region_order_into
from rgbd_rbf.segmentation._masks import plane_masks
from rgbd_rbf.segmentation._reference import (
    region_indices_reference,
    remove_support_plane_reference,
    segment_points_reference,
)

pytestmark = [pytest.mark.real, pytest.mark.shared]

FRAMES = [
    "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd",
    "osd-mosd-pcl/learn/learn0.pcd",
    "osd-mosd-pcl/test/test33.pcd",
]


@pytest.fixture(scope="module", params=FRAMES)
def xyz(request, shared_data):
    return np.ascontiguousarray(read_pcd(shared_data / request.param).xyz)


def test_plane_masks_equal_numpy_for_the_same_plane(xyz):
    _, plane = remove_support_plane(xyz)
    inliers, keep = np.empty(xyz.shape[:2], bool), np.empty(xyz.shape[:2], bool)
    n_finite, n_in = plane_masks(xyz, plane.normal, plane.offset, 0.01, True, inliers, keep)
    signed = xyz @ plane.normal.astype(np.float32) + np.float32(plane.offset)
    finite = np.isfinite(xyz).all(axis=2)
    np.testing.assert_array_equal(inliers, (np.abs(signed) <= np.float32(0.01)) & finite)
    np.testing.assert_array_equal(keep, signed > np.float32(0.01))
    assert (n_finite, n_in) == (finite.sum(), inliers.sum())
    # the same pass also gives the finite points it does not keep, and the same masks
    again, kept, removed = (np.ones(xyz.shape[:2], bool) for _ in range(3))
    counts = plane_masks(xyz, plane.normal, plane.offset, 0.01, True, again, kept, removed)
    assert counts == (n_finite, n_in)
    np.testing.assert_array_equal(again, inliers)
    np.testing.assert_array_equal(kept, keep)
    np.testing.assert_array_equal(removed, finite & ~keep)
    assert removed.any() and (~finite).any()


def test_plane_removal_agrees_with_the_numpy_reference(xyz):
    valid, plane = remove_support_plane(xyz)
    ref_valid, ref_normal, ref_offset = remove_support_plane_reference(xyz)
    angle = np.degrees(np.arccos(min(1.0, abs(float(plane.normal @ ref_normal)))))
    assert angle < 1.0 and abs(plane.offset - ref_offset) < 0.005
    # both are random fits of the same table: the masks differ only along its border band
    assert np.mean(valid != ref_valid) < 0.01


def test_plane_reuse_keeps_the_plane_and_the_masks(xyz):
    first = segment_frame(xyz)
    again = segment_frame(xyz, previous_plane=first.plane)
    assert again.plane.normal is first.plane.normal
    np.testing.assert_array_equal(again.labels, first.labels)


def test_segmentation_in_buffers_equals_the_reference(xyz):
    buffers = FrameBuffers(xyz.shape[:2])
    n, _, _ = buffers.segment(xyz)
    expected = segment_points_reference(xyz, buffers.valid, 0.01, min_size=200)
    np.testing.assert_array_equal(buffers.labels, expected)
    assert n == expected.max() >= 1


def test_buffers_are_reused_and_give_the_same_labels_twice(xyz):
    buffers = FrameBuffers(xyz.shape[:2])
    labels_array = buffers.labels
    buffers.segment(xyz)
    first = buffers.labels.copy()
    buffers.segment(xyz)
    assert buffers.labels is labels_array
    np.testing.assert_array_equal(buffers.labels, first)
    assert set(buffers.timings) == {"plane", "segmentation"}


def test_region_order_equals_the_argsort_reference(xyz):
    labels = segment_frame(xyz).labels
    order = np.empty(labels.size, np.int64)
    starts = region_order_into(labels.ravel(), int(labels.max()), order)
    got = [order[starts[k] : starts[k + 1]] for k in range(len(starts) - 1)]
    expected = region_indices_reference(labels)
    assert len(got) == len(expected)
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)


def test_the_fresh_plane_hardly_depends_on_the_seed(xyz):
    # the final refit reads a fixed lattice of the frame's inliers, not the random subsample
    planes = [remove_support_plane(xyz, random_state=seed)[1] for seed in (0, 1, 2)]
    for plane in planes[1:]:
        angle = np.degrees(np.arccos(min(1.0, abs(float(plane.normal @ planes[0].normal)))))
        assert angle < 0.05 and abs(plane.offset - planes[0].offset) < 5e-4
