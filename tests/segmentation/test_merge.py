"""`_merge`: wider creases and the join of convex neighbours, against their references."""

import inspect

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import remove_support_planes, segment_convex
from rgbd_rbf.segmentation._convexity_reference import gap_prefix_reference, normals_reference
from rgbd_rbf.segmentation._merge import (
    DENSE_PAIRS,
    MIN_LINKS,
    join_convex_neighbours,
    joined_pairs,
    joined_pairs_reference,
    widen_creases_reference,
    wider_creases,
)

DEFAULTS = {  # the public defaults, with grow_iterations' default made explicit
    k: p.default
    for k, p in inspect.signature(segment_convex).parameters.items()
    if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
}
DEFAULTS["grow_iterations"] = 2 * DEFAULTS["crease_reach"] + 4


def _planks(opening, height=40, width=60, pitch=0.003):
    """Two planks meeting down column width // 2: a V (opening > 0), a ridge (< 0), flat (0)."""
    cols = np.arange(width) - width // 2
    xyz = np.zeros((height, width, 3), np.float32)
    xyz[..., 0] = cols * pitch
    xyz[..., 1] = (np.arange(height)[:, None] - height // 2) * pitch
    xyz[..., 2] = 1.0 - opening * np.abs(cols) * pitch
    return xyz


def _join(xyz, labels, share, reference=False):
    ok = np.isfinite(xyz).all(axis=2)
    rows, cols = gap_prefix_reference(xyz, ok, np.float32(0.05) ** 2)
    normals, has = normals_reference(xyz, rows, cols, 4)
    return join_convex_neighbours(
        labels, xyz, normals, has, (rows, cols), (8, 0.01, 30.0, share), reference=reference
    )


def _halves(shape):
    labels = np.ones(shape, np.int32)
    labels[:, shape[1] // 2 :] = 2
    return labels


@pytest.mark.parametrize("reference", [False, True])
def test_halves_of_a_ridge_or_a_plane_join_but_not_of_a_v(reference):
    for opening, joined in ((-1.0, True), (0.0, True), (1.0, False)):
        xyz = _planks(opening)
        out = _join(xyz, _halves(xyz.shape[:2]), 0.5, reference)
        assert (out.max() == 1) == joined, opening


def test_share_zero_joins_nothing_and_returns_the_labels():
    xyz = _planks(-1.0)
    labels = _halves(xyz.shape[:2])
    assert _join(xyz, labels, 0.0) is labels


def test_wider_creases_equal_the_reference_on_random_masks():
    rng = np.random.default_rng(0)
    has = rng.random((50, 70)) > 0.2
    seeds = has & (rng.random((50, 70)) > 0.1)
    for width in (1, 2, 3):
        np.testing.assert_array_equal(
            wider_creases(seeds, has, width), widen_creases_reference(seeds, has, width)
        )
    assert wider_creases(seeds, has, 0) is seeds


def test_wider_creases_from_the_listed_crease_pixels_equal_the_reference():
    from rgbd_rbf.segmentation._merge import widen_listed_into

    rng = np.random.default_rng(1)
    has = rng.random((50, 70)) > 0.2
    seeds = has & (rng.random((50, 70)) > 0.1)
    creases = np.flatnonzero(has & ~seeds)
    room = np.full(seeds.size, -7, np.int64)  # a kept buffer: only the first n are read
    room[: creases.size] = creases
    for width in (0, 1, 2, 3):
        got = seeds.copy()
        widen_listed_into(got, room, creases.size, width)
        np.testing.assert_array_equal(got, widen_creases_reference(seeds, has, width))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_segment_convex_with_both_stages_equals_the_reference(seed):
    from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference

    rng = np.random.default_rng(seed)
    xyz = _planks(rng.choice([-1.0, 1.0]), height=60, width=90)
    xyz[..., 2] += rng.normal(0, 0.001, xyz.shape[:2]).astype(np.float32)
    xyz[rng.random(xyz.shape[:2]) < 0.02] = np.nan
    valid = rng.random(xyz.shape[:2]) > 0.01
    options = dict(min_size=5, normal_step=3, crease_reach=5, grow_iterations=8, min_seed=5,
                   crease_width=1, merge_share=0.5)  # fmt: skip
    ok = np.isfinite(xyz).all(axis=2) & valid
    full = {**DEFAULTS, **options}
    np.testing.assert_array_equal(
        segment_convex(xyz, valid=valid, **options), segment_convex_reference(xyz, ok, **full)
    )


@pytest.mark.real
@pytest.mark.shared
def test_both_stages_equal_the_reference_on_a_mixed_scene(shared_data):
    from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference

    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl/test/test48.pcd").xyz)
    valid = remove_support_planes(xyz).valid
    options = dict(crease_width=1, merge_share=0.5)
    labels = segment_convex(xyz, valid=valid, **options)
    assert labels.max() >= 5
    full = {**DEFAULTS, **options}
    ok = np.isfinite(xyz).all(axis=2) & valid
    np.testing.assert_array_equal(labels, segment_convex_reference(xyz, ok, **full))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"crease_width": -1}, r"crease_width must be an integer ≥ 0 \(pixels\)"),
        ({"crease_width": 1.5}, r"crease_width must be an integer ≥ 0 \(pixels\)"),
        ({"merge_share": 1.5}, r"merge_share must be a share in \[0, 1\] \(0: off\)"),
        ({"merge_share": float("nan")}, r"merge_share must be a share in \[0, 1\]"),
    ],
)
def test_bad_options_raise(options, match):
    with pytest.raises(InputError, match=match):
        segment_convex(_planks(1.0), **options)


