"""`_ransac.fit_params` against its step-by-step reference: the same draws, the same plane."""

import numpy as np
import pytest

from rgbd_rbf.errors import NoPlaneFoundError
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation._ransac import DEFAULTS, RansacSettings, fit_params
from rgbd_rbf.segmentation._ransac_reference import fit_params_reference


def _outcome(fit, pts, settings, rng):
    try:
        return fit(pts, settings, rng)
    except NoPlaneFoundError as err:
        return str(err), None


def _both(pts, settings, seed):
    fast_rng, ref_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    fast = _outcome(fit_params, pts, settings, fast_rng)
    ref = _outcome(fit_params_reference, pts, settings, ref_rng)
    assert fast_rng.bit_generator.state == ref_rng.bit_generator.state  # the same draws
    return fast, ref


def _cloud(seed, n, outliers):
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    basis = np.linalg.svd(normal[None])[2][1:]
    pts = rng.uniform(-1, 1, (n, 2)) @ basis + rng.uniform(0.5, 2) * normal
    pts += rng.normal(0, 0.003, pts.shape)
    k = int(outliers * n)
    pts[:k] = rng.uniform(-1, 1, (k, 3))
    pts[rng.random(n) < 0.1] = np.nan
    return pts.astype(np.float32)


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize(("n", "outliers"), [(300, 0.2), (6000, 0.5), (30_000, 0.7)])
def test_fit_is_bit_identical_to_the_reference(seed, n, outliers):
    (normal, offset), (ref_normal, ref_offset) = _both(_cloud(seed, n, outliers), DEFAULTS, seed)
    if ref_offset is None:  # no plane: the same message
        assert (normal, offset) == (ref_normal, ref_offset)
    else:
        assert normal.tobytes() == ref_normal.tobytes() and offset == ref_offset


def test_no_plane_raises_the_same():
    pts = _cloud(0, 2000, 1.0)
    settings = RansacSettings(min_inlier_fraction=0.9)
    with pytest.raises(NoPlaneFoundError, match="no dominant plane") as fast:
        fit_params(pts, settings, np.random.default_rng(0))
    with pytest.raises(NoPlaneFoundError) as ref:
        fit_params_reference(pts, settings, np.random.default_rng(0))
    assert str(fast.value) == str(ref.value)


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("name", ["test/test60.pcd", "learn/learn0.pcd", "test/test44.pcd"])
def test_real_frames_fit_bit_identically(shared_data, name):
    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl" / name).xyz, np.float32)
    for seed in range(3):
        (normal, offset), (ref_normal, ref_offset) = _both(xyz, DEFAULTS, seed)
        assert normal.tobytes() == ref_normal.tobytes() and offset == ref_offset


def test_collinear_candidates_are_skipped_as_the_reference_does():
    # a line with a few points off it: many triples are collinear, some give a plane
    rng = np.random.default_rng(3)
    pts = np.zeros((400, 3))
    pts[:, 0] = rng.uniform(-1, 1, 400)
    pts[:8] = rng.uniform(-1, 1, (8, 3))
    settings = RansacSettings(min_inlier_fraction=0.0)
    for seed in range(5):
        (normal, offset), (ref_normal, ref_offset) = _both(pts.astype(np.float32), settings, seed)
        assert normal.tobytes() == ref_normal.tobytes() and offset == ref_offset
