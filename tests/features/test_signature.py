import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import (
    FEATURE_GROUPS,
    SIGNATURE_NAMES,
    compute_signature,
    compute_signatures,
    pca_box_extents,
    signatures_from_labels,
)

INVARIANT = [*FEATURE_GROUPS["size"], *FEATURE_GROUPS["mass"], *FEATURE_GROUPS["colour_var"]]


def box_grid(dims=(0.30, 0.20, 0.10), n=(7, 5, 3)):
    """Points on a regular grid filling a box: its PCA axes are the box axes."""
    axes = [np.linspace(0.0, d, k) for d, k in zip(dims, n, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)


def random_colours(n, seed=0):
    return np.random.default_rng(seed).integers(0, 256, size=(n, 3), dtype=np.uint8)


def test_names_and_groups_are_fixed():
    assert len(SIGNATURE_NAMES) == 12
    assert SIGNATURE_NAMES[:6] == ("size_1", "size_2", "size_3", "mass_1", "mass_2", "mass_3")
    assert FEATURE_GROUPS == {
        "size": (0, 1, 2),
        "mass": (3, 4, 5),
        "colour_mean": (6, 7, 8),
        "colour_var": (9, 10, 11),
    }


def test_box_extents_and_mass_are_exact():
    points = box_grid()
    sig = compute_signature(points, random_colours(len(points)))
    np.testing.assert_allclose(sig[:3], [0.30, 0.20, 0.10], atol=1e-12)
    # variance of k evenly spaced values over [0, d]: d² (k + 1) / (12 (k − 1))
    expected = [d * d * (k + 1) / (12 * (k - 1)) for d, k in ((0.3, 7), (0.2, 5), (0.1, 3))]
    np.testing.assert_allclose(sig[3:6], expected, rtol=1e-10)


def test_rotated_translated_box_keeps_its_extents():
    rotation = Rotation.from_euler("xyz", [30, -50, 100], degrees=True).as_matrix()
    points = box_grid() @ rotation.T + [1.5, -2.0, 0.8]
    np.testing.assert_allclose(pca_box_extents(points), [0.30, 0.20, 0.10], atol=1e-12)


def test_paper_units_are_millimetres():
    points = box_grid()
    colours = random_colours(len(points))
    si = compute_signature(points, colours)
    paper = compute_signature(points, colours, units="paper")
    np.testing.assert_allclose(paper[:3], si[:3] * 1e3)
    np.testing.assert_allclose(paper[3:6], si[3:6] * 1e6)
    np.testing.assert_array_equal(paper[6:], si[6:])


def test_one_point_has_zero_size_and_mass():
    sig = compute_signature(np.array([[0.1, 0.2, 0.9]]), np.array([[10, 200, 30]], np.uint8))
    np.testing.assert_array_equal(sig[:6], 0.0)
    np.testing.assert_array_equal(sig[9:], 0.0)


def test_collinear_points_have_one_extent_and_one_variance():
    t = np.linspace(0.0, 1.0, 11)
    direction = np.array([1.0, 2.0, 2.0]) / 3.0
    points = np.outer(t, direction) * 0.5 + [0.1, 0.0, 1.0]
    sig = compute_signature(points, random_colours(11))
    np.testing.assert_allclose(sig[:3], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(sig[3], np.var(t * 0.5), rtol=1e-10)
    np.testing.assert_allclose(sig[4:6], 0.0, atol=1e-15)


def test_hue_wraps_around_in_degrees_mode():
    # 350° and 10° at full saturation and value
    colours = np.array([[255, 0, 43], [255, 43, 0]], np.uint8)
    points = np.array([[0.0, 0.0, 1.0], [0.01, 0.0, 1.0]])
    sig = compute_signature(points, colours, colour="degrees")
    assert sig[6] == pytest.approx(0.0, abs=1e-9)
    assert sig[7:9].tolist() == [1.0, 1.0]
    cart = compute_signature(points, colours)
    assert cart[6] > 0.98 and cart[7] == pytest.approx(0.0, abs=1e-12)


def test_all_black_region_has_hue_zero_and_cartesian_origin():
    points = box_grid(n=(2, 2, 2))
    black = np.zeros((len(points), 3), np.uint8)
    degrees = compute_signature(points, black, colour="degrees", units="paper")
    np.testing.assert_array_equal(degrees[6:], 0.0)
    np.testing.assert_array_equal(compute_signature(points, black)[6:], 0.0)


def test_grey_region_sits_on_the_axis():
    points = box_grid(n=(2, 2, 2))
    grey = np.full((len(points), 3), 128, np.uint8)
    np.testing.assert_allclose(compute_signature(points, grey)[6:9], [0, 0, 128 / 255])


def _random_rotation(seed):
    return Rotation.random(random_state=seed).as_matrix()


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shift=st.tuples(*[st.floats(-5.0, 5.0)] * 3),
    n=st.integers(4, 60),
)
def test_size_mass_and_colour_variance_are_rotation_and_translation_invariant(seed, shift, n):
    rng = np.random.default_rng(seed)
    # anisotropic cloud: distinct eigenvalues so that the principal axes are well defined
    points = rng.normal(size=(n, 3)) * [0.3, 0.1, 0.03]
    colours = random_colours(n, seed)
    moved = points @ _random_rotation(seed).T + np.array(shift)
    before = compute_signature(points, colours)
    after = compute_signature(moved, colours)
    np.testing.assert_allclose(after[INVARIANT], before[INVARIANT], rtol=1e-6, atol=1e-9)


def _regions(seed=1, n_regions=6):
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 80, n_regions)
    sizes[0] = 1  # a one-point region
    points = [rng.normal(size=(k, 3)) * rng.uniform(0.01, 0.2, 3) + [0, 0, 0.8] for k in sizes]
    colours = [random_colours(k, seed + i) for i, k in enumerate(sizes)]
    return points, colours


