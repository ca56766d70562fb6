"""`segment_convex`: exact synthetic geometry, the numpy reference, and every raise."""

import inspect

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import remove_support_planes, segment_convex, segment_points
from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference
from rgbd_rbf.segmentation.convexity import ConvexSegmenter

DEFAULTS = {  # the public defaults, with grow_iterations' default made explicit
    k: p.default
    for k, p in inspect.signature(segment_convex).parameters.items()
    if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
}
DEFAULTS["grow_iterations"] = 2 * DEFAULTS["crease_reach"] + 4


def _v_shape(height=60, width=90, pitch=0.003, opening=1.0):
    """Two planks meeting in a crease down column width // 2: concave (opening > 0, the V
    opens towards the camera) or convex (opening < 0, a ridge)."""
    cols = np.arange(width) - width // 2
    xyz = np.zeros((height, width, 3), np.float32)
    xyz[..., 0] = cols * pitch
    xyz[..., 1] = (np.arange(height)[:, None] - height // 2) * pitch
    xyz[..., 2] = 1.0 - opening * np.abs(cols) * pitch
    return xyz


def _reference(xyz, valid=None, **options):
    ok = np.isfinite(xyz).all(axis=2)
    if valid is not None:
        ok &= valid
    return segment_convex_reference(xyz, ok, **{**DEFAULTS, **options})


def test_a_concave_crease_parts_two_touching_planks():
    labels = segment_convex(_v_shape(), min_size=10)
    assert labels.max() == 2
    assert labels[30, 10] != labels[30, 80] and labels[30, 10] and labels[30, 80]
    # depth gaps alone keep them one region: they touch
    assert segment_points(_v_shape(), max_gap=0.01).max() == 1


def test_a_convex_ridge_stays_one_region():
    labels = segment_convex(_v_shape(opening=-1.0), min_size=10)
    assert labels.max() == 1
    assert (labels[np.isfinite(_v_shape()).all(axis=2)] == 1).mean() > 0.99


def test_a_bend_flatter_than_crease_angle_does_not_part():
    xyz = _v_shape(opening=0.1)  # ~6 degrees either side: a 11-degree bend
    assert segment_convex(xyz, min_size=10, crease_angle=15.0).max() == 1
    assert segment_convex(xyz, min_size=10, crease_angle=5.0).max() == 2


def test_depth_gap_still_parts_and_valid_mask_excludes():
    xyz = _v_shape(opening=-1.0)
    xyz[:, 60:, 2] += 0.2  # the right part moves 20 cm back
    labels = segment_convex(xyz, min_size=10)
    assert labels.max() == 2
    valid = np.ones(xyz.shape[:2], bool)
    valid[:, 60:] = False
    only_left = segment_convex(xyz, valid=valid, min_size=10)
    assert only_left.max() == 1 and not only_left[:, 60:].any()


def test_regions_under_min_size_are_dropped_and_labels_are_raster_ordered():
    labels = segment_convex(_v_shape(), min_size=10)
    first = [np.flatnonzero(labels.ravel() == k)[0] for k in (1, 2)]
    assert first[0] < first[1]
    assert segment_convex(_v_shape(), min_size=10**6).max() == 0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_equals_the_numpy_reference_on_noisy_synthetic_scenes(seed):
    rng = np.random.default_rng(seed)
    xyz = _v_shape(opening=rng.choice([-1.0, 1.0]))
    xyz[..., 2] += rng.normal(0, 0.001, xyz.shape[:2]).astype(np.float32)
    xyz[rng.random(xyz.shape[:2]) < 0.02] = np.nan
    valid = rng.random(xyz.shape[:2]) > 0.01
    options = dict(min_size=5, normal_step=3, crease_reach=5, grow_iterations=8, min_seed=5)
    np.testing.assert_array_equal(
        segment_convex(xyz, valid=valid, **options), _reference(xyz, valid, **options)
    )


@pytest.mark.parametrize("box", [(5, 50, 10, 70), (0, 60, 30, 90), (20, 21, 0, 90)])
def test_a_mask_in_part_of_the_grid_equals_the_reference(box):
    # the work runs on the box of rows and columns holding the mask: the same labels
    rng = np.random.default_rng(3)
    xyz = _v_shape()
    xyz[..., 2] += rng.normal(0, 0.0005, xyz.shape[:2]).astype(np.float32)
    valid = np.zeros(xyz.shape[:2], bool)
    r0, r1, c0, c1 = box
    valid[r0:r1, c0:c1] = rng.random((r1 - r0, c1 - c0)) > 0.02
    options = dict(min_size=5, normal_step=3, crease_reach=5, min_seed=5)
    labels = segment_convex(xyz, valid=valid, **options)
    np.testing.assert_array_equal(labels, _reference(xyz, valid, **options))
    assert not labels[~valid].any()


def test_the_segmenter_of_a_stream_equals_segment_convex_frame_after_frame():
    run = ConvexSegmenter(60 * 90, min_size=5, normal_step=3, crease_reach=5, min_seed=5)
    out = np.full((60, 90), 7, np.int32)  # a dirty buffer: every pixel is written
    for opening, box in ((1.0, (0, 60, 0, 90)), (-1.0, (10, 30, 40, 80)), (1.0, (0, 0, 0, 0))):
        xyz = _v_shape(opening=opening)
        valid = np.zeros(xyz.shape[:2], bool)
        valid[box[0] : box[1], box[2] : box[3]] = True
        expected = segment_convex(
            xyz, valid=valid, min_size=5, normal_step=3, crease_reach=5, min_seed=5
        )
        assert run(xyz, valid, out) is out
        np.testing.assert_array_equal(out, expected)
        # the rows it reports hold every label, and its count is the number of regions
        r0, r1 = run.rows
        assert not out[:r0].any() and not out[r1:].any()
        assert run.count == expected.max() and (run.count > 0) == (r1 > r0)


def test_the_segmenter_refuses_an_unknown_option():
    with pytest.raises(InputError, match=r"segment_convex options: .*crease_angel"):
        ConvexSegmenter(10, crease_angel=20.0)


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize(
    "name", ["osd-mosd-pcl/learn/learn20.pcd", "osd-mosd-pcl/learn/learn34.pcd"]
)
def test_equals_the_numpy_reference_on_real_frames(shared_data, name):
    xyz = np.ascontiguousarray(read_pcd(shared_data / name).xyz)
    valid = remove_support_planes(xyz).valid
    labels = segment_convex(xyz, valid=valid)
    assert labels.max() >= 2
    np.testing.assert_array_equal(labels, _reference(xyz, valid))


@pytest.mark.real
@pytest.mark.shared
def test_parts_stacked_boxes_that_the_depth_gap_merges(shared_data):
    """learn20 (a tuning frame): two stacked boxes, one depth-gap region, two here."""
    cloud = read_pcd(shared_data / "osd-mosd-pcl/learn/learn20.pcd")
    truth = np.asarray(cloud.fields["label"]).reshape(cloud.xyz.shape[:2]) // 10
    sup = remove_support_planes(cloud.xyz)
    labels = segment_convex(cloud.xyz, valid=sup.valid)
    owners = [np.bincount(labels[truth == k]).argmax() for k in (2, 3)]
    assert owners[0] != owners[1] and min(owners) > 0


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"max_gap": 0.0}, "max_gap must be a positive distance"),
        ({"crease_gap": float("nan")}, "crease_gap must be a positive distance"),
        ({"normal_step": 0}, "normal_step must be an integer ≥ 1"),
        ({"crease_reach": 3, "normal_step": 3}, r"crease_reach must be an integer > normal_step"),
        ({"crease_angle": 180.0}, r"crease_angle must be in \[0, 180\)"),
        ({"min_seed": 0}, "min_seed must be an integer ≥ 1"),
        ({"min_size": 1.5}, "min_size must be an integer ≥ 1"),
        ({"grow_iterations": -1}, "grow_iterations must be an integer ≥ 0"),
    ],
)
def test_bad_options_raise(options, match):
    with pytest.raises(InputError, match=match):
        segment_convex(_v_shape(), **options)


