"""The fast path against PCL's measured figures and the numpy reference, on real frames."""

import numpy as np
import pytest

from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import region_indices, segment_points
from rgbd_rbf.segmentation._reference import segment_points_reference

PCL_SCENE = "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd"
MOSD_FRAME = "osd-mosd-pcl/test/test33.pcd"


@pytest.fixture(scope="module")
def pcl_scene(shared_data):
    return read_pcd(shared_data / PCL_SCENE).xyz


@pytest.mark.shared
@pytest.mark.real
def test_pcl_scene_regions_match_pcl_organized_connected_components(pcl_scene):
    # PCL OrganizedConnectedComponentSegmentation + EuclideanClusterComparator, 0.01 m,
    # 4-neighbours, no plane removal: 2,912 regions, 31 with ≥ 50 points, largest 223,246
    labels = segment_points(pcl_scene, max_gap=0.01, connectivity=4, min_size=1)
    sizes = np.bincount(labels.ravel())[1:]
    assert labels.max() == 2912 and sizes.size == 2912
    assert int((sizes >= 50).sum()) == 31
    assert int(sizes.max()) == 223_246
    assert (labels > 0).sum() == np.isfinite(pcl_scene).all(axis=2).sum()  # every valid point
    big = segment_points(pcl_scene, max_gap=0.01, min_size=50)
    assert big.max() == 31
    assert sorted(np.bincount(big.ravel())[1:].tolist()) == sorted(sizes[sizes >= 50].tolist())


@pytest.mark.shared
@pytest.mark.real
@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("frame", [PCL_SCENE, MOSD_FRAME])
def test_fast_path_equals_reference_on_real_frames(shared_data, frame, connectivity):
    xyz = read_pcd(shared_data / frame).xyz
    ok = np.isfinite(xyz).all(axis=2)
    fast = segment_points(xyz, max_gap=0.01, connectivity=connectivity)
    ref = segment_points_reference(xyz, ok, 0.01, connectivity=connectivity)
    np.testing.assert_array_equal(fast, ref)


@pytest.mark.shared
@pytest.mark.real
def test_depth_mode_equals_reference_on_the_pcl_scene(pcl_scene):
    ok = np.isfinite(pcl_scene).all(axis=2)
    fast = segment_points(pcl_scene, max_gap=0.005, mode="depth", min_size=20)
    ref = segment_points_reference(pcl_scene, ok, 0.005, depth_only=True, min_size=20)
    np.testing.assert_array_equal(fast, ref)


@pytest.mark.shared
@pytest.mark.real
def test_region_indices_cover_each_region_once(pcl_scene):
    labels = segment_points(pcl_scene, max_gap=0.01, min_size=50)
    idx = region_indices(labels)
    assert [len(i) for i in idx] == np.bincount(labels.ravel())[1:].tolist()
    assert all((labels.ravel()[i] == k + 1).all() for k, i in enumerate(idx))
