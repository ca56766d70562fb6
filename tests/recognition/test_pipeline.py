import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import compute_signature
from rgbd_rbf.io import CameraIntrinsics, Frame, PointCloud, RGBDFrame
from rgbd_rbf.recognition.pipeline import recognize, segment

K = CameraIntrinsics(100.0, 100.0, 39.5, 29.5, 80, 60)


def _table_with_box():
    """Depth of a camera looking down at a table 1 m away, a 0.2 m box block standing on it.

    The block's top bulges 3 cm (a perfectly flat plate is what the default background tests
    mark ``thin``).
    """
    depth = np.full((60, 80), 1.0, np.float32)
    u, v = np.linspace(-1, 1, 15)[:, None], np.linspace(-1, 1, 20)[None, :]
    depth[20:35, 30:50] = 0.8 - 0.03 * (1 - u**2) * (1 - v**2)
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


# ------------------------------------------------------------------------------------------
# the fast whole-frame path against the obvious one, and buffer reuse


def _reference_objects(cloud, **options):
    """The plain route: segment_frame's valid mask, the numpy/scipy components, one
    compute_signature per region (pixels found by a stable argsort)."""
    from rgbd_rbf.segmentation import segment_frame
    from rgbd_rbf.segmentation._reference import (
        region_indices_reference,
        segment_points_reference,
    )

    valid = segment_frame(cloud.xyz, **options).valid
    labels = segment_points_reference(cloud.xyz, valid, 0.01, min_size=200)
    pixels = region_indices_reference(labels)
    flat_xyz, flat_rgb = cloud.xyz.reshape(-1, 3), cloud.rgb.reshape(-1, 3)
    return pixels, [compute_signature(flat_xyz[p], flat_rgb[p]) for p in pixels]


@pytest.fixture(scope="module")
def pcl_scene(shared_data):
    from rgbd_rbf.io import read_pcd

    return read_pcd(shared_data / "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd")


def _model_for(signatures):
    rng = np.random.default_rng(0)
    X = np.vstack([s + rng.normal(0, 1e-4, (5, 12)) for s in signatures])
    return RBFSetClassifier().fit(X, np.repeat([f"r{i}" for i in range(len(signatures))], 5))


@pytest.mark.real
@pytest.mark.shared
def test_recognize_equals_the_reference_route_on_the_pcl_scene(pcl_scene):
    pixels, signatures = _reference_objects(pcl_scene)
    model = _model_for(signatures)
    objects = recognize(pcl_scene, model, mode="depth-gap")
    assert len(objects) == len(pixels) >= 5
    sets = model.predict_set(np.array(signatures))
    for obj, p, sig, row in zip(objects, pixels, signatures, sets, strict=True):
        np.testing.assert_array_equal(obj.indices, p)
        np.testing.assert_array_equal(obj.points, pcl_scene.xyz.reshape(-1, 3)[p])
        np.testing.assert_array_equal(obj.colors, pcl_scene.rgb.reshape(-1, 3)[p])
        np.testing.assert_allclose(obj.signature, sig, rtol=1e-8, atol=1e-12)
        assert obj.label_set == tuple(model.classes_[row])


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("mode", ["depth-gap", "convexity"])
def test_a_recognizer_reuses_its_buffers_and_the_plane(pcl_scene, mode):
    from rgbd_rbf.recognition.pipeline import STAGES, FrameRecognizer

    model = _model_for(_reference_objects(pcl_scene)[1])
    run = FrameRecognizer(model, mode=mode)
    first = run(pcl_scene)
    labels, plane = run.labels, run.plane
    second = run(pcl_scene)
    assert run.labels is labels and run.plane_reused
    assert run.plane.normal is plane.normal  # the previous frame's plane still holds
    assert [o.label_set for o in first] == [o.label_set for o in second]
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a.indices, b.indices)
    assert set(run.timings) == set(STAGES) - {"load"}
    assert all(v >= 0 for v in run.timings.values())


