import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation import region_indices, region_stats, segment_points
from rgbd_rbf.segmentation._reference import (
    region_indices_reference,
    segment_points_reference,
)


def _row(z):
    """A (1, n, 3) cloud on the optical axis with the given depths."""
    xyz = np.zeros((1, len(z), 3), np.float32)
    xyz[0, :, 2] = z
    return xyz


def test_neighbours_closer_than_the_gap_join_and_equal_to_it_do_not():
    # 0.5 and 0.25 are exact in float32: the distance equals the gap exactly
    labels = segment_points(_row([0.0, 0.25, 0.75, 1.0]), max_gap=0.5)
    np.testing.assert_array_equal(labels, [[1, 1, 2, 2]])  # 0.5 apart is not "< 0.5"
    assert labels.dtype == np.int32
    np.testing.assert_array_equal(segment_points(_row([0.0, 0.5]), max_gap=0.5000001), [[1, 1]])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_nan_in_any_coordinate_means_no_point(axis):
    xyz = _row([1.0, 1.001, 1.002])
    xyz[0, 1, axis] = np.nan
    np.testing.assert_array_equal(segment_points(xyz, max_gap=0.01), [[1, 0, 2]])


def test_valid_mask_excludes_pixels_and_splits_regions():
    valid = np.array([[True, False, True]])
    labels = segment_points(_row([1.0, 1.001, 1.002]), max_gap=0.01, valid=valid)
    np.testing.assert_array_equal(labels, [[1, 0, 2]])


def test_labels_follow_raster_order_of_first_pixels_after_unions():
    # a U: the two arms start as different provisional labels and meet in the bottom row
    z = np.array([[1.0, 5.0, 1.0, 9.0], [1.0, 5.0, 1.0, 9.0], [1.0, 1.0, 1.0, 9.0]])
    xyz = np.zeros((*z.shape, 3), np.float32)
    xyz[..., 2] = z
    labels = segment_points(xyz, max_gap=0.1)
    np.testing.assert_array_equal(labels, [[1, 2, 1, 3], [1, 2, 1, 3], [1, 1, 1, 3]])


def test_size_limits_drop_regions_and_renumber_the_rest_consecutively():
    xyz = _row([1.0, 3.0, 3.0, 5.0, 5.0, 5.0, 7.0, 7.0])
    labels = segment_points(xyz, max_gap=0.1, min_size=2, max_size=2)
    np.testing.assert_array_equal(labels, [[0, 1, 1, 0, 0, 0, 2, 2]])


def test_eight_connectivity_joins_diagonals():
    xyz = np.zeros((2, 2, 3), np.float32)
    xyz[..., 2] = [[1.0, np.nan], [np.nan, 1.0]]
    np.testing.assert_array_equal(segment_points(xyz, max_gap=0.1), [[1, 0], [0, 2]])
    np.testing.assert_array_equal(
        segment_points(xyz, max_gap=0.1, connectivity=8), [[1, 0], [0, 1]]
    )
    xyz[..., 2] = [[np.nan, 1.0], [1.0, np.nan]]  # the up-right diagonal
    np.testing.assert_array_equal(
        segment_points(xyz, max_gap=0.1, connectivity=8), [[0, 1], [1, 0]]
    )


def test_depth_mode_ignores_lateral_distance():
    xyz = _row([1.0, 1.0])
    xyz[0, 1, 0] = 0.5  # far sideways, same depth
    np.testing.assert_array_equal(segment_points(xyz, max_gap=0.01), [[1, 2]])
    np.testing.assert_array_equal(segment_points(xyz, max_gap=0.01, mode="depth"), [[1, 1]])


def test_all_invalid_and_float64_inputs():
    np.testing.assert_array_equal(segment_points(np.full((2, 2, 3), np.nan), max_gap=1), 0)
    xyz = _row([1.0, 1.001]).astype(np.float64)
    np.testing.assert_array_equal(segment_points(xyz, max_gap=0.01), [[1, 1]])


