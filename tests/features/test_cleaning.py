import numpy as np
import pytest

from rgbd_rbf.datasets import ManifestRow, load_object
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import clean_object_points, cleaned_points, pca_box_extents
from rgbd_rbf.io.uw import read_uw_crop


def plane(h, w, z):
    xyz = np.zeros((h, w, 3))
    xyz[..., 0], xyz[..., 1] = np.meshgrid(np.arange(w) * 0.002, np.arange(h) * 0.002)
    xyz[..., 2] = z
    return xyz


def test_keeps_the_largest_depth_connected_part():
    xyz = plane(6, 8, 0.8)
    xyz[1:3, 1:3, 2] = 2.5  # background seen through the mask: 4 px, far away
    xyz[5, 7, 2] = 1.3  # a flying pixel
    xyz[0, 0] = np.nan  # no reading
    keep = clean_object_points(xyz)
    expected = np.ones((6, 8), bool)
    expected[1:3, 1:3] = expected[5, 7] = expected[0, 0] = False
    np.testing.assert_array_equal(keep, expected)


def test_respects_the_mask_and_the_gap():
    xyz = plane(1, 6, 0.0)
    xyz[0, :, 2] = [0.80, 0.805, 0.81, 0.83, 0.835, 0.84]  # 2 cm step between 3rd and 4th
    assert clean_object_points(xyz, max_gap=0.01).tolist() == [[1, 1, 1, 0, 0, 0]]
    assert clean_object_points(xyz, max_gap=0.03).all()
    mask = np.array([[False, True, True, True, True, True]])
    assert clean_object_points(xyz, mask, max_gap=0.01).tolist() == [[0, 0, 0, 1, 1, 1]]


def test_diagonal_neighbours_are_not_connected():
    xyz = plane(2, 2, 0.8)
    mask = np.array([[True, False], [False, True]])
    assert clean_object_points(xyz, mask).sum() == 1


def test_nothing_valid_gives_an_empty_mask():
    assert not clean_object_points(np.full((3, 3, 3), np.nan)).any()


@pytest.mark.parametrize(
    ("xyz", "mask", "gap", "match"),
    [
        (np.zeros((4, 3)), None, 0.01, r"shape \(h, w, 3\); got \(4, 3\)"),
        (np.zeros((2, 2, 3)), np.ones((2, 3), bool), 0.01, r"mask must be bool of shape \(2, 2\)"),
        (np.zeros((2, 2, 3)), np.ones((2, 2)), 0.01, "mask must be bool"),
        (np.zeros((2, 2, 3)), None, 0.0, "max_gap must be a positive number of metres; got 0.0"),
        (np.zeros((2, 2, 3)), None, float("nan"), "max_gap must be a positive number"),
    ],
)
def test_bad_inputs_raise_input_error(xyz, mask, gap, match):
    with pytest.raises(InputError, match=match):
        clean_object_points(xyz, mask, max_gap=gap)


def largest_extent(points):
    return float(pca_box_extents(points)[0])


def uw_object_points(crop):
    return cleaned_points(crop.organized_points, crop.color, crop.mask)


@pytest.mark.real
def test_cleaning_shipped_banana_and_apple_views(test_data):
    figures = {}
    for name in ("apple_1_1_100", "apple_1_2_50", "apple_1_4_50", "banana_1_1_50", "banana_1_1_90"):
        crop = read_uw_crop(test_data / "uw" / f"{name}_crop.png")
        cleaned, colours = uw_object_points(crop)
        assert len(cleaned) == len(colours) > 0.9 * len(crop.points)
        figures[name] = (largest_extent(crop.points), largest_extent(cleaned))
    for name, (raw, clean) in figures.items():
        low, high = (0.07, 0.095) if name.startswith("apple") else (0.17, 0.20)
        assert low < clean < high, (name, clean)
        assert raw > 1.5 * clean
    # the dataset layer's uncleaned points are the crop's own
    ball = test_data / "uw" / "ball_1_1_1_crop.png"
    raw_points, _ = load_object(ManifestRow(ball, ""), clean=False)
    assert np.array_equal(raw_points, read_uw_crop(ball).points)


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize(
    ("category", "pattern", "raw_range", "clean_range"),
    [
        # measured: apple 375 vs 84 mm, banana 2,447 vs 177 mm (median largest extent)
        ("apple", "apple/apple_1/*_crop.png", (0.30, 0.45), (0.07, 0.09)),
        ("banana", "banana/*_crop.png", (2.0, 2.8), (0.17, 0.19)),
    ],
)
def test_cleaning_brings_median_extent_to_the_object_size(
    shared_data, category, pattern, raw_range, clean_range
):
    root = shared_data / "uw-rgbd-object-cv2015" / "rgbd-dataset"
    paths = sorted(root.glob(pattern))[::5]
    raw, clean = [], []
    for path in paths:
        crop = read_uw_crop(path, mask="optional")
        if not crop.mask_from_file:
            continue
        raw.append(largest_extent(crop.points))
        clean.append(largest_extent(uw_object_points(crop)[0]))
    assert raw_range[0] < np.median(raw) < raw_range[1]
    assert clean_range[0] < np.median(clean) < clean_range[1]
