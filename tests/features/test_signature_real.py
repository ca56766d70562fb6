import numpy as np
import pytest

from rgbd_rbf.features import (
    FEATURE_GROUPS,
    clean_object_points,
    cleaned_points,
    compute_signature,
    compute_signatures,
    signatures_from_labels,
)
from rgbd_rbf.io.uw import read_uw_crop

pytestmark = pytest.mark.real

APPLES = ("apple_1_1_100", "apple_1_2_50", "apple_1_4_50")


def cleaned(test_data, name):
    crop = read_uw_crop(test_data / "uw" / f"{name}_crop.png")
    return cleaned_points(crop.organized_points, crop.color, crop.mask)


def test_red_apple_hue_jumps_in_degrees_but_not_in_cartesian_form(test_data):
    degrees = np.array(
        [compute_signature(*cleaned(test_data, n), colour="degrees") for n in APPLES]
    )
    cart = np.array([compute_signature(*cleaned(test_data, n)) for n in APPLES])
    hue = degrees[:, 6]
    # all within 20° of red (circularly), but as numbers they jump: 356°, 0.3°, 346°
    assert (np.minimum(hue, 360 - hue) < 20).all()
    assert np.ptp(hue) > 300
    mean = cart[:, list(FEATURE_GROUPS["colour_mean"])]
    assert (mean[:, 0] > 0.3).all()  # s·cos h: red
    assert np.ptp(mean[:, 1]) < 0.15  # s·sin h stays near 0 across passes
    assert np.ptp(mean, axis=0).max() < 0.3


@pytest.mark.parametrize(
    ("name", "low", "high"),
    [("ball_1_1_1", 40, 75), ("bowl_1_2_1", 180, 230), ("banana_1_1_90", 170, 200)],
)
def test_paper_units_give_object_sizes_in_millimetres(test_data, name, low, high):
    sig = compute_signature(*cleaned(test_data, name), units="paper")
    assert low < sig[0] < high
    assert sig[3] > sig[4] > sig[5] >= 0


def test_batched_signatures_of_real_crops_equal_the_reference(test_data):
    names = ["ball_1_1_1", "bowl_1_4_1", "banana_1_1_10", *APPLES]
    regions = [cleaned(test_data, n) for n in names]
    batched = compute_signatures([p for p, _ in regions], [c for _, c in regions])
    reference = np.array([compute_signature(p, c) for p, c in regions])
    np.testing.assert_allclose(batched, reference, rtol=1e-8, atol=1e-12)


def test_signatures_from_labels_on_a_crop_grid(test_data):
    crop = read_uw_crop(test_data / "uw" / "banana_1_1_50_crop.png")
    keep = clean_object_points(crop.organized_points, crop.mask)
    labels = keep.astype(np.int32)
    xyz = crop.organized_points
    for engine in ("numpy", "numba"):
        got = signatures_from_labels(xyz, crop.color, labels, engine=engine, units="paper")
        expected = compute_signature(xyz[keep], crop.color[keep], units="paper")
        np.testing.assert_allclose(got[0], expected, rtol=1e-8)
