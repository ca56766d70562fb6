import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import compute_signature
from rgbd_rbf.io import CameraIntrinsics, PointCloud, RGBDFrame
from rgbd_rbf.pipeline import recognize, segment

K = CameraIntrinsics(100.0, 100.0, 39.5, 29.5, 80, 60)


def _table_with_box():
    """Depth of a camera looking down at a table 1 m away, a 0.2 m box block standing on it."""
    depth = np.full((60, 80), 1.0, np.float32)
    depth[20:35, 30:50] = 0.8
    color = np.full((60, 80, 3), 90, np.uint8)
    color[20:35, 30:50] = (200, 30, 30)
    return RGBDFrame(depth, color, K)


def _box_model(frame):
    from rgbd_rbf.geometry import backproject

    pts = backproject(frame.depth, frame.intrinsics)[20:35, 30:50].reshape(-1, 3)
    sig = compute_signature(pts, frame.color[20:35, 30:50].reshape(-1, 3))
    rng = np.random.default_rng(0)
    X = np.r_[sig + rng.normal(0, 1e-3, (10, 12)), sig + 5 + rng.normal(0, 1e-3, (10, 12))]
    return RBFSetClassifier().fit(X, ["box"] * 10 + ["other"] * 10)


def test_segment_removes_plane_and_finds_the_box():
    scene = segment(_table_with_box(), min_size=50)
    assert scene.n_regions == 1
    box = np.zeros((60, 80), bool)
    box[20:35, 30:50] = True
    assert np.array_equal(scene.labels == 1, box)
    assert scene.plane_inliers is not None and scene.plane_inliers[0, 0]


def test_recognize_gives_each_region_its_set():
    frame = _table_with_box()
    (obj,) = recognize(frame, _box_model(frame), min_size=50)
    assert obj.label_set == ("box",)
    assert obj.mask.sum() == 300 and obj.points.shape == (300, 3) and obj.colors.shape == (300, 3)
    assert obj.signature.shape == (12,) and obj.scores.shape == (2,)
    assert obj.scores[0] > 0.5 > obj.scores[1]
    d = obj.to_dict()
    assert d["labels"] == ["box"] and d["n_points"] == 300 and set(d["scores"]) == {"box", "other"}


def test_recognize_on_an_organized_cloud():
    frame = _table_with_box()
    from rgbd_rbf.geometry import backproject

    cloud = PointCloud(xyz=backproject(frame.depth, K), rgb=frame.color)
    objs = recognize(cloud, _box_model(frame), min_size=50)
    assert [o.label_set for o in objs] == [("box",)]


def test_no_region_gives_empty_list():
    frame = _table_with_box()
    empty = RGBDFrame(np.full((60, 80), np.nan, np.float32), None, K)
    assert recognize(empty, _box_model(frame)) == []


def test_errors():
    with pytest.raises(InputError, match="unknown option"):
        segment(_table_with_box(), gap=0.1)
    with pytest.raises(InputError, match="organized cloud"):
        segment(PointCloud(xyz=np.zeros((5, 3), np.float32)))
    with pytest.raises(InputError, match=r"PointCloud .* or an RGBDFrame"):
        segment(np.zeros((4, 4, 3)))
