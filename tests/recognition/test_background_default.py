"""The default background test: the shipped score in the convexity mode, else the hand rule."""

import numpy as np
import pytest
from sklearn.ensemble import GradientBoostingClassifier

from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE, SCORE_FEATURES, BackgroundScore
from rgbd_rbf.features import score as score_module
from rgbd_rbf.features.score import ScoreTransform
from rgbd_rbf.recognition._background import check_background, default_rule


@pytest.fixture
def shipped(tmp_path, monkeypatch):
    """A small score written where the package looks for its default, read afresh."""
    X = np.random.default_rng(0).random((40, len(SCORE_FEATURES)))
    y = (X[:, 0] > 0.5).astype(int)
    t = ScoreTransform.fit(X)
    gb = GradientBoostingClassifier(n_estimators=3, max_depth=2, random_state=0).fit(t(X), y)
    path = tmp_path / "background_score.npz"
    BackgroundScore.from_gradient_boosting(t, gb, threshold=0.5).save(path)
    monkeypatch.setattr(score_module, "DEFAULT_SCORE_FILE", path)
    score_module.default_background_score.cache_clear()
    yield BackgroundScore.load(path)
    score_module.default_background_score.cache_clear()


def test_without_a_shipped_score_the_hand_rule_is_the_default(tmp_path, monkeypatch):
    monkeypatch.setattr(score_module, "DEFAULT_SCORE_FILE", tmp_path / "none.npz")
    score_module.default_background_score.cache_clear()
    try:
        assert default_rule("convexity", {}) is DEFAULT_BACKGROUND_RULE
    finally:
        score_module.default_background_score.cache_clear()


def test_the_convexity_mode_takes_the_shipped_score(shipped):
    rule = default_rule("convexity", {"units": shipped.units, "colour": shipped.colour})
    assert isinstance(rule, BackgroundScore) and rule.threshold == shipped.threshold
    mode, checked = check_background(None, None, "convexity", {})
    assert mode == "mark" and isinstance(checked, BackgroundScore)


def test_the_depth_gap_mode_and_other_units_keep_the_hand_rule(shipped):
    assert default_rule("depth-gap", {}) is DEFAULT_BACKGROUND_RULE
    other = {"units": "paper" if shipped.units != "paper" else "si", "colour": shipped.colour}
    assert default_rule("convexity", other) is DEFAULT_BACKGROUND_RULE
