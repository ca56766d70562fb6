import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.segmentation import (
    plane_agreement,
    segmentation_quality,
    summarize_quality,
)
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import segment_frame

TRUTH = np.array([[1, 1, 1, 1, 0, 2, 2, 0, 0, 3]])


def test_perfect_segmentation():
    q = segmentation_quality(TRUTH, TRUTH)
    np.testing.assert_array_equal(q.best_iou, [1.0, 1.0, 1.0])
    assert (q.matched(0.8), q.over_segmented, q.under_segmented_regions) == (3, 0, 0)
    np.testing.assert_array_equal(q.object_sizes, [4, 2, 1])


def test_split_object_counts_as_over_segmented_and_table_pixels_lower_iou():
    pred = np.array([[1, 1, 2, 2, 0, 3, 3, 3, 0, 0]])
    q = segmentation_quality(pred, TRUTH)
    np.testing.assert_allclose(q.best_iou, [0.5, 2 / 3, 0.0])
    np.testing.assert_array_equal(q.n_parts, [2, 1, 0])
    np.testing.assert_array_equal(q.best_region, [1, 3, 0])
    assert (q.over_segmented, q.matched(0.5), q.matched(0.8), q.n_regions) == (1, 2, 0, 3)


def test_region_over_two_objects_counts_as_under_segmented():
    pred = np.array([[5, 5, 5, 5, 5, 5, 5, 0, 0, 9]])
    q = segmentation_quality(pred, TRUTH)
    assert (q.under_segmented_regions, q.under_segmented_objects) == (1, 2)
    np.testing.assert_allclose(q.best_iou, [4 / 7, 2 / 7, 1.0])


def test_small_touch_is_not_a_part():
    truth = np.r_[np.ones(20, int), np.full(20, 2)][None]
    pred = np.r_[np.ones(21, int), np.full(19, 2)][None]  # 1 pixel of object 2 in region 1
    q = segmentation_quality(pred, truth)
    assert (q.under_segmented_regions, q.over_segmented) == (0, 0)


def test_no_objects_and_no_regions():
    q = segmentation_quality(np.zeros((2, 2), int), np.zeros((2, 2), int))
    assert q.n_objects == 0 and q.n_regions == 0
    q = segmentation_quality(np.zeros((1, 3), int), np.array([[1, 1, 2]]))
    np.testing.assert_array_equal(q.best_iou, [0.0, 0.0])
    assert summarize_quality([q])["matched_50"] == 0


def test_summary_pools_frames():
    a = segmentation_quality(TRUTH, TRUTH)
    b = segmentation_quality(np.zeros_like(TRUTH), TRUTH)
    s = summarize_quality([a, b])
    assert (s["frames"], s["objects"], s["matched_80"], s["rate_80"]) == (2, 6, 3, 0.5)


@pytest.mark.parametrize(
    ("pred", "truth", "match"),
    [
        (np.zeros((2, 2)), np.zeros((2, 2), int), r"labels must be a \(H, W\) integer array"),
        (np.zeros((2, 2), int), -np.ones((2, 2), int), r"truth must be ≥ 0"),
        (np.zeros((2, 2), int), np.zeros((2, 3), int), r"must have the same shape"),
    ],
)
def test_bad_inputs_are_rejected(pred, truth, match):
    with pytest.raises(InputError, match=match):
        segmentation_quality(pred, truth)


def test_bad_part_fraction_is_rejected():
    with pytest.raises(InputError, match=r"part_fraction must be in \(0, 1\]"):
        segmentation_quality(TRUTH, TRUTH, part_fraction=0.0)


def test_plane_agreement():
    removed = np.array([True, True, True, False])
    pa = plane_agreement(removed, [True, True, False, True], [False, False, True, False])
    assert (pa.precision, pa.recall, pa.object_pixels_removed) == (2 / 3, 2 / 3, 1.0)
    with pytest.raises(InputError, match="must match"):
        plane_agreement(removed, [True], [True])


# Measured with segment_frame's defaults (max_gap 0.01, plane 0.01, min_size 200) on all
# copied mOSD frames: learn (29 frames, 76 objects): 71 matched at IoU ≥ 0.5, 63 at ≥ 0.8,
# mean best IoU 0.893; test (28 frames, 78 objects): 66 / 57, mean 0.840, 1 object split,
# 10 regions covering two or more objects (touching cylinders). Four frames here for speed.
MOSD_FRAMES = ["learn/learn0.pcd", "learn/learn33.pcd", "test/test0.pcd", "test/test33.pcd"]
# on these four frames (13 objects): 12 matched at 0.5, 9 at 0.8, mean best IoU 0.8381,
# 2 objects split, 1 region over two objects; plane recall ≥ 0.99997, precision ≥ 0.9876
MEASURED = {
    "matched_50": 12,
    "matched_80": 9,
    "mean_best_iou": 0.838,
    "over_segmented": 2,
    "under_segmented_regions": 1,
    "plane_recall": 0.9999,
    "plane_precision": 0.987,
}


def _truth(label_field):
    label = label_field.astype(np.int64)
    objects = np.where(label >= 20, label // 10, 0)  # 20–29 first object, 30–39 second, …
    table = (label >= 1) & (label <= 9)
    return objects, table


@pytest.mark.shared
@pytest.mark.real
def test_mosd_segmentation_quality_floor(shared_data):
    qualities, agreements = [], []
    for name in MOSD_FRAMES:
        cloud = read_pcd(shared_data / "osd-mosd-pcl" / name)
        objects, table = _truth(cloud.fields["label"])
        result = segment_frame(cloud.xyz)
        qualities.append(segmentation_quality(result.labels, objects))
        removed = np.isfinite(cloud.xyz).all(axis=2) & ~result.valid
        agreements.append(plane_agreement(removed, table, objects > 0))
    s = summarize_quality(qualities)
    # floors = what was measured on these four frames (never loosen)
    assert s["objects"] == 13
    assert s["matched_50"] >= MEASURED["matched_50"]
    assert s["matched_80"] >= MEASURED["matched_80"]
    assert s["mean_best_iou"] >= MEASURED["mean_best_iou"]
    assert s["over_segmented"] <= MEASURED["over_segmented"]
    assert s["under_segmented_regions"] <= MEASURED["under_segmented_regions"]
    assert min(a.recall for a in agreements) >= MEASURED["plane_recall"]
    assert min(a.precision for a in agreements) >= MEASURED["plane_precision"]
