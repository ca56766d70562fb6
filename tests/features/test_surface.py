"""Surface cues: faces, arcs and domes told apart whatever the region's size."""

import numpy as np
import pytest

import rgbd_rbf.features.surface as surface
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import SURFACE_CUE_NAMES, surface_cues, surface_cues_of_regions
from rgbd_rbf.features import _surface_kernels as kernels
from rgbd_rbf.features.surface import region_surface_cues

RNG = np.random.default_rng(0)


def _plane(n: int = 40) -> np.ndarray:
    u, v = np.meshgrid(np.linspace(0, 0.2, n), np.linspace(0, 0.2, n))
    return np.c_[u.ravel(), v.ravel(), np.full(u.size, 1.0)]


def _box_corner(n: int = 30) -> np.ndarray:
    """Two faces of a box meeting at a right angle, seen from the corner."""
    a, h = np.meshgrid(np.linspace(0, 0.1, n), np.linspace(0, 0.1, n))
    left = np.c_[-a.ravel(), h.ravel(), 1 + a.ravel()]
    right = np.c_[a.ravel(), h.ravel(), 1 + a.ravel()]
    return np.vstack([left, right])


def _cylinder_side(radius: float = 0.05, n: int = 40) -> np.ndarray:
    t, h = np.meshgrid(np.linspace(-1.2, 1.2, n), np.linspace(0, 0.15, n))
    return np.c_[radius * np.sin(t.ravel()), h.ravel(), 1 - radius * np.cos(t.ravel())]


def _dome(radius: float = 0.05, n: int = 40) -> np.ndarray:
    t, p = np.meshgrid(np.linspace(-1.0, 1.0, n), np.linspace(-1.0, 1.0, n))
    x, y = np.sin(t) * np.cos(p), np.sin(p)
    z = -np.cos(t) * np.cos(p)
    return radius * np.c_[x.ravel(), y.ravel(), z.ravel()] + [0, 0, 1]


def test_names_match_the_cues() -> None:
    assert len(SURFACE_CUE_NAMES) == surface_cues(_plane()).shape[0] == 5


def test_a_plane_is_one_face_without_variation() -> None:
    mu2, mu3, share1, share2, variation = surface_cues(_plane())
    assert mu2 < 1e-9 and mu3 < 1e-9 and share1 == 1.0 and share2 == 0.0
    assert variation < 1e-9


def test_a_box_corner_is_two_faces() -> None:
    mu2, mu3, share1, share2, _ = surface_cues(_box_corner())
    assert share1 + share2 > 0.9 and min(share1, share2) > 0.35
    assert mu2 > 0.3 and mu3 < 0.01


def test_a_cylinder_turns_and_a_dome_turns_every_way() -> None:
    side, dome, corner = (
        surface_cues(_cylinder_side()),
        surface_cues(_dome()),
        surface_cues(_box_corner()),
    )
    assert side[2] < 0.5 and side[2] + side[3] < corner[2] + corner[3]
    assert side[1] < 0.01 < dome[1]


def test_the_cues_do_not_depend_on_size_or_position() -> None:
    points = _cylinder_side() + RNG.normal(0, 1e-4, (1600, 3))
    bigger = 3.0 * points + [0.5, -0.2, 2.0]
    np.testing.assert_allclose(surface_cues(bigger), surface_cues(points), atol=1e-9)


def test_non_finite_points_are_ignored() -> None:
    points = _plane()
    holed = np.vstack([points, np.full((5, 3), np.nan)])
    np.testing.assert_array_equal(surface_cues(holed), surface_cues(points))


@pytest.mark.parametrize(
    ("points", "message"),
    [(np.ones((20, 2)), r"\(N, 3\) points"), (np.ones((10, 3)), "at least 17 finite points")],
)
def test_bad_points_are_named(points: np.ndarray, message: str) -> None:
    with pytest.raises(InputError, match=message):
        surface_cues(points)


# -- the compiled kernel (`surface_cues_of_regions`) against the numpy reference ----------------
# Both pick the same neighbours (ties at the 16th distance to the earlier sample); the cues agree
# to 1e-12 (Jacobi rotations against LAPACK). Depth images tie often, so the real regions below
# check the tie rule too.

EXACT = 1e-12


