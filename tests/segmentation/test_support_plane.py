import numpy as np
import pytest

from rgbd_rbf.errors import InputError, NoPlaneFoundError
from rgbd_rbf.geometry import backproject
from rgbd_rbf.io import KINECT_V1
from rgbd_rbf.segmentation import remove_support_plane, segment_frame, segment_points


def _tabletop():
    """A camera 1 m above a table seen straight down, two boxes on it, a hole under it."""
    depth = np.full((120, 160), 1.0, np.float32)
    depth[20:50, 20:60] = 0.9  # box 1, 10 cm tall
    depth[70:100, 90:140] = 0.85  # box 2, 15 cm tall
    depth[0:5, 150:160] = 1.2  # below the table (seen through a gap)
    depth[110:, :5] = np.nan
    k = type(KINECT_V1)(525.0, 525.0, 79.5, 59.5)
    return backproject(depth, k)


def test_remove_support_plane_keeps_only_what_stands_on_the_table():
    xyz = _tabletop()
    valid, plane = remove_support_plane(xyz)
    np.testing.assert_allclose(plane.normal, [0.0, 0.0, -1.0], atol=1e-6)
    assert plane.offset == pytest.approx(1.0, abs=1e-6)
    assert valid.sum() == 30 * 40 + 30 * 50
    assert valid[20:50, 20:60].all() and valid[70:100, 90:140].all()


def test_remove_below_false_keeps_points_behind_the_plane():
    valid, _ = remove_support_plane(_tabletop(), remove_below=False)
    assert valid[0:5, 150:160].all() and valid.sum() == 30 * 40 + 30 * 50 + 50


def test_without_plane_removal_the_table_glues_everything():
    xyz = _tabletop()
    # with a gap larger than the boxes' height the table joins both boxes into region 1
    # (region 2 is the patch seen 0.2 m under the table)
    glued = segment_points(xyz, max_gap=0.2)
    assert glued.max() == 2 and glued[30, 30] == glued[80, 100] == glued[110, 50] == 1
    labels = segment_frame(xyz, max_gap=0.2, min_size=10).labels
    assert labels.max() == 2
    assert (labels == 1).sum() == 1200 and (labels == 2).sum() == 1500


def test_a_scene_without_dominant_plane_is_reported_not_forced():
    blob = np.random.default_rng(0).uniform(0.5, 1.5, (30, 40, 3)).astype(np.float32)
    valid, plane = remove_support_plane(blob, min_inlier_fraction=0.5)
    assert plane is None and valid.all()
    with pytest.raises(NoPlaneFoundError, match="no dominant plane"):
        remove_support_plane(blob, min_inlier_fraction=0.5, require_plane=True)


def test_previous_plane_is_reused_on_a_stream():
    xyz = _tabletop()
    first = segment_frame(xyz, max_gap=0.2, min_size=10)
    second = segment_frame(xyz, max_gap=0.2, min_size=10, previous_plane=first.plane)
    assert second.plane.normal is first.plane.normal
    np.testing.assert_array_equal(second.labels, first.labels)


def test_segment_frame_without_plane_removal():
    result = segment_frame(_tabletop(), max_gap=0.2, remove_plane=False, min_size=1)
    assert result.plane is None and result.labels.max() == 2


def test_segment_frame_rejects_unorganized_points():
    with pytest.raises(InputError, match=r"organized \(H, W, 3\) cloud"):
        segment_frame(np.zeros((10, 3)))
