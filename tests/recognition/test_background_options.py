import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import SCORE_FEATURES, BackgroundScore, ScoreTransform, score_features
from rgbd_rbf.io import PointCloud
from rgbd_rbf.recognition.pipeline import FrameRecognizer


def _table_paper_and_block():
    """A table 0.5 m below the camera, a 2 cm slab and a block whose top is 15 cm up."""
    rows, cols = np.mgrid[0:60, 0:80]
    xyz = np.stack(
        [(cols - 40) * 0.004, np.full((60, 80), 0.5), 0.6 + rows * 0.004], axis=-1
    ).astype(np.float32)
    xyz[10:25, 10:30, 1] = 0.48
    xyz[30:50, 45:70, 1] = 0.35
    rgb = np.full((60, 80, 3), 90, np.uint8)
    rgb[10:25, 10:30] = (240, 240, 230)
    rgb[30:50, 45:70] = (200, 30, 30)
    return PointCloud(xyz=xyz, rgb=rgb)


def _flat_score():
    """One stump: background when the region's top is at most 3 cm above the support."""
    n = len(SCORE_FEATURES)
    identity = ScoreTransform(np.full(n, np.nan), np.zeros(n), np.ones(n), np.zeros(0, int))
    return BackgroundScore(
        identity,
        children_left=np.array([[1, -1, -1]]),
        children_right=np.array([[2, -1, -1]]),
        feature=np.array([[SCORE_FEATURES.index("top"), -2, -2]]),
        threshold_node=np.array([[0.03, 0.0, 0.0]]),
        value=np.array([[0.0, 4.0, -4.0]]),
        init=0.0,
        learning_rate=1.0,
        threshold=0.5,
    )


def _model():
    rng = np.random.default_rng(0)
    return RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)


def test_a_background_score_marks_regions_with_the_reason_score():
    cloud = _table_paper_and_block()
    run = FrameRecognizer(_model(), background_rule=_flat_score())
    paper, block = run(cloud)
    assert (paper.is_object, paper.background, paper.label_set) == (False, "score", ())
    assert block.is_object and block.background == ""
    (only,) = FrameRecognizer(_model(), background="drop", background_rule=_flat_score())(cloud)
    assert only.region == block.region


def test_the_score_reads_the_regions_pixel_counts_and_signatures():
    cloud = _table_paper_and_block()
    run = FrameRecognizer(_model(), background_rule=_flat_score())
    objects = run(cloud)
    assert run.geometry is not None and run.labels is not None
    pixels = np.bincount(run.labels.ravel())[1:]
    assert pixels.tolist() == [len(o.indices) for o in objects] == [300, 500]
    X = score_features(run.geometry, np.array([o.signature for o in objects]), pixels)
    assert _flat_score().reasons(X).tolist() == [o.background for o in objects]


def test_a_score_needs_signatures_in_its_own_units():
    with pytest.raises(InputError, match="BackgroundScore reads signatures in units='si'"):
        FrameRecognizer(_model(), units="paper", background_rule=_flat_score())
    FrameRecognizer(_model(), units="paper", background="keep", background_rule=_flat_score())


def test_background_rule_must_be_a_rule_or_a_score():
    with pytest.raises(InputError, match="BackgroundRule or BackgroundScore; got dict"):
        FrameRecognizer(_model(), background_rule={"max_depth": 1.0})
