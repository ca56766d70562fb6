"""`_containers`: a region seen over another's rim joins it; compiled scan = numpy reference."""

import inspect

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.containers import pieces_in_box
from rgbd_rbf.segmentation import SupportPlane, segment_convex
from rgbd_rbf.segmentation._containers import (
    _compiled_links,
    group_medians,
    join_containers,
    rim_links_reference,
)
from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference

DEFAULTS = {
    k: p.default
    for k, p in inspect.signature(segment_convex).parameters.items()
    if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
}
DEFAULTS["grow_iterations"] = 2 * DEFAULTS["crease_reach"] + 4


#: the support: camera y points down, heights are −y + 0.1 (metres)
PLANE = np.array([0.0, -1.0, 0.0, 0.1], np.float32)


def _mug(inside_cols=(15, 45), step=0.05, height=50, width=60, far_rim=0.0):
    """Labels and points: an outside wall (2) at 1 m below an inside (1) ``step`` behind.

    The inside's top row (the far rim) is level with the wall's top row (the near rim), plus
    ``far_rim`` metres; its lower rows go down into the container.
    """
    xyz = np.full((height, width, 3), np.nan, np.float32)
    rows, cols = np.mgrid[0:height, 0:width]
    xyz[..., 0] = (cols - width / 2) * 0.002
    xyz[..., 1] = (rows - height / 2) * 0.002
    labels = np.zeros((height, width), np.int32)
    labels[10:20, inside_cols[0] : inside_cols[1]] = 1
    labels[20:40, 10:50] = 2
    rim_y = (20 - height / 2) * 0.002
    xyz[..., 1] = np.where(labels == 1, rim_y - far_rim + (rows - 10) * 0.002, xyz[..., 1])
    xyz[..., 2] = np.where(labels == 1, 1.0 + step, np.where(labels == 2, 1.0, np.nan))
    xyz[labels == 0] = np.nan
    return labels, xyz


def _join(labels, xyz, options, reference=False, plane=PLANE):
    options = (*options, 0.01, 0.0, 0.0, 0.0)
    return join_containers(labels, xyz, 0.01, options, plane, reference=reference)


@pytest.mark.parametrize("reference", [False, True])
def test_an_inside_over_the_rim_joins_its_outside(reference):
    labels, xyz = _mug()
    out = _join(labels, xyz, (0.08, 1.25, 0.9), reference)
    assert out.max() == 1
    assert np.array_equal(out > 0, labels > 0)


@pytest.mark.parametrize("reference", [False, True])
@pytest.mark.parametrize(
    ("inside_cols", "step", "depth"),
    [((1, 45), 0.05, 0.08), ((15, 60), 0.05, 0.08), ((15, 45), 0.1, 0.08), ((15, 45), 0.005, 1.0)],
    ids=["wider-left", "wider-right", "too-deep", "touching"],
)
def test_no_join_when_wider_deeper_or_touching(inside_cols, step, depth, reference):
    # the outside spans columns 10-49: the inside may reach 8 columns past either side
    labels, xyz = _mug(inside_cols, step)
    out = _join(labels, xyz, (depth, 10.0, 0.9), reference)
    assert out is labels


@pytest.mark.parametrize("reference", [False, True])
def test_a_step_deeper_than_the_rim_is_wide_does_not_join(reference):
    labels, xyz = _mug(step=0.05)  # the wall in front is 40 px × 2 mm = 7.8 cm wide
    assert _join(labels, xyz, (1.0, 0.5, 0.9), reference) is labels
    out = _join(labels, xyz, (1.0, 0.7, 0.9), reference)
    assert out.max() == 1


@pytest.mark.parametrize("reference", [False, True])
def test_an_inside_hidden_by_two_regions_in_halves_stays_apart(reference):
    labels, xyz = _mug()
    labels[20:40, 30:50] = 3  # the wall in front is two regions, each hiding half the inside
    out = _join(labels, xyz, (0.08, 1.25, 0.9), reference)
    assert out is labels
    # at share 0.5 neither hides enough columns of it: the inside is wider than each
    assert _join(labels, xyz, (0.08, 1.25, 0.5), reference) is labels