def _convex_reference_objects(cloud):
    """The plain route of the convexity mode: supports' valid mask, the numpy reference of
    the regions on the dominant support, one compute_signature per region."""
    from rgbd_rbf.segmentation import remove_support_planes
    from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference
    from rgbd_rbf.segmentation._reference import region_indices_reference

    found = remove_support_planes(cloud.xyz)
    valid = found.valid & np.isfinite(cloud.xyz).all(axis=2)
    support = next(p for p in found.planes if p.dominant)  # the joins measure heights on it
    plane = np.array([*support.normal, support.offset], np.float32)
    import inspect

    from rgbd_rbf.segmentation import segment_convex

    options = {  # segment_convex's defaults, grow_iterations' made explicit
        k: p.default
        for k, p in inspect.signature(segment_convex).parameters.items()
        if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
    }
    options["grow_iterations"] = 2 * options["crease_reach"] + 4
    labels = segment_convex_reference(cloud.xyz, valid, **options, plane=plane)
    pixels = region_indices_reference(labels)
    flat_xyz, flat_rgb = cloud.xyz.reshape(-1, 3), cloud.rgb.reshape(-1, 3)
    return pixels, [compute_signature(flat_xyz[p], flat_rgb[p]) for p in pixels]


@pytest.mark.real
@pytest.mark.shared
def test_recognize_convexity_equals_its_reference_route_on_the_pcl_scene(pcl_scene):
    pixels, signatures = _convex_reference_objects(pcl_scene)
    model = _model_for(signatures)
    objects = recognize(pcl_scene, model)  # the default mode
    assert len(objects) == len(pixels) >= 5
    for obj, p, sig in zip(objects, pixels, signatures, strict=True):
        np.testing.assert_array_equal(obj.indices, p)
        np.testing.assert_allclose(obj.signature, sig, rtol=1e-8, atol=1e-12)


def test_segment_modes_and_their_options():
    frame = _table_with_box()
    convex, gap = segment(frame, min_size=50), segment(frame, mode="depth-gap", min_size=50)
    assert convex.planes is not None and convex.planes[0].dominant and gap.planes is None
    np.testing.assert_array_equal(convex.plane_inliers, convex.planes[0].mask)
    assert segment(frame, remove_plane=False, min_size=50).planes == ()
    with pytest.raises(InputError, match=r"mode must be one of \['convexity', 'depth-gap'\]"):
        segment(frame, mode="lccp")
    with pytest.raises(InputError, match=r"option\(s\) \['crease_angle'\] do not apply"):
        segment(frame, mode="depth-gap", crease_angle=10.0)
    with pytest.raises(InputError, match=r"option\(s\) \['connectivity'\] do not apply"):
        segment(frame, connectivity=8)


def test_top_level_segment_is_the_pipeline_segment():
    import rgbd_rbf

    assert rgbd_rbf.segment is segment and "segment" in rgbd_rbf.__all__


def test_label_sets_follow_predict_set_for_every_combine():
    from rgbd_rbf.recognition.pipeline import label_sets

    rng = np.random.default_rng(0)
    X, y = rng.normal(size=(40, 12)), ["a", "b"] * 20
    Xq = np.vstack([X[:5], rng.normal(size=(5, 12)) * 3])
    for model in (RBFSetClassifier().fit(X, y), RBFSetClassifier(combine="mean").fit(X, y)):
        scores, sets = label_sets(model, Xq)
        np.testing.assert_array_equal(sets, model.predict_set(Xq))
        np.testing.assert_array_equal(scores, model.decision_function(Xq))


def test_label_sets_answer_as_each_kind_of_model_does():
    from rgbd_rbf.classify import SetPredictor
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.models.trained import TrainedModel
    from rgbd_rbf.recognition.pipeline import label_sets

    rng = np.random.default_rng(1)
    X, y = rng.normal(size=(40, 12)), ["a", "b"] * 20
    Xq = np.vstack([X[:5], rng.normal(size=(5, 12)) * 3])
    clf = RBFSetClassifier().fit(X, y)

    class Shifted(RBFSetClassifier):  # a subclass may answer otherwise: it is asked
        def decision_function(self, X):
            return super().decision_function(X) - 1.0

    class Wrapper:  # a model that holds an estimator but answers itself
        classes_ = clf.classes_
        estimator = clf

        def decision_function(self, X):
            return np.zeros((len(X), 2))

    shifted = Shifted().fit(X, y)
    cases = [
        (clf, clf.decision_function(Xq)),
        (TrainedModel(clf, DEFAULT_SETTINGS), clf.decision_function(Xq)),
        (SetPredictor(clf.state_, clf._options()), clf.decision_function(Xq)),
        (shifted, shifted.decision_function(Xq)),
        (Wrapper(), np.zeros((10, 2))),
    ]
    for model, expected in cases:
        scores, sets = label_sets(model, Xq)
        np.testing.assert_array_equal(scores, expected)
        np.testing.assert_array_equal(sets, expected >= 0.5)


