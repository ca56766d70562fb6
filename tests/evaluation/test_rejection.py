import doctest
import importlib.util

import numpy as np
import pytest
from sklearn.base import BaseEstimator

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import rejection
from rgbd_rbf.evaluation.rejection import (
    add_class_check,
    leave_one_class_out,
    rejection_at_threshold,
    rejection_table,
)


class CentroidSetClassifier(BaseEstimator):
    """Stand-in set classifier: one Gaussian bump per class centroid, accepted at >= 0.5."""

    def __init__(self, radius=1.0):
        self.radius = radius

    def fit(self, X, y):
        self.classes_ = np.array([], dtype=str)
        self.centres_ = np.zeros((0, X.shape[1]))
        return self.partial_fit(X, y)

    def partial_fit(self, X, y):
        y = np.asarray(y).astype(str)
        if not hasattr(self, "classes_"):
            self.classes_, self.centres_ = np.array([], dtype=str), np.zeros((0, X.shape[1]))
        new = np.setdiff1d(np.unique(y), self.classes_)
        classes = np.concatenate([self.classes_, new])
        centres = np.vstack([self.centres_, [X[y == c].mean(axis=0) for c in new]])
        order = np.argsort(classes)
        self.classes_, self.centres_ = classes[order], centres[order]
        return self

    def decision_function(self, X):
        d2 = ((X[:, None, :] - self.centres_[None]) ** 2).sum(axis=2)
        return np.exp(-d2 / (2 * self.radius**2)) / np.exp(-0.5) * 0.5  # 0.5 at one radius

    def predict_set(self, X):
        return self.decision_function(X) >= 0.5


def _blobs(seed=0, n=40):
    """Four well-separated 2-D classes; class 'd' sits near 'c' (its unknowns get confused)."""
    rng = np.random.default_rng(seed)
    centres = {"a": (0, 0), "b": (10, 0), "c": (0, 10), "d": (0, 10.5)}
    X = np.vstack([rng.normal(c, 0.3, (n, 2)) for c in centres.values()])
    y = np.repeat(list(centres), n)
    return X, y


@pytest.mark.skipif(
    importlib.util.find_spec("rgbd_rbf.classify") is None
    or not hasattr(importlib.import_module("rgbd_rbf.classify"), "RBFSetClassifier"),
    reason="rgbd_rbf.classify.RBFSetClassifier not available",
)
def test_docstring_examples_run():
    assert doctest.testmod(rejection).failed == 0


def test_leave_one_class_out_separated_classes_are_rejected():
    X, y = _blobs()
    study = leave_one_class_out(
        CentroidSetClassifier(radius=1.0), X, y, X, y, classes_out=["a", "b"]
    )
    assert [f["class"] for f in study.folds] == ["a", "b"]
    for fold in study.folds:
        assert fold["unknown_rejected"] == 1.0
        assert fold["known_coverage"] > 0.95
        assert fold["auc"] == 1.0
    assert len(study.max_score) == 2 * len(y)
    assert study.is_unknown.sum() == 80
    assert study.summary["auc"] == 1.0


def test_a_neighbouring_class_is_not_rejected_and_the_roc_shows_it():
    X, y = _blobs()
    study = leave_one_class_out(CentroidSetClassifier(radius=1.0), X, y, X, y)
    by_class = {f["class"]: f for f in study.folds}
    assert by_class["d"]["unknown_rejected"] < 0.5  # d's objects fall inside c's bump
    fpr, tpr, thresholds = study.roc()
    assert fpr[0] == 0 and tpr[-1] == 1
    assert np.all(np.diff(thresholds) >= 0)  # rising thresholds reject more
    assert 0.5 < study.auc() < 1.0


def test_rejection_at_threshold_matches_the_empty_set_rule_at_one_half():
    X, y = _blobs()
    study = leave_one_class_out(CentroidSetClassifier(radius=1.0), X, y, X, y)
    at_half = rejection_at_threshold(study.max_score, study.is_unknown, study.true_score, 0.5)
    assert at_half["unknown_rejected"] == study.summary["unknown_rejected"]
    pooled = np.mean([f["unknown_rejected"] for f in study.folds])  # equal fold sizes
    assert at_half["unknown_rejected"] == pytest.approx(pooled)
    stricter = rejection_at_threshold(study.max_score, study.is_unknown, study.true_score, 0.9)
    assert stricter["unknown_rejected"] >= at_half["unknown_rejected"]
    assert stricter["known_coverage"] <= at_half["known_coverage"]


