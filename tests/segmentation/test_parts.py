"""`_parts`: a small part floating within the one region it touches joins it; kernels = numpy."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.containers import pieces_in_box
from rgbd_rbf.segmentation import segment_convex
from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference
from rgbd_rbf.segmentation._part_kernels import part_contacts, part_stats
from rgbd_rbf.segmentation._parts import (
    REACH,
    join_parts,
    part_contacts_reference,
    part_pairs,
    part_stats_reference,
)

#: the support: camera y points down; a row r of the grid lies 0.12 − 0.002 r above it
PLANE = np.array([0.0, -1.0, 0.0, 0.06], np.float32)
ON = (0.35, 0.02, 0.005)  # share, lift, rise


def _scene(handle_rows=(20, 45), handle_z=1.0, extra=None):
    """Labels and points: a body (1) standing on the support, a handle (2) at its right.

    Every region is a wall facing the camera at ``z`` = 1 m, pixels 2 mm apart; ``extra``:
    (rows, cols, label) of a further region.
    """
    height, width = 60, 60
    rows, cols = np.mgrid[0:height, 0:width]
    xyz = np.zeros((height, width, 3), np.float32)
    xyz[..., 0] = (cols - width / 2) * 0.002
    xyz[..., 1] = (rows - 30) * 0.002
    xyz[..., 2] = 1.0
    labels = np.zeros((height, width), np.int32)
    labels[10:60, 10:40] = 1  # rows 10-59: 0.10 down to 0.002 above the support
    labels[handle_rows[0] : handle_rows[1], 40:46] = 2
    xyz[..., 2] = np.where(labels == 2, np.float32(handle_z), xyz[..., 2])
    if extra is not None:
        (r0, r1), (c0, c1), label = extra
        labels[r0:r1, c0:c1] = label
    xyz[labels == 0] = np.nan
    return labels, xyz


def _join(labels, xyz, options=ON, reference=False, plane=PLANE):
    return join_parts(labels, xyz, 0.01, options, plane, reference=reference)


@pytest.mark.parametrize("reference", [False, True])
def test_a_handle_floating_beside_its_body_joins_it(reference):
    labels, xyz = _scene()
    out = _join(labels, xyz, reference=reference)
    np.testing.assert_array_equal(out, (labels > 0).astype(np.int32))


@pytest.mark.parametrize("reference", [False, True])
@pytest.mark.parametrize(
    ("case", "scene", "options"),
    [
        ("standing on the support", {"handle_rows": (30, 60)}, ON),
        ("behind, not touching", {"handle_z": 1.05}, ON),
        ("too large a share", {}, (0.05, 0.02, 0.005)),
        ("lower than the lift", {}, (0.35, 0.04, 0.005)),
        ("not higher than the body by the rise", {}, (0.35, 0.02, 0.04)),
        ("touching a second region", {"extra": ((10, 60), (46, 56), 3)}, ON),
    ],
)
def test_a_part_that_fails_one_test_stays_apart(reference, case, scene, options):
    labels, xyz = _scene(**scene)
    np.testing.assert_array_equal(_join(labels, xyz, options, reference), labels, err_msg=case)


@pytest.mark.parametrize("reference", [False, True])
def test_a_box_lying_on_top_of_another_stays_apart(reference):
    # rows 0-9 rise 0.10-0.12 above the support: above the body's top by more than the slack
    labels, xyz = _scene(handle_rows=(0, 0), extra=((0, 10), (15, 30), 2))
    np.testing.assert_array_equal(_join(labels, xyz, reference=reference), labels)


def test_share_zero_or_no_support_joins_nothing():
    labels, xyz = _scene()
    assert _join(labels, xyz, (0.0, 0.02, 0.005)) is labels
    assert _join(labels, xyz, plane=None) is labels
    assert part_pairs(labels, xyz, 0.01, ON, PLANE) == [(2, 1)]


def _random_frame(seed, height=40, width=50):
    """Blocky labels 0..R and points a few millimetres apart, some NaN."""
    rng = np.random.default_rng(seed)
    coarse = rng.integers(0, 9, (height // 5 + 1, width // 5 + 1)).astype(np.int32)
    labels = np.kron(coarse, np.ones((5, 5), np.int32))[:height, :width]
    _, inverse = np.unique(labels, return_inverse=True)  # dense 0..R
    labels = inverse.reshape(height, width).astype(np.int32)
    rows, cols = np.mgrid[0:height, 0:width]
    xyz = np.stack([cols * 0.003, rows * 0.003, 1.0 + 0.01 * labels], axis=-1).astype(np.float32)
    xyz += rng.normal(0, 0.003, xyz.shape).astype(np.float32)
    xyz[rng.random((height, width)) < 0.05] = np.nan
    plane = np.array([0.1, -0.98, 0.17, 0.3], np.float32)
    return labels, xyz, plane


@pytest.mark.parametrize("seed", range(4))
def test_the_compiled_passes_equal_the_numpy_references(seed):
    labels, xyz, plane = _random_frame(seed)
    assert labels.min() == 0
    n = int(labels.max())
    flat, pts = labels.ravel(), xyz.reshape(-1, 3)
    count, low, high = (
        np.empty(n + 1, np.int64),
        np.empty(n + 1, np.float32),
        np.empty(n + 1, np.float32),
    )
    part_stats(flat, pts, plane, count, low, high)
    expected = part_stats_reference(flat, pts, plane, n)
    for got, want in zip((count, low, high), expected, strict=True):
        np.testing.assert_array_equal(got, want)
    row = np.full(n + 1, -1, np.int32)
    row[1::2] = np.arange(row[1::2].size, dtype=np.int32)  # every other region a candidate
    gap2 = np.float32(0.008) ** 2
    want = part_contacts_reference(flat, pts, labels.shape[1], gap2, row, row[1::2].size)
    assert want.sum() > 0
    everything = np.empty_like(want)  # no candidate decided early: every count complete
    part_contacts(flat, pts, labels.shape[1], REACH, gap2, row, np.iinfo(np.int32).max, everything)
    np.testing.assert_array_equal(everything, want)
    for enough in (1, 3, 10):
        out = np.empty_like(want)
        part_contacts(flat, pts, labels.shape[1], REACH, gap2, row, enough, out)
        decided = (want >= enough).sum(axis=1) >= 2  # they touch two regions
        np.testing.assert_array_equal(out[~decided], want[~decided])
        assert ((out[decided] >= enough).sum(axis=1) >= 2).all()
        assert (out <= want).all()
        assert decided.any() and not decided.all()
    options = (0.9, 0.0, 0.0)
    assert part_pairs(labels, xyz, 0.008, options, plane) == part_pairs(
        labels, xyz, 0.008, options, plane, reference=True
    )


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"part_share": -0.1}, r"part_share must be a share in \[0, 1\] \(0: off\)"),
        ({"part_share": 1.5}, r"part_share must be a share in \[0, 1\]"),
        ({"part_lift": -0.01}, r"part_lift must be a height ≥ 0 in metres"),
        ({"part_rise": float("nan")}, r"part_rise must be a height ≥ 0 in metres"),
    ],
)
def test_bad_part_options_are_refused(options, match):
    with pytest.raises(InputError, match=match):
        segment_convex(np.zeros((4, 5, 3), np.float32), **options)


#: the desk mug's annotated box on frame 25 (top, bottom, left, right)
MUG_BOX = (173, 272, 383, 482)


@pytest.mark.real
@pytest.mark.shared
def test_the_desk_mug_handle_joins_its_body_and_the_passes_equal_the_reference(desk_frame_25):
    d = desk_frame_25
    options = dict(part_share=0.35, part_lift=0.02, part_rise=0.005)
    off = segment_convex(d.xyz, valid=d.found.valid, support=d.support, part_share=0.0)
    on = segment_convex(d.xyz, valid=d.found.valid, support=d.support, **options)
    every = np.ones(off.shape, bool)
    assert pieces_in_box(off, MUG_BOX, every) == 2 and pieces_in_box(on, MUG_BOX, every) == 1
    assert on.max() < off.max()
    reference = segment_convex_reference(d.xyz, d.ok, **{**d.defaults, **options}, plane=d.plane)
    np.testing.assert_array_equal(on, reference)
    without = segment_convex(d.xyz, valid=d.found.valid, **options)  # no support: no heights
    np.testing.assert_array_equal(without, segment_convex(d.xyz, valid=d.found.valid))