def test_input_is_not_modified():
    xyz = _row([1.0, np.nan, 1.0])
    before = xyz.copy()
    segment_points(xyz, max_gap=0.01, valid=np.array([[True, True, False]]))
    np.testing.assert_array_equal(xyz, before)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_gap": 0.0}, "max_gap must be a positive distance"),
        ({"max_gap": 0.01, "connectivity": 6}, "connectivity must be 4 or 8; got 6"),
        ({"max_gap": 0.01, "mode": "normal"}, "mode must be 'euclidean' or 'depth'"),
        ({"max_gap": 0.01, "min_size": 0}, "min_size must be an integer ≥ 1"),
        ({"max_gap": 0.01, "min_size": 5, "max_size": 4}, "max_size must be None or an integer"),
        ({"max_gap": 0.01, "valid": np.ones((1, 2), bool)}, r"valid must be a bool mask of shape"),
        ({"max_gap": 0.01, "valid": np.ones((1, 3), int)}, r"got shape \(1, 3\) dtype int"),
    ],
)
def test_bad_options_are_rejected(kwargs, match):
    with pytest.raises(InputError, match=match):
        segment_points(_row([1.0, 1.0, 1.0]), **kwargs)


def test_unorganized_clouds_are_rejected():
    with pytest.raises(InputError, match=r"organized \(H, W, 3\) cloud.*Unorganized"):
        segment_points(np.zeros((10, 3)), max_gap=0.01)


def _random_grid(seed, shape=(37, 53)):
    """Smooth-ish surfaces with steps, NaN holes and noise: many regions, many unions."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0 : shape[0], 0 : shape[1]]
    z = 1.0 + 0.002 * rows + 0.05 * (rng.random(shape) < 0.15) + rng.normal(0, 0.002, shape)
    z[rng.random(shape) < 0.1] = np.nan
    xyz = np.stack([cols * 0.002 * z, rows * 0.002 * z, z], axis=-1).astype(np.float32)
    return xyz


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize(
    "options",
    [
        {"connectivity": 4},
        {"connectivity": 8},
        {"connectivity": 4, "depth_only": True},
        {"connectivity": 8, "min_size": 3, "max_size": 200},
    ],
)
def test_fast_path_equals_the_reference_on_random_grids(seed, options):
    xyz = _random_grid(seed)
    valid = np.random.default_rng(seed + 100).random(xyz.shape[:2]) < 0.95
    ok = np.isfinite(xyz).all(axis=2) & valid
    depth_only = options.pop("depth_only", False)
    mode = "depth" if depth_only else "euclidean"
    fast = segment_points(xyz, max_gap=0.006, mode=mode, valid=valid, **options)
    ref = segment_points_reference(xyz, ok, 0.006, depth_only=depth_only, **options)
    assert fast.max() > 5  # the grid is not trivial
    np.testing.assert_array_equal(fast, ref)


def test_region_indices_lists_flat_pixels_per_region():
    labels = np.array([[2, 0, 1], [1, 2, 2]])
    idx = region_indices(labels)
    assert [i.tolist() for i in idx] == [[2, 3], [0, 4, 5]]
    assert region_indices(np.zeros((2, 2), int)) == []


def test_region_indices_equals_the_argsort_reference():
    labels = segment_points(_random_grid(0), max_gap=0.006)
    for fast, ref in zip(region_indices(labels), region_indices_reference(labels), strict=True):
        np.testing.assert_array_equal(fast, ref)


def test_region_indices_rejects_negative_or_non_integer_labels():
    with pytest.raises(InputError, match="labels must be ≥ 0"):
        region_indices(np.array([[-1, 0]]))
    with pytest.raises(InputError, match=r"labels must be a \(H, W\) integer array"):
        region_indices(np.zeros((2, 2)))


def test_region_stats_sizes_centroids_and_boxes():
    xyz = np.arange(18, dtype=np.float64).reshape(2, 3, 3)
    stats = region_stats(np.array([[1, 1, 0], [0, 2, 1]]), xyz)
    np.testing.assert_array_equal(stats.size, [3, 1])
    np.testing.assert_allclose(stats.centroid[0], (xyz[0, 0] + xyz[0, 1] + xyz[1, 2]) / 3)
    np.testing.assert_array_equal(stats.bbox, [[0, 0, 1, 2], [1, 1, 1, 1]])


def test_region_stats_rejects_a_cloud_of_another_size():
    with pytest.raises(InputError, match="xyz has 4 points but labels has 6 pixels"):
        region_stats(np.ones((2, 3), int), np.zeros((4, 3)))