def test_depth_zero_or_no_support_joins_nothing():
    labels, xyz = _mug()
    assert _join(labels, xyz, (0.0, 1.25, 0.9)) is labels
    assert _join(labels, xyz, (0.08, 1.25, 0.9), plane=None) is labels


@pytest.mark.parametrize("reference", [False, True])
def test_a_far_rim_higher_or_lower_than_the_near_rim_does_not_join(reference):
    for far_rim, joined in ((0.0, True), (0.008, True), (0.02, False), (-0.02, False)):
        labels, xyz = _mug(far_rim=far_rim)
        out = _join(labels, xyz, (0.08, 1.25, 0.9), reference)
        assert (out is not labels) == joined, far_rim


def _beside():
    """A region (1) 5 cm behind a wall (2), seen beside it: they meet across the grid's rows."""
    xyz = np.full((50, 60, 3), np.nan, np.float32)
    rows, cols = np.mgrid[0:50, 0:60]
    labels = np.zeros((50, 60), np.int32)
    labels[20:40, 10:50] = 2
    labels[22:28, 3:10] = 1
    xyz[..., 0] = (cols - 30) * 0.002
    xyz[..., 1] = np.where(labels == 1, -0.001, (rows - 25) * 0.002)  # level with the links
    xyz[..., 2] = np.where(labels == 1, 1.05, 1.0)
    xyz[labels == 0] = np.nan
    return labels, xyz


@pytest.mark.parametrize("reference", [False, True])
def test_a_region_beside_its_rim_joins_only_without_the_above_test(reference):
    labels, xyz = _beside()
    join = (0.08, 1.25, 0.9, 0.01)
    beside = join_containers(labels, xyz, 0.01, (*join, 0.0, 0.0, 0.0), PLANE, reference=reference)
    assert beside.max() == 1
    assert join_containers(labels, xyz, 0.01, (*join, 0.5, 0.0, 0.0), PLANE, reference) is labels
    labels, xyz = _mug()  # the inside over its rim: every link has it above
    over = join_containers(labels, xyz, 0.01, (*join, 1.0, 0.0, 0.0), PLANE, reference=reference)
    assert over.max() == 1
    # a camera looking straight down at the support sees no "up": nothing shows above
    down = np.array([0.0, 0.0, -1.0, 1.0], np.float32)
    assert join_containers(labels, xyz, 0.01, (*join, 0.5, 0.0, 0.0), down, reference) is labels


@pytest.mark.parametrize("reference", [False, True])
def test_an_inside_shallower_than_min_step_widths_does_not_join(reference):
    labels, xyz = _mug(step=0.05)  # the wall in front is 40 px × 2 mm = 7.8 cm wide: 0.64
    join = (0.08, 1.25, 0.9, 0.01, 0.0)
    out = join_containers(labels, xyz, 0.01, (*join, 0.6, 0.0), PLANE, reference=reference)
    assert out.max() == 1
    assert join_containers(labels, xyz, 0.01, (*join, 0.7, 0.0), PLANE, reference) is labels


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_the_scan_finds_the_reference_links_and_joins(seed):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 6, (40, 50)).astype(np.int32)
    labels = np.repeat(np.repeat(labels[::4, ::5], 4, axis=0), 5, axis=1)
    xyz = rng.normal(0, 0.01, (40, 50, 3)).astype(np.float32)
    xyz[..., 2] += 1.0 + 0.03 * labels
    xyz[rng.random((40, 50)) < 0.05] = np.nan
    xyz[:, 0] = np.nan  # labelled pixels without a point at a region's first column
    gap = np.float32(0.01)
    plane = np.array([0.1, -0.9, -0.3, 1.0], np.float32)
    plane[:3] /= np.linalg.norm(plane[:3])
    fast = _compiled_links(labels, xyz, gap, plane, int(labels.max()))
    slow = rim_links_reference(labels, xyz, gap, plane, int(labels.max()))
    assert fast[0].size > 20

    def key(links):
        return sorted(zip(*(column.tolist() for column in links[:5]), strict=True))

    assert key(fast) == key(slow)
    np.testing.assert_array_equal(fast[5], slow[5])
    joined = 0
    for options in ((0.08, 1.25, 0.3, 0.05, 0.0, 0.0, 0.0),
                    (0.08, 1.25, 0.6, 0.02, 0.0, 0.0, 0.0), (0.2, 0.5, 0.9, 0.1, 0.0, 0.0, 0.0),
                    (0.05, 3.0, 0.5, 0.5, 0.0, 0.0, 0.0), (0.2, 3.0, 0.3, 1.0, 0.0, 0.0, 0.0),
                    (0.2, 3.0, 0.3, 1.0, 0.5, 0.0, 0.0), (0.2, 3.0, 0.3, 1.0, 0.0, 0.3, 0.0),
                    (0.2, 3.0, 0.3, 1.0, 0.3, 0.2, 0.0)):  # fmt: skip
        fast_labels = join_containers(labels, xyz, 0.01, options, plane)
        np.testing.assert_array_equal(
            fast_labels, join_containers(labels, xyz, 0.01, options, plane, reference=True)
        )
        joined += fast_labels is not labels
    assert joined >= 1