def _batch(regions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    starts = np.r_[0, np.cumsum([len(r) for r in regions])].astype(np.int64)
    return np.ascontiguousarray(np.concatenate(regions)), starts


def _samples(region: np.ndarray) -> np.ndarray:
    P = np.asarray(region, np.float64)
    P = P[np.isfinite(P).all(axis=1)]
    return P[surface._spread(len(P), surface.SURFACE_SAMPLES)]


def _stable_nearest(P: np.ndarray) -> np.ndarray:
    """Every distance sorted, stable: the definition `nearest_samples` must meet."""
    gap = P[None, :, :] - P[:, None, :]
    d = gap[..., 0] ** 2 + gap[..., 1] ** 2 + gap[..., 2] ** 2
    return np.argsort(d, axis=1, kind="stable")[:, : surface.SURFACE_NEIGHBOURS]


def _tied(P: np.ndarray) -> bool:
    """Whether some sample's 16th and 17th nearest samples are equally far."""
    gap = P[:, None, :] - P[None, :, :]
    d = np.sort(gap[..., 0] ** 2 + gap[..., 1] ** 2 + gap[..., 2] ** 2, axis=1)
    k = surface.SURFACE_NEIGHBOURS
    return bool(len(P) > k and (d[:, k - 1] == d[:, k]).any())


def _check_against_reference(regions) -> int:
    """Kernel = reference to 1e-12, neighbours = a full stable sort; returns the tied regions."""
    got = surface_cues_of_regions(*_batch(regions))
    reference = np.array([surface_cues(r) for r in regions])
    np.testing.assert_allclose(got, reference, rtol=0, atol=EXACT)
    tied = 0
    for region in regions:
        P = _samples(region)
        np.testing.assert_array_equal(surface.nearest_samples(P), _stable_nearest(P))
        tied += _tied(P)
    return tied


def test_ties_go_to_the_earlier_sample_even_past_the_candidates():
    # 36 samples exactly as far from the first (squared distance 50): more ties than the
    # tree's 32 candidates, and farther ones after them
    from itertools import permutations, product

    shell = {p for a, b in ((1, 7), (5, 5)) for p in permutations((a, b, 0))}
    ring = sorted({(sx * x, sy * y, sz * z) for x, y, z in shell
                   for sx, sy, sz in product((1, -1), repeat=3)}, reverse=True)  # fmt: skip
    assert len(ring) == 36
    P = np.vstack([[0.0, 0.0, 0.0], np.array(ring, float), np.array(ring, float) * 3])
    near = surface.nearest_samples(P)
    np.testing.assert_array_equal(near, _stable_nearest(P))
    assert near[0].tolist() == list(range(16))


def test_the_kernel_repeats_the_constants_of_surface():
    assert kernels._SAMPLES == surface.SURFACE_SAMPLES
    assert kernels._NEIGHBOURS == surface.SURFACE_NEIGHBOURS
    assert kernels._CANDIDATES == surface.SURFACE_CANDIDATES
    assert np.cos(np.radians(surface.SURFACE_FLAT_ANGLE)) == kernels._COS_FLAT


def test_the_kernel_is_the_reference_on_exact_shapes():
    rng = np.random.default_rng(3)
    noisy = _cylinder_side() + rng.normal(0, 1e-4, (1600, 3))
    holed = np.vstack([_plane(), np.full((5, 3), np.nan)])
    holed[[3, 70, 400], 1] = np.inf
    small = _dome(n=12)  # 144 points: every one sampled, fewer than the candidates
    shapes = [_plane(), _box_corner(), _cylinder_side(), _dome(), noisy, holed, small]
    assert _check_against_reference(shapes) > 0  # the grids tie
    # float32 points are read as they are, as the reference reads them
    _check_against_reference([s.astype(np.float32) for s in shapes])


def test_the_numpy_engine_loops_the_reference():
    regions = [_plane(), _dome(), _box_corner()]
    got = surface_cues_of_regions(*_batch(regions), engine="numpy")
    np.testing.assert_array_equal(got, np.array([surface_cues(r) for r in regions]))


def test_regions_not_wanted_or_too_small_are_nan_rows():
    regions = [_plane(), _dome()[:16], np.empty((0, 3)), _dome(), _dome()]
    points, starts = _batch(regions)
    wanted = np.array([True, True, True, False, True])
    for engine in ("numba", "numpy"):
        got = surface_cues_of_regions(points, starts, wanted, engine=engine)
        assert got.shape == (5, len(SURFACE_CUE_NAMES))
        assert np.isnan(got[1:4]).all() and np.isfinite(got[[0, 4]]).all()
    assert surface_cues_of_regions(np.empty((0, 3)), [0]).shape == (0, 5)


@pytest.mark.real
def test_the_kernel_is_the_reference_on_the_sample_objects():
    from rgbd_rbf.datasets import load_sample_manifest, load_samples

    objects, _ = load_samples(load_sample_manifest())
    regions = [np.asarray(o.points, np.float64) for o in objects]
    assert len(regions) == 88
    assert _check_against_reference(regions) > 40  # depth images tie often
    _check_against_reference([r.astype(np.float32) for r in regions])
    one = region_surface_cues(regions[0])  # one region, as the feature table computes it
    np.testing.assert_allclose(one, surface_cues(regions[0]), rtol=0, atol=EXACT)


@pytest.mark.real
@pytest.mark.shared
def test_the_kernel_is_the_reference_on_desk_frame_regions(desk_folder):
    from rgbd_rbf.geometry.camera import backproject
    from rgbd_rbf.io import read_frame
    from rgbd_rbf.segmentation import segment_frame

    regions = []
    for n in (1, 3, 5):
        frame = read_frame(desk_folder / f"desk_1_{n}_depth.png")
        xyz = backproject(frame.depth, frame.intrinsics)
        labels = segment_frame(xyz).labels.ravel()
        regions += [xyz.reshape(-1, 3)[labels == r] for r in range(1, labels.max() + 1)]
    assert len(regions) > 30 and regions[0].dtype == np.float32
    assert _check_against_reference(regions) > 10


def test_jacobi_agrees_with_lapack():
    rng = np.random.default_rng(0)
    values, vectors = np.empty(3), np.empty((3, 3))
    for scale in (1e-8, 1.0, 1e6):
        for _ in range(200):
            B = rng.normal(size=(3, 3))
            A = scale * (B @ B.T)
            kernels._jacobi3(A.copy(), values, vectors)
            expected = np.linalg.eigvalsh(A)
            np.testing.assert_allclose(values, expected, rtol=0, atol=1e-14 * expected[-1])
            np.testing.assert_allclose(A @ vectors, vectors * values, atol=1e-14 * expected[-1])
            np.testing.assert_allclose(vectors.T @ vectors, np.eye(3), atol=1e-14)
    kernels._jacobi3(np.zeros((3, 3)), values, vectors)  # no surface: the reference's axes
    assert values.tolist() == [0.0] * 3 and vectors.tolist() == np.eye(3).tolist()


def test_other_arrays_are_left_to_the_numpy_loop():
    points, starts = _batch([_plane()])
    wanted = np.ones(1, bool)
    assert kernels.compiled_surface_cues(points, starts, wanted) is not None
    assert kernels.compiled_surface_cues(points.astype(np.float16), starts, wanted) is None
    assert kernels.compiled_surface_cues(points, starts.astype(np.int32), wanted) is None
    assert kernels.compiled_surface_cues(points, starts, wanted.astype(np.uint8)) is None
    assert kernels.compiled_surface_cues(points, starts + 1, wanted) is None  # past the end


@pytest.mark.parametrize(
    ("points", "starts", "wanted", "message"),
    [
        (np.ones((20, 2)), [0, 20], None, r"\(M, 3\) points; got shape \(20, 2\)"),
        (np.ones((20, 3)), [[0, 20]], None, r"starts must be \(n \+ 1,\)"),
        (np.ones((20, 3)), [], None, r"starts must be \(n \+ 1,\)"),
        (np.ones((20, 3)), [0, 21], None, r"at most 20 .*got \[0, 21\]"),
        (np.ones((20, 3)), [-1, 20], None, r"rise from 0 or more"),
        (np.ones((20, 3)), [0, 15, 10, 20], None, r"rise .*got \[0, 15, 10, 20\]"),
        (np.ones((20, 3)), [0, 20], [1], r"wanted must be \(1,\) bool.*got int64"),
        (np.ones((20, 3)), [0, 20], [True, False], r"wanted must be \(1,\) bool.*\(2,\)"),
    ],
)
def test_bad_regions_are_named(points, starts, wanted, message):
    with pytest.raises(InputError, match=message):
        surface_cues_of_regions(points, starts, wanted)


def test_a_bad_engine_is_named():
    with pytest.raises(InputError, match="engine must be 'numba' or 'numpy'; got 'c'"):
        surface_cues_of_regions(_plane(), [0, 1600], engine="c")  # type: ignore[arg-type]


# -- the neighbours: the reference and the kernel against a full stable sort ------------------
# Adversarial sets: exact ties everywhere, duplicates, the fewest points allowed, a line, and
# coordinates of very different scales; the real regions above check the tie rule as well.


def _kernel_nearest(P: np.ndarray) -> np.ndarray:
    """Each row's neighbours through the kernel's `_nearest`, guessing as `_normals` does."""
    S = np.ascontiguousarray(P.T, dtype=np.float64)
    m = S.shape[1]
    d, keep = np.empty(m), np.empty(m, np.int64)
    k = surface.SURFACE_NEIGHBOURS
    near, dist = np.empty((m, k), np.int64), np.empty(k)
    guess = np.inf
    for i in range(m):
        guess = 1.5 * kernels._nearest(S, m, i, guess, d, keep, dist, near[i])
    return near


def _shell() -> np.ndarray:
    """A point, 36 points exactly as far from it (squared 50), then 36 three times as far."""
    from itertools import permutations, product

    pairs = {p for a, b in ((1, 7), (5, 5)) for p in permutations((a, b, 0))}
    ring = sorted({(sx * x, sy * y, sz * z) for x, y, z in pairs
                   for sx, sy, sz in product((1, -1), repeat=3)}, reverse=True)  # fmt: skip
    return np.vstack([[0.0, 0.0, 0.0], np.array(ring, float), 3 * np.array(ring, float)])


_R = np.random.default_rng(5)
ADVERSARIAL = {
    "regular grid": np.stack(np.meshgrid(np.arange(20.0), np.arange(30.0), [0.0]), -1).reshape(
        -1, 3
    ),
    "cubic lattice": np.stack(np.meshgrid(*[np.arange(8.0)] * 3), -1).reshape(-1, 3)[:600],
    "shell of equal distances": _shell(),
    "duplicate points": np.repeat(_R.normal(size=(40, 3)), 15, axis=0),
    "every point the same": np.ones((30, 3)),
    "17 points": _R.normal(size=(17, 3)),
    "long thin line": np.c_[np.linspace(0, 100, 600), np.zeros(600), 1e-9 * np.arange(600)],
    "line with ties": np.c_[np.arange(600.0) % 97, np.zeros(600), np.zeros(600)],
    "very different scales": np.vstack(
        [1e-9 * _R.normal(size=(500, 3)), 1e6 * _R.normal(size=(100, 3))]
    ),
    "far from the origin": 1e7 + _R.normal(size=(600, 3)) * 1e-3,
    "a cluster and outliers": np.vstack([_R.normal(size=(590, 3)), 1e3 + np.eye(10, 3) * 50]),
    "quantised depth": np.round(_R.normal(size=(600, 3)) * 20) / 20,
}


@pytest.mark.parametrize("name", list(ADVERSARIAL))
def test_the_neighbours_are_a_stable_sort_on_adversarial_points(name):
    P = ADVERSARIAL[name]
    expected = _stable_nearest(P)
    np.testing.assert_array_equal(surface.nearest_samples(P), expected)
    np.testing.assert_array_equal(_kernel_nearest(P), expected)


def test_the_kernel_neighbours_are_a_stable_sort_when_distances_overflow():
    # inf distances tie, to the earlier sample (the reference's tree search finds no
    # neighbour there: only the kernel is checked)
    P = _R.normal(size=(100, 3)) * 1e307
    with np.errstate(over="ignore", invalid="ignore"):
        np.testing.assert_array_equal(_kernel_nearest(P), _stable_nearest(P))


def test_points_whose_squared_distances_overflow_are_one_error():
    P = _R.normal(size=(100, 3)) * 1e200
    with pytest.raises(InputError, match=r"squared distances are finite; got a spread of"):
        surface.nearest_samples(P)
    with pytest.raises(InputError, match=r"squared distances are finite"):
        surface.surface_cues(P)


@pytest.mark.real
def test_the_kernel_neighbours_are_a_stable_sort_on_the_sample_objects():
    from rgbd_rbf.datasets import load_sample_manifest, load_samples

    objects, _ = load_samples(load_sample_manifest())
    for o in objects:
        P = _samples(o.points)
        np.testing.assert_array_equal(_kernel_nearest(P), _stable_nearest(P))
