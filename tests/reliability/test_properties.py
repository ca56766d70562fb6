"""Property-based tests (hypothesis) of geometry, segmentation and the signature.

Each property holds for every input of its strategy: random grids with NaN holes, random rigid
transforms, random point sets and colours. Fixed database-free settings keep the run short and
reproducible (``derandomize=True``: the same examples on every run).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rgbd_rbf.features import compute_signature
from rgbd_rbf.features.signature import signatures_from_labels
from rgbd_rbf.geometry import backproject, transform_points
from rgbd_rbf.io import CameraIntrinsics
from rgbd_rbf.segmentation import fit_plane_ransac, segment_points
from rgbd_rbf.segmentation._reference import segment_points_reference

FAST = settings(max_examples=50, deadline=None, derandomize=True, database=None)


# ------------------------------------------------------------------ strategies


@st.composite
def depth_grids(draw, max_side: int = 12):
    """(H, W) float32 metres around 1 m, with NaN, zero and negative holes."""
    h, w = draw(st.integers(1, max_side)), draw(st.integers(1, max_side))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    depth = 1.0 + rng.normal(scale=draw(st.sampled_from([0.001, 0.005, 0.05])), size=(h, w))
    holes = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.1, 0.4, 0.9]))
    depth[holes] = rng.choice([np.nan, 0.0, -1.0], size=int(holes.sum()))
    return depth.astype(np.float32)


@st.composite
def organized_clouds(draw):
    """(H, W, 3) float32 points from a depth grid (NaN where no reading)."""
    depth = draw(depth_grids())
    h, w = depth.shape
    return backproject(depth, CameraIntrinsics(500.0, 500.0, w / 2, h / 2))


@st.composite
def rigid_transforms(draw):
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0, 0, 0])
    w, x, y, z = q / np.linalg.norm(q)
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = draw(st.lists(st.floats(-5, 5), min_size=3, max_size=3))
    return transform


@st.composite
def regions(draw, min_points: int = 4):
    """(N, 3) float64 metres in a 0.3 m box, and (N, 3) uint8 colours."""
    n = draw(st.integers(min_points, 200))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    scale = np.array(draw(st.lists(st.floats(0.005, 0.3), min_size=3, max_size=3)))
    points = rng.normal(size=(n, 3)) * scale + [0.0, 0.0, 1.0]
    colors = rng.integers(0, 256, size=(n, 3), dtype=np.uint8)
    return points, colors


# ------------------------------------------------------------------ geometry


@FAST
@given(depth_grids(), st.floats(100, 1000), st.floats(-5, 20), st.floats(-5, 20))
def test_backprojection_inverts_the_pinhole(depth, f, cx, cy):
    xyz = backproject(depth, CameraIntrinsics(f, f * 1.01, cx, cy))
    valid = depth > 0
    assert xyz.shape == (*depth.shape, 3) and xyz.dtype == np.float32
    assert np.isnan(xyz[~valid]).all()
    assert np.array_equal(xyz[..., 2][valid], depth[valid])
    rows, cols = np.nonzero(valid)
    np.testing.assert_allclose(xyz[valid][:, 0] * f / depth[valid] + cx, cols, atol=1e-3)
    np.testing.assert_allclose(xyz[valid][:, 1] * f * 1.01 / depth[valid] + cy, rows, atol=1e-3)


@FAST
@given(rigid_transforms(), arrays(np.float64, (7, 3), elements=st.floats(-10, 10)))
def test_rigid_transforms_keep_distances_and_invert(transform, points):
    points = points.copy()
    points[0] = np.nan
    moved = transform_points(points, transform)
    assert np.isnan(moved[0]).all()
    d0 = np.linalg.norm(points[1:, None] - points[None, 1:], axis=-1)
    d1 = np.linalg.norm(moved[1:, None] - moved[None, 1:], axis=-1)
    np.testing.assert_allclose(d1, d0, atol=1e-9)
    back = transform_points(moved, np.linalg.inv(transform))
    np.testing.assert_allclose(back[1:], points[1:], atol=1e-9)


@FAST
@given(rigid_transforms(), st.integers(0, 2**32 - 1), st.floats(0.0, 0.4))
def test_ransac_finds_an_exact_plane_among_outliers(transform, seed, outlier_share):
    rng = np.random.default_rng(seed)
    n = 600
    on_plane = np.column_stack([rng.uniform(-1, 1, (n, 2)), np.zeros(n)])  # z = 0 plane
    n_out = int(outlier_share * n)
    outliers = rng.uniform(-1, 1, (n_out, 3)) + np.array([0.0, 0.0, 0.5])
    points = transform_points(np.vstack([on_plane, outliers]), transform)
    fit = fit_plane_ransac(points, distance=0.005, random_state=0)
    normal = transform[:3, :3] @ [0.0, 0.0, 1.0]
    assert abs(float(fit.normal @ normal)) > 1 - 1e-6
    assert abs(np.linalg.norm(fit.normal) - 1) < 1e-9 and fit.offset >= 0
    assert fit.inliers[:n].all()  # every exact plane point is an inlier


# ------------------------------------------------------------------ segmentation

segment_options = st.fixed_dictionaries({
    "max_gap": st.sampled_from([0.002, 0.006, 0.02, 0.1]),
    "connectivity": st.sampled_from([4, 8]),
    "min_size": st.integers(1, 5),
    "max_size": st.one_of(st.none(), st.integers(5, 60)),
})  # fmt: skip


@FAST
@given(organized_clouds(), segment_options, st.sampled_from(["euclidean", "depth"]))
def test_segmentation_fast_path_equals_reference(xyz, options, mode):
    labels = segment_points(xyz, mode=mode, **options)
    ok = np.isfinite(xyz).all(axis=2)
    ref = segment_points_reference(xyz, ok, depth_only=mode == "depth", **options)
    assert np.array_equal(labels, ref)


@FAST
@given(organized_clouds(), segment_options)
def test_segmentation_labels_are_consecutive_sized_and_in_raster_order(xyz, options):
    labels = segment_points(xyz, **options)
    assert labels.dtype == np.int32 and labels.shape == xyz.shape[:2]
    assert (labels[~np.isfinite(xyz).all(axis=2)] == 0).all()
    flat = labels.ravel()
    kept = np.unique(flat[flat > 0])
    assert np.array_equal(kept, np.arange(1, len(kept) + 1))
    sizes = np.bincount(flat)[1:]
    assert (sizes >= options["min_size"]).all()
    if options["max_size"] is not None:
        assert (sizes <= options["max_size"]).all()
    first = [int(np.flatnonzero(flat == k)[0]) for k in kept]
    assert first == sorted(first)


def _canonical(labels: np.ndarray) -> np.ndarray:
    """Relabel by order of first appearance in raster order (partition only)."""
    flat = labels.ravel()
    out = np.zeros_like(flat)
    mapping: dict[int, int] = {}
    for i, v in enumerate(flat):
        if v:
            out[i] = mapping.setdefault(int(v), len(mapping) + 1)
    return out.reshape(labels.shape)


@FAST
@given(organized_clouds(), segment_options)
def test_segmentation_partition_survives_transposition(xyz, options):
    labels = segment_points(xyz, **options)
    transposed = segment_points(np.ascontiguousarray(xyz.transpose(1, 0, 2)), **options)
    assert np.array_equal(_canonical(transposed.T), _canonical(labels))


@FAST
@given(organized_clouds(), st.integers(0, 2**32 - 1))
def test_signatures_from_labels_equal_per_region_signatures(xyz, seed):
    labels = segment_points(xyz, max_gap=0.02, min_size=4)
    rgb = np.random.default_rng(seed).integers(0, 256, (*xyz.shape[:2], 3), dtype=np.uint8)
    batch = signatures_from_labels(xyz, rgb, labels)
    assert batch.shape == (int(labels.max()), 12)
    for k in range(1, int(labels.max()) + 1):
        one = compute_signature(xyz[labels == k].astype(np.float64), rgb[labels == k])
        np.testing.assert_allclose(batch[k - 1], one, rtol=1e-6, atol=1e-9)


# ------------------------------------------------------------------ signature


@FAST
@given(regions(), st.integers(0, 2**32 - 1))
def test_signature_ignores_point_order(region, seed):
    points, colors = region
    order = np.random.default_rng(seed).permutation(len(points))
    np.testing.assert_allclose(
        compute_signature(points[order], colors[order]), compute_signature(points, colors),
        rtol=1e-9, atol=1e-12,
    )  # fmt: skip


@FAST
@given(regions(), rigid_transforms())
def test_shape_entries_ignore_the_frame_and_colour_entries_ignore_shape(region, transform):
    points, colors = region
    base = compute_signature(points, colors)
    moved = compute_signature(transform_points(points, transform), colors)
    np.testing.assert_allclose(moved[:6], base[:6], rtol=1e-6, atol=1e-10)
    assert np.array_equal(moved[6:], base[6:])


@FAST
@given(regions(), st.floats(0.1, 10))
def test_signature_scales_and_orders(region, k):
    points, colors = region
    sig = compute_signature(points, colors)
    scaled = compute_signature(points * k, colors)
    np.testing.assert_allclose(scaled[:3], sig[:3] * k, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(scaled[3:6], sig[3:6] * k * k, rtol=1e-6, atol=1e-12)
    for group in (sig[0:3], sig[3:6], sig[9:12]):
        assert (group >= -1e-12).all() and (np.diff(group) <= 1e-12).all()
    assert (np.abs(sig[6:8]) <= 1 + 1e-12).all() and 0 <= sig[8] <= 1
    paper = compute_signature(points, colors, units="paper")
    np.testing.assert_allclose(paper[:3], sig[:3] * 1e3, rtol=1e-9)
    np.testing.assert_allclose(paper[3:6], sig[3:6] * 1e6, rtol=1e-9)