def test_the_scan_makes_more_room_when_the_links_overflow(monkeypatch):
    from rgbd_rbf.segmentation import _containers

    labels, xyz = _mug()
    monkeypatch.setattr(_containers, "LINK_ROOM", 4)
    far, near, step, rim, way, extents = _compiled_links(labels, xyz, np.float32(0.01), PLANE, 2)
    assert far.size == 30 and set(far.tolist()) == {1} and set(near.tolist()) == {2}
    np.testing.assert_allclose(step, 0.05, atol=1e-6)
    np.testing.assert_allclose(rim, 0.11, atol=1e-6)  # the wall's top row, 11 cm up
    assert set(way.tolist()) == {-2}  # the inside lies above the wall on the grid
    np.testing.assert_array_equal(extents[1:, :2], [[15, 44], [10, 49]])
    np.testing.assert_allclose(extents[1:, 4], [0.11, 0.11], atol=1e-6)


@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize(
    "tests", [{}, {"container_above": 0.5, "container_min_step": 0.3}], ids=["three", "five"]
)
def test_segment_convex_with_the_join_equals_the_reference(seed, tests):
    rng = np.random.default_rng(seed)
    _, xyz = _mug()
    xyz = np.where(np.isfinite(xyz), xyz, np.float32(1.3))  # a wall far behind
    xyz[..., 2] += rng.normal(0, 0.0005, xyz.shape[:2]).astype(np.float32)
    options = {**dict(min_size=5, normal_step=3, crease_reach=5, grow_iterations=8,
                      min_seed=5, container_depth=0.08, container_share=0.9, container_rim=0.02,
                      container_above=0.0, container_min_step=0.0, container_bend=0.0),
               **tests}  # fmt: skip
    ok = np.isfinite(xyz).all(axis=2)
    support = SupportPlane(PLANE[:3].astype(np.float64), 0.1, np.zeros(ok.shape, bool), 0.0, True)
    labels = segment_convex(xyz, support=support, **options)
    full = {**DEFAULTS, **options}
    np.testing.assert_array_equal(labels, segment_convex_reference(xyz, ok, **full, plane=PLANE))
    off = segment_convex(xyz, support=support, **{**options, "container_depth": 0.0})
    assert labels.max() < off.max()
    np.testing.assert_array_equal(segment_convex(xyz, **options), off)  # no support: no join


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"container_depth": -0.1}, r"container_depth must be a distance ≥ 0 in metres"),
        ({"container_depth": float("nan")}, r"container_depth must be a distance ≥ 0"),
        ({"container_width": 0.0}, r"container_width must be a positive multiple"),
        ({"container_share": 0.0}, r"container_share must be a share in \(0, 1\]"),
        ({"container_share": 1.5}, r"container_share must be a share in \(0, 1\]"),
        ({"container_rim": -0.01}, r"container_rim must be a height ≥ 0 in metres"),
        ({"container_above": 1.5}, r"container_above must be a share in \[0, 1\]"),
        ({"container_above": float("nan")}, r"container_above must be a share"),
        ({"container_min_step": -0.1}, r"container_min_step must be a multiple ≥ 0"),
        ({"container_min_step": float("inf")}, r"container_min_step must be a multiple"),
    ],
)
def test_bad_container_options_are_refused(options, match):
    with pytest.raises(InputError, match=match):
        segment_convex(np.zeros((4, 5, 3), np.float32), **options)