@pytest.mark.parametrize("count", [2, 5])
def test_a_known_label_count_gives_the_same_join(count):
    # the caller's count (at least the largest label) spares the scan, not the result
    for opening in (-1.0, 1.0):
        xyz = _planks(opening)
        ok = np.isfinite(xyz).all(axis=2)
        rows, cols = gap_prefix_reference(xyz, ok, np.float32(0.05) ** 2)
        normals, has = normals_reference(xyz, rows, cols, 4)
        args = (_halves(xyz.shape[:2]), xyz, normals, has, (rows, cols), (8, 0.01, 30.0, 0.5))
        want = join_convex_neighbours(*args)
        got = join_convex_neighbours(*args, count=count)
        np.testing.assert_array_equal(got, want)
        assert (want.max() == 1) == (opening < 0)


@pytest.mark.parametrize(("n", "links"), [(5, 40), (60, 3000), (900, 5000), (20, 0)])
def test_the_compiled_count_of_joined_pairs_equals_numpys(n, links):
    rng = np.random.default_rng(n)
    a = rng.integers(1, n + 1, links).astype(np.int32)
    b = np.minimum(a + rng.integers(1, 4, links), n).astype(np.int32)  # neighbours' labels
    b[: links // 3] = a[: links // 3] - 1  # either way round, some links to label 0
    joins = rng.random(links) < rng.random(n + 1)[a]  # a share per region
    assert (n + 1) ** 2 > DENSE_PAIRS or n < 100  # both of the reference's counts are met
    for share in (0.0, 0.5, 0.65, 1.0):
        want = joined_pairs_reference(a, b, joins, n, share)
        assert joined_pairs(a, b, joins, n, share) == want
        keys = np.full(2 * links + 3, -5, np.int64)  # a stream's scratch, dirty
        assert joined_pairs(a, b, joins, n, share, keys) == want
        assert links == 0 or len(want) > 0


def test_a_pair_needs_its_share_of_at_least_min_links_links():
    a = np.array([1] * MIN_LINKS + [2] * (MIN_LINKS - 1), np.int32)
    b = a + 1
    joins = np.ones(a.size, bool)
    assert joined_pairs(a, b, joins, 3, 1.0) == [(1, 2)]  # (2, 3) has too few links
    joins[0] = False
    assert joined_pairs(a, b, joins, 3, 1.0) == []
    assert joined_pairs(a, b, joins, 3, (MIN_LINKS - 1) / MIN_LINKS) == [(1, 2)]


@pytest.mark.parametrize("seed", range(3))
def test_the_compiled_links_equal_the_reference_on_blocky_regions(seed):
    from rgbd_rbf.segmentation._merge import _compiled_links, boundary_links_reference

    # regions of every width across runs of eight (the scan skips uniform stretches), some
    # touching the last row and column, on a bumpy surface with a few holes
    rng = np.random.default_rng(seed)
    xyz = _planks(0.3 * (seed - 1), height=37, width=75)
    xyz[..., 2] += rng.normal(0, 0.0005, xyz.shape[:2]).astype(np.float32)
    xyz[rng.random(xyz.shape[:2]) < 0.01] = np.nan
    labels = np.zeros(xyz.shape[:2], np.int32)
    for r in range(1, 12):
        top, left = rng.integers(0, 33), rng.integers(0, 70)
        h, w = rng.integers(3, 20), rng.integers(1, 30)
        labels[top : top + h, left : left + w] = r
    ok = np.isfinite(xyz).all(axis=2)
    labels[~ok] = 0
    rows, cols = gap_prefix_reference(xyz, ok, np.float32(0.05) ** 2)
    normals, has = normals_reference(xyz, rows, cols, 4)
    tol = (np.float32(0.01) ** 2, np.float32(np.cos(np.radians(30.0))), np.float32(0.5))
    args = (labels, xyz, normals.reshape(-1, 3), has, (rows, cols), 8, tol)
    got = sorted(zip(*(v.tolist() for v in _compiled_links(*args)), strict=True))
    want = sorted(zip(*(v.tolist() for v in boundary_links_reference(*args)), strict=True))
    assert got == want and len(got) > 20