def test_rejection_table_has_one_line_per_fold_and_the_pooled_line():
    X, y = _blobs()
    study = leave_one_class_out(CentroidSetClassifier(radius=1.0), X, y, X, y)
    lines = rejection_table(study).splitlines()
    assert len(lines) == 2 + 4 + 1
    assert lines[-1].startswith("| **pooled**")


def test_add_class_keeps_other_outputs_and_counts_new_label_gains():
    X, y = _blobs()
    result = add_class_check(CentroidSetClassifier(radius=1.0), X, y, X, y, "c")
    assert result["scores_identical"] and result["sets_identical"]
    assert result["max_abs_score_change"] == 0.0
    assert result["networks_identical"] is None  # the stand-in has no networks_
    assert result["n_new_class"] == 40 and result["new_class_coverage"] > 0.95
    # The new class 'c' lies next to 'd': some 'd' objects gain it, 'a' and 'b' never do.
    assert result["gained_per_class"]["a"] == 0 and result["gained_per_class"]["b"] == 0
    assert result["gained_per_class"]["d"] > 0
    assert result["gained_new_label"] == result["gained_per_class"]["d"]
    assert 0 < result["lost_singleton"] <= result["gained_new_label"]


def test_add_class_detects_a_model_that_retrains_others():
    class Leaky(CentroidSetClassifier):
        def partial_fit(self, X, y):
            super().partial_fit(X, y)
            if hasattr(self, "centres_"):
                self.centres_ = self.centres_ + 1e-9  # every network moves a little
            return self

    X, y = _blobs()
    result = add_class_check(Leaky(), X, y, X, y, "b")
    assert not result["scores_identical"]
    assert result["max_abs_score_change"] > 0


def test_errors():
    X, y = _blobs()
    with pytest.raises(InputError, match=r"X_train must be \(n, n_features\)"):
        leave_one_class_out(CentroidSetClassifier(), X[:, 0], y, X, y)
    with pytest.raises(InputError, match="needs >= 2 training classes"):
        leave_one_class_out(CentroidSetClassifier(), X[:40], y[:40], X, y)
    with pytest.raises(InputError, match="class 'zebra' to leave out must be in"):
        leave_one_class_out(CentroidSetClassifier(), X, y, X, y, classes_out=["zebra"])
    with pytest.raises(InputError, match="new_class 'zebra' must be one of several"):
        add_class_check(CentroidSetClassifier(), X, y, X, y, "zebra")


def test_add_class_with_the_real_classifier_keeps_its_networks():
    from rgbd_rbf.classify import RBFSetClassifier

    X, y = _blobs(n=15)
    result = add_class_check(RBFSetClassifier(), X, y, X, y, "b")
    assert result["networks_identical"] is True
    assert result["sets_identical"] is True
    assert result["max_abs_score_change"] < 1e-12


def test_rejection_curve_counts_empty_sets_as_rejected_at_every_threshold():
    from rgbd_rbf.evaluation import rejection_curve

    score = np.array([0.9, 0.6, 0.4, 0.2, 0.7, 0.5])
    unknown = np.array([False, False, False, False, True, True])
    hit = np.array([True, True, False, True, False, False])
    empty = np.array([False, False, False, True, False, False])
    c = rejection_curve(score, unknown, hit, empty)
    assert c.thresholds.tolist() == [-np.inf, 0.2, 0.4, 0.5, 0.6, 0.7, 0.9, np.inf]
    assert c.unknown_rejected.tolist() == [0, 0, 0, 0, 0.5, 0.5, 1, 1]
    assert c.known_coverage.tolist() == [0.5, 0.5, 0.5, 0.5, 0.5, 0.25, 0.25, 0]
    assert c.known_rejected.tolist() == [0.25, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1]
    # known scores 0.9 0.6 0.4 0.2 vs unknown 0.7 0.5: 3 of 8 pairs have the unknown lower
    assert c.auroc == pytest.approx(3 / 8)
    assert c.best_rejection(0.5) == {
        "threshold": 0.6, "unknown_rejected": 0.5, "known_coverage": 0.5, "known_rejected": 0.5,
    }  # fmt: skip
    assert c.best_rejection(0.6) is None


def test_rejection_curve_without_unknown_objects_and_bad_shapes():
    from rgbd_rbf.evaluation import rejection_curve

    c = rejection_curve(np.array([0.5, 0.8]), np.zeros(2, bool), np.ones(2, bool))
    assert c.auroc is None and np.isnan(c.unknown_rejected).all()
    with pytest.raises(InputError, match="non-empty \\(n,\\) arrays of one length"):
        rejection_curve(np.array([0.5, 0.8]), np.zeros(3, bool), np.ones(2, bool))