@pytest.mark.parametrize("engine", ["numpy", "numba"])
@pytest.mark.parametrize("units", ["si", "paper"])
@pytest.mark.parametrize("colour", ["cartesian", "degrees"])
def test_batched_signatures_equal_the_one_region_reference(engine, units, colour):
    points, colours = _regions()
    batched = compute_signatures(points, colours, units=units, colour=colour, engine=engine)
    reference = np.array(
        [
            compute_signature(p, c, units=units, colour=colour)
            for p, c in zip(points, colours, strict=True)
        ]
    )
    np.testing.assert_allclose(batched, reference, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_signatures_from_labels_equal_the_reference(engine):
    rng = np.random.default_rng(3)
    h, w = 20, 30
    xyz = rng.normal(size=(h, w, 3)) * 0.1 + [0, 0, 1]
    rgb = random_colours(h * w, 3).reshape(h, w, 3)
    labels = rng.integers(0, 5, size=(h, w)).astype(np.int32)
    labels[labels == 3] = 0  # label 3 absent → NaN row
    xyz[labels == 0] = np.nan  # unlabelled pixels may lack depth
    got = signatures_from_labels(xyz, rgb, labels, engine=engine)
    assert got.shape == (4, 12)
    assert np.isnan(got[2]).all()
    for r in (1, 2, 4):
        inside = labels == r
        np.testing.assert_allclose(got[r - 1], compute_signature(xyz[inside], rgb[inside]))


def test_no_regions_give_an_empty_table():
    assert compute_signatures([], []).shape == (0, 12)
    xyz = np.zeros((2, 2, 3))
    assert signatures_from_labels(
        xyz, np.zeros((2, 2, 3), np.uint8), np.zeros((2, 2), int)
    ).shape == (0, 12)


@pytest.mark.parametrize(
    ("points", "colours", "match"),
    [
        (np.empty((0, 3)), np.empty((0, 3), np.uint8), "empty"),
        (
            np.zeros((3, 3)),
            np.zeros((2, 3), np.uint8),
            r"colors must have the shape of points \(3, 3\)",
        ),
        (np.array([[0.0, np.nan, 1.0]]), np.zeros((1, 3), np.uint8), "finite"),
        (np.zeros((3, 2)), np.zeros((3, 2), np.uint8), r"shape \(N, 3\); got \(3, 2\)"),
        (np.zeros((1, 3)), np.full((1, 3), 0.5), "uint8 RGB"),
        (np.zeros((1, 3)), np.full((1, 3), 300), "uint8 RGB"),
    ],
)
def test_bad_regions_raise_input_error(points, colours, match):
    with pytest.raises(InputError, match=match):
        compute_signature(points, colours)


def test_integer_colours_in_range_are_accepted():
    sig = compute_signature(np.zeros((1, 3)), np.array([[255, 0, 0]]))
    assert sig[6] == 1.0


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"units": "mm"}, "units must be 'si' or 'paper'; got 'mm'"),
        ({"colour": "hsv"}, "colour must be 'cartesian' or 'degrees'; got 'hsv'"),
    ],
)
def test_bad_options_raise_input_error(kwargs, match):
    with pytest.raises(InputError, match=match):
        compute_signature(np.zeros((1, 3)), np.zeros((1, 3), np.uint8), **kwargs)


def test_bad_engine_and_list_lengths_raise_input_error():
    points, colours = _regions()
    with pytest.raises(InputError, match="engine must be 'numba' or 'numpy'; got 'gpu'"):
        compute_signatures(points, colours, engine="gpu")
    with pytest.raises(InputError, match="one entry per region; got 6 and 5"):
        compute_signatures(points, colours[:5])


@pytest.mark.parametrize(
    ("xyz", "rgb", "labels", "match"),
    [
        (
            np.zeros((2, 2)),
            np.zeros((2, 2, 3), np.uint8),
            np.ones((2, 2), int),
            r"xyz must have shape \(H, W, 3\)",
        ),
        (
            np.zeros((2, 2, 3)),
            np.zeros((2, 3, 3), np.uint8),
            np.ones((2, 2), int),
            "rgb must have the shape",
        ),
        (
            np.zeros((2, 2, 3)),
            np.zeros((2, 2, 3), np.uint8),
            np.ones((2, 3), int),
            "labels must be integers",
        ),
        (
            np.zeros((2, 2, 3)),
            np.zeros((2, 2, 3), np.uint8),
            np.ones((2, 2)),
            "labels must be integers",
        ),
        (
            np.zeros((2, 2, 3)),
            np.zeros((2, 2, 3), np.uint8),
            -np.ones((2, 2), int),
            "labels must be ≥ 0",
        ),
        (
            np.full((2, 2, 3), np.nan),
            np.zeros((2, 2, 3), np.uint8),
            np.ones((2, 2), int),
            "finite wherever labels > 0",
        ),
    ],
)
def test_bad_label_inputs_raise_input_error(xyz, rgb, labels, match):
    with pytest.raises(InputError, match=match):
        signatures_from_labels(xyz, rgb, labels)