def test_a_recognizer_follows_a_change_of_frame_size_and_rgbd_frames():
    from rgbd_rbf.recognition.pipeline import FrameRecognizer

    frame = _table_with_box()
    run = FrameRecognizer(_box_model(frame), min_size=50)
    assert [o.label_set for o in run(frame)] == [("box",)]
    small = RGBDFrame(frame.depth[:40, :60], None, CameraIntrinsics(100.0, 100.0, 29.5, 19.5))
    (obj,) = run(small)
    assert run.labels.shape == (40, 60) and obj.colors.max() == 0  # no colour: black


def test_recognizer_errors():
    from rgbd_rbf.recognition.pipeline import FrameRecognizer

    frame = _table_with_box()
    with pytest.raises(InputError, match="unknown option"):
        FrameRecognizer(_box_model(frame), gap=0.1)
    from types import SimpleNamespace

    from rgbd_rbf.geometry import backproject

    xyz = backproject(frame.depth, K)
    # a frame is a Frame (or a PointCloud): a look-alike is refused at the boundary, and a
    # frame with a wrong colour cannot be made
    duck = SimpleNamespace(xyz=xyz, rgb=np.zeros(xyz.shape, np.uint8))
    with pytest.raises(InputError, match=r"a frame must be a Frame .* got SimpleNamespace"):
        FrameRecognizer(_box_model(frame))(duck)
    with pytest.raises(InputError, match=r"color must be \(H, W, 3\) uint8 RGB, got float32"):
        Frame(xyz=xyz, color=np.zeros(xyz.shape, np.float32))


def _table_paper_and_box():
    """A table 0.5 m below the camera (rows go away from it), a 2 cm slab and a 15 cm block."""
    rows, cols = np.mgrid[0:60, 0:80]
    z = 0.6 + rows * 0.004
    x = (cols - 40) * 0.004
    y = np.full((60, 80), 0.5)
    y[10:25, 10:30] = 0.48  # a paper-like slab, 2 cm up
    y[30:50, 45:70] = 0.35  # the top of a block, 15 cm up
    xyz = np.stack([x, y, z], axis=-1).astype(np.float32)
    rgb = np.full((60, 80, 3), 90, np.uint8)
    rgb[10:25, 10:30] = (240, 240, 230)
    rgb[30:50, 45:70] = (200, 30, 30)
    return PointCloud(xyz=xyz, rgb=rgb)


def _two_region_model(cloud):
    (paper, block) = recognize(cloud, _box_model(_table_with_box()), background="keep")
    rng = np.random.default_rng(0)
    X = np.r_[
        paper.signature + rng.normal(0, 1e-3, (10, 12)),
        block.signature + rng.normal(0, 1e-3, (10, 12)),
    ]
    return RBFSetClassifier().fit(X, ["paper"] * 10 + ["block"] * 10)


def test_background_regions_are_marked_dropped_or_kept():
    from rgbd_rbf.features import BackgroundRule

    cloud = _table_paper_and_box()
    model = _two_region_model(cloud)
    rule = BackgroundRule(min_height=0.03)
    paper, block = recognize(cloud, model, background_rule=rule)
    assert (paper.is_object, paper.background, paper.label_set) == (False, "flat", ())
    assert np.isnan(paper.scores).all() and paper.to_dict()["scores"] == {}
    assert (block.is_object, block.background, block.label_set) == (True, "", ("block",))
    (only,) = recognize(cloud, model, background="drop", background_rule=rule)
    assert only.region == block.region and only.label_set == ("block",)
    kept = recognize(cloud, model, background="keep", background_rule=rule)
    assert [o.label_set for o in kept] == [("paper",), ("block",)]
    assert all(o.is_object for o in kept)


