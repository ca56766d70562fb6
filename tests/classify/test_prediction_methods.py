"""RBFSetClassifier's answers: scores, Algorithm 2's sets, labels, and refusals before the fit."""

import numpy as np
import pytest
from _synthetic import signatures
from sklearn.exceptions import NotFittedError

from rgbd_rbf import RBFSetClassifier


@pytest.fixture(scope="module")
def fitted():
    X, y = signatures()
    return RBFSetClassifier().fit(X, y), X, y


def test_decision_function_is_min_over_group_networks(fitted):
    clf, X, _ = fitted
    Xq = X + np.random.default_rng(1).normal(size=X.shape) * 10
    expected = np.stack(
        [
            np.min(
                [net.predict(Xq[:, cols]) for net, cols in zip(row, clf.groups_, strict=True)],
                axis=0,
            )
            for row in clf.networks_
        ],
        axis=1,
    )
    np.testing.assert_array_equal(clf.decision_function(Xq), expected)


def test_predict_set_is_algorithm_2(fitted):
    clf, X, _ = fitted
    Xq = np.concatenate([X, X.mean(axis=0) + np.random.default_rng(2).normal(size=(50, 12)) * 60])
    sets = clf.predict_set(Xq)
    assert sets.dtype == bool and sets.shape == (len(Xq), 4)
    np.testing.assert_array_equal(sets, clf.decision_function(Xq) >= 0.5)
    # Algorithm 2 by hand: membership unless some group's network answers < 0.5
    by_hand = np.ones_like(sets)
    for k, row in enumerate(clf.networks_):
        for net, cols in zip(row, clf.groups_, strict=True):
            by_hand[:, k] &= ~(net.predict(Xq[:, cols]) < 0.5)
    np.testing.assert_array_equal(sets, by_hand)


def test_sets_can_be_empty_single_or_several():
    X = np.array([[0.0], [0.1], [0.2], [0.3], [5.0], [5.1]])
    clf = RBFSetClassifier().fit(X, [0, 0, 1, 1, 2, 2])
    sets = clf.predict_set([[9.0], [5.05], [0.15]])
    assert sets.sum(axis=1).tolist() == [0, 1, 2]


def test_predict_is_argmax_and_outlier_label():
    X = np.array([[0.0], [0.1], [5.0], [5.1]])
    y = ["cup", "cup", "saucepan", "saucepan"]
    plain = RBFSetClassifier().fit(X, y)
    assert plain.predict([[0.05], [5.05], [50.0]]).tolist() == ["cup", "saucepan", "cup"]
    clf = RBFSetClassifier(outlier_label="not-an-object").fit(X, y)
    assert clf.predict([[0.05], [50.0]]).tolist() == ["cup", "not-an-object"]  # not truncated
    numeric = RBFSetClassifier(outlier_label=-1).fit(X, [3, 3, 4, 4])
    assert numeric.predict([[5.0], [50.0]]).tolist() == [4, -1]
    mixed = RBFSetClassifier(outlier_label="unknown").fit(X, [3, 3, 4, 4])
    assert mixed.predict([[5.0], [50.0]]).tolist() == [4, "unknown"]


@pytest.mark.parametrize("method", ["predict", "predict_set", "decision_function"])
def test_predict_before_fit_raises(method):
    with pytest.raises(NotFittedError, match=r"This RBFSetClassifier instance is not fitted yet"):
        getattr(RBFSetClassifier(), method)([[0.0]])