def test_a_support_that_is_no_plane_is_refused():
    with pytest.raises(InputError, match=r"support must be a SupportPlane .* got tuple"):
        segment_convex(np.zeros((4, 5, 3), np.float32), support=((0.0, -1.0, 0.0), 0.1))


def test_a_support_without_a_finite_normal_is_refused():
    bad = SupportPlane(np.array([0.0, np.nan, 0.0]), 0.1, np.zeros((4, 5), bool), 0.0, True)
    with pytest.raises(InputError, match=r"support must be a plane with a finite \(3,\) normal"):
        segment_convex(np.zeros((4, 5, 3), np.float32), support=bad)


#: the desk mug's annotated box on frame 25 (top, bottom, left, right)
MUG_BOX = (173, 272, 383, 482)


@pytest.mark.real
@pytest.mark.shared
def test_the_desk_mug_inside_joins_its_body_and_the_scan_equals_the_reference(desk_frame_25):
    d = desk_frame_25
    options = dict(container_depth=0.12, container_width=1.25, container_share=0.9,
                   container_rim=0.01, container_above=0.0, container_min_step=0.0,
                   container_bend=0.0, part_share=0.0)  # fmt: skip
    off = segment_convex(d.xyz, valid=d.found.valid, support=d.support, container_depth=0.0,
                         part_share=0.0)  # fmt: skip
    on = segment_convex(d.xyz, valid=d.found.valid, support=d.support, **options)
    every = np.ones(off.shape, bool)
    # body, inside in two halves; the join brings both halves to the body
    assert pieces_in_box(off, MUG_BOX, every) == 3 and pieces_in_box(on, MUG_BOX, every) == 1
    reference = segment_convex_reference(d.xyz, d.ok, **{**d.defaults, **options}, plane=d.plane)
    np.testing.assert_array_equal(on, reference)


@pytest.mark.parametrize("seed", range(5))
def test_group_medians_equal_numpy_median_per_group(seed):
    rng = np.random.default_rng(seed)
    keys = rng.integers(0, 12, 400).astype(np.int64)
    values = rng.normal(size=400).astype(np.float32)
    values[rng.integers(0, 400, 3)] = np.nan  # a group holding a NaN has a NaN median
    values[:40] = np.round(values[:40], 1)  # ties
    wanted = rng.permutation(np.unique(keys))
    got = group_medians(keys, values, wanted)
    want = np.array([np.median(values[keys == k]) for k in wanted], np.float32)
    assert got.dtype == np.float32
    # equal values, NaN where numpy gives NaN (a middle zero's sign may differ: the
    # partition and the sort may order -0.0 and 0.0 apart, which no comparison sees)
    np.testing.assert_array_equal(got, want)
    assert np.isnan(want).any() and np.isfinite(want).any()
    sizes = np.array([np.count_nonzero(keys == k) for k in wanted])
    assert {0, 1} <= set(sizes % 2)  # both kinds of group were tested


def test_group_medians_of_an_absent_key_are_nan():
    """As ``np.median`` of an empty group: NaN (no comparison of the join holds for it)."""
    keys = np.array([5, 5, 9], np.int64)
    values = np.array([1.0, 3.0, 7.0], np.float32)
    got = group_medians(keys, values, np.array([9, 2, 5, 12], np.int64))
    np.testing.assert_array_equal(got, np.array([7.0, np.nan, 2.0, np.nan], np.float32))
    assert np.isnan(group_medians(keys[:0], values[:0], np.array([1], np.int64))).all()