def test_bad_cloud_and_mask_raise():
    with pytest.raises(InputError, match=r"xyz must be an organized \(H, W, 3\) cloud"):
        segment_convex(np.zeros((10, 3)))
    with pytest.raises(InputError, match="valid must be a bool mask of shape"):
        segment_convex(_v_shape(), valid=np.ones((2, 2), bool))


def test_growing_lists_the_pixels_it_may_leave_unlabelled():
    from rgbd_rbf.segmentation._convexity_kernels import grow_regions

    rng = np.random.default_rng(4)
    xyz = np.zeros((20, 30, 3), np.float32)
    xyz[..., 0] = np.arange(30) * 0.002
    xyz[..., 2] = 1.0
    xyz[:, 15:, 2] = 1.5  # out of reach of the left half's seeds
    ok = rng.random((20, 30)) > 0.1
    labels = np.zeros((20, 30), np.int32)
    labels[5, 3], labels[12, 8] = 1, 2
    unlabelled = np.full(labels.size + 1, -1, np.int32)
    before = np.flatnonzero(ok & (labels == 0))
    flat = labels.ravel()
    scratch = (np.empty(flat.size, np.int64), np.empty(flat.size, np.int64))
    rings, m = grow_regions(
        flat, xyz.reshape(-1, 3), ok.ravel(), 30, np.float32(1e-4), 50, unlabelled,
        *scratch, np.empty(flat.size, np.int32),
    )  # fmt: skip
    assert m == before.size and np.array_equal(unlabelled[:m], before)
    assert rings > 0 and (labels[:, :15] > 0).sum() > 200 and not labels[:, 15:].any()
    assert np.isin(np.flatnonzero(ok & (labels == 0)), before).all()  # still 0: listed
