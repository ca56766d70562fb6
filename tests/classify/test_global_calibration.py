"""``calibration="global"``: one distance threshold for every class (issue 13)."""

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.classify._calibrate import conformal_threshold, cross_fit_folds

PARAMS = {"combine": "sum-centre-distance", "coverage": 0.9, "calibration": "global"}


def _data(seed=0):
    """Two 2-D classes of different spread, 10 calibration groups of 12 rows each."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal(0.0, 1.0, (60, 2)), rng.normal(6.0, 0.3, (60, 2))])
    y = np.repeat(["wide", "tight"], 60)
    groups = np.arange(120) // 12
    return X, y, groups


def _reference_threshold(X, y, groups, coverage):
    """Cross-fit every class by hand, pool the raw scores, take the conformal rank."""
    scores = []
    for label in np.unique(y):
        rows = np.flatnonzero(y == label)
        for hold in cross_fit_folds(groups[rows].astype(str), len(rows), 5):
            clf = RBFSetClassifier(combine="sum-centre-distance")
            clf.fit(X[rows[~hold]], y[rows[~hold]])
            scores.append(clf.nonconformity(X[rows[hold]])[:, 0])
    return conformal_threshold(np.concatenate(scores), coverage)[0]


def test_one_threshold_the_conformal_rank_of_the_pooled_raw_scores():
    X, y, groups = _data()
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    expected = _reference_threshold(X, y, groups, 0.9)
    assert clf.pooled_threshold_ == pytest.approx(expected, rel=1e-12)
    assert clf.thresholds_.tolist() == [clf.pooled_threshold_] * 2
    pooled = RBFSetClassifier(**{**PARAMS, "calibration": "pooled"}).fit(X, y, groups=groups)
    assert pooled.thresholds_[0] != pooled.thresholds_[1]  # class-scaled: not one distance


def test_best_class_is_the_nearest_and_sets_follow_the_distance():
    X, y, groups = _data(1)
    clf = RBFSetClassifier(**PARAMS, relative_margin=1.5).fit(X, y, groups=groups)
    Xt = np.random.default_rng(2).uniform(-3.0, 9.0, (500, 2))
    d = clf.nonconformity(Xt)
    assert (clf.predict(Xt) == clf.classes_[d.argmin(axis=1)]).all()
    expected = (d <= clf.pooled_threshold_) & (d <= 1.5 * d.min(axis=1, keepdims=True))
    assert (clf.predict_set(Xt) == expected).all()


def test_added_class_uses_the_frozen_threshold_and_leaves_the_others(tmp_path):
    X, y, groups = _data(3)
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    before = clf.nonconformity(X)
    thr = clf.pooled_threshold_
    new = np.random.default_rng(4).normal(-8.0, 0.5, (30, 2))
    clf.partial_fit(new, ["far"] * 30, groups=np.arange(30) // 10)
    assert clf.classes_.tolist() == ["far", "tight", "wide"]
    assert clf.thresholds_.tolist() == [thr] * 3
    assert (clf.nonconformity(X)[:, 1:] == before).all()
    path = tmp_path / "m.npz"
    save_model(clf, path)
    loaded = load_model(path)
    assert loaded.calibration == "global"
    assert (loaded.predict_set(new) == clf.predict_set(new)).all()
    assert (loaded.decision_function(X) == clf.decision_function(X)).all()


def test_unknown_calibration_is_refused():
    X, y, groups = _data()
    with pytest.raises(ValueError, match=r"'calibration' parameter .* Got 'globe' instead"):
        RBFSetClassifier(**{**PARAMS, "calibration": "globe"}).fit(X, y, groups=groups)