def test_the_recognizer_reports_the_geometry_and_the_cost_of_the_background_tests():
    from rgbd_rbf.recognition.pipeline import FrameRecognizer

    cloud = _table_paper_and_box()
    run = FrameRecognizer(_two_region_model(cloud))
    paper, block = run(cloud)
    assert run.geometry is not None
    assert run.geometry.thickness == pytest.approx(
        [o.signature[2] / o.signature[0] for o in (paper, block)]
    )
    assert run.geometry.border is not None and run.geometry.border.tolist() == [0.0, 0.0]
    assert run.geometry.attached is not None and run.geometry.attached.tolist() == [0.0, 0.0]
    assert run.geometry.top == pytest.approx([0.02, 0.15], abs=1e-4)
    assert run.geometry.base == pytest.approx([0.02, 0.15], abs=1e-4)
    assert run.timings["background"] >= 0.0
    run = FrameRecognizer(_two_region_model(cloud), background="keep")
    run(cloud)
    assert run.geometry is None


def test_a_region_the_frame_cuts_is_marked_cut_and_a_sheet_thin():
    from rgbd_rbf.features import BackgroundRule

    cloud = _table_paper_and_box()
    xyz = cloud.xyz.copy()
    xyz[2:26, 62:, 1] = 0.35  # a block running out of the frame on the right
    xyz[30:50, 45:70, 1] -= 0.06 * np.sin(np.linspace(0, np.pi, 25))  # the block's top: a ridge
    cloud = PointCloud(xyz=xyz, rgb=cloud.rgb)
    model = _two_region_model(_table_paper_and_box())
    objs = recognize(cloud, model, background_rule=BackgroundRule(max_cut=0.8))
    assert [o.background for o in objs] == ["cut", "", ""]  # the cut block, paper, block
    thin = recognize(cloud, model, background_rule=BackgroundRule(min_thickness=0.05))
    assert [o.background for o in thin] == ["thin", "thin", ""]  # flat faces are sheets


def test_the_depth_gap_mode_classifies_every_region_by_default():
    from rgbd_rbf.features import BackgroundRule

    cloud = _table_paper_and_box()
    model = _two_region_model(cloud)
    rule = BackgroundRule(min_height=0.03)
    objs = recognize(cloud, model, mode="depth-gap", background_rule=rule)
    assert [o.label_set for o in objs] == [("paper",), ("block",)]
    marked = recognize(cloud, model, mode="depth-gap", background="mark", background_rule=rule)
    assert [o.background for o in marked] == ["flat", ""]


def test_background_option_errors():
    frame = _table_with_box()
    model = _box_model(frame)
    with pytest.raises(InputError, match=r"background must be one of \['mark', 'drop', 'keep'\]"):
        recognize(frame, model, background="hide")
    with pytest.raises(
        InputError, match=r"background_rule must be a rgbd_rbf\.features\.BackgroundRule"
    ):
        recognize(frame, model, background_rule={"min_height": 0.03})


def test_watch_follows_objects_and_not_background_regions():
    from rgbd_rbf.features import BackgroundRule
    from rgbd_rbf.recognition.tracking import Tracker, watch

    cloud = _table_paper_and_box()
    model = _two_region_model(cloud)
    tracker = Tracker(model.classes_)
    rule = BackgroundRule(min_height=0.03)
    out = list(watch([("a", cloud), ("b", cloud)], model, tracker, background_rule=rule))
    assert [[o.label_set for o in w.objects] for w in out] == [[("block",)], [("block",)]]
    assert [w.track_ids for w in out] == [[0], [0]] and len(tracker.tracks) == 1


def test_a_perfectly_flat_plate_is_marked_thin_by_the_hand_rule():
    from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE

    frame = _table_with_box()
    flat = RGBDFrame(np.where(frame.depth < 0.95, np.float32(0.8), frame.depth), frame.color, K)
    rule = DEFAULT_BACKGROUND_RULE  # the hand-set tests' thin test (the default is a score)
    (obj,) = recognize(flat, _box_model(frame), min_size=50, background_rule=rule)
    assert not obj.is_object and obj.background == "thin" and obj.label_set == ()
    (kept,) = recognize(flat, _box_model(frame), min_size=50, background="keep")
    assert kept.is_object
