"""RBFSetClassifier: defaults, learned attributes, groups, adding classes, bad input."""

import numpy as np
import pytest
from _synthetic import signatures
from sklearn.datasets import make_blobs
from sklearn.preprocessing import StandardScaler

from rgbd_rbf import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.rbf import estimate_sigma


@pytest.fixture(scope="module")
def fitted():
    X, y = signatures()
    return RBFSetClassifier().fit(X, y), X, y


def test_defaults_are_table_iii_second_configuration():
    p = RBFSetClassifier().get_params()
    assert (p["sigma_coef"], p["tolerance"], p["epochs"]) == (2.1, 0.15, 5)
    assert (p["learning_rate"], p["threshold"], p["normalized"]) == (0.51, 0.5, False)


def test_learned_attributes(fitted):
    clf, X, y = fitted
    assert clf.classes_.tolist() == ["ball", "box", "chair", "fan"]
    assert clf.group_names_ == ["size", "mass", "colour_mean", "colour_var"]
    assert [g.tolist() for g in clf.groups_] == [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9, 10, 11]]
    assert clf.sigma_.shape == clf.n_nodes_.shape == (4, 4)
    assert clf.n_features_in_ == 12
    for k, label in enumerate(clf.classes_):
        for g, cols in enumerate(clf.groups_):
            assert clf.sigma_[k, g] == estimate_sigma(X[y == label][:, cols], 2.1)
            assert clf.n_nodes_[k, g] == clf.networks_[k][g].n_nodes >= 1


def test_sklearn_multiclass_train():
    # the multiclass half of check_classifiers_train, which stops at its binary half
    X, y = make_blobs(n_samples=300, random_state=0)
    X = StandardScaler().fit_transform(X)
    clf = RBFSetClassifier().fit(X, y)
    pred = clf.predict(X)
    assert np.mean(pred == y) > 0.83
    np.testing.assert_array_equal(np.argmax(clf.decision_function(X), axis=1), pred)


def _nodes(clf):
    return [[(n.centers_.copy(), n.weights_.copy(), n.sigma) for n in row] for row in clf.networks_]


def _assert_same_nodes(a, b):
    assert len(a) == len(b)
    for row_a, row_b in zip(a, b, strict=True):
        for (ca, wa, sa), (cb, wb, sb) in zip(row_a, row_b, strict=True):
            np.testing.assert_array_equal(ca, cb)
            np.testing.assert_array_equal(wa, wb)
            assert sa == sb


def test_adding_a_class_leaves_others_bit_identical():
    X, y = signatures(n_classes=5, seed=3)
    old = np.isin(y, ["box", "chair", "fan"])
    clf = RBFSetClassifier().fit(X[old], y[old])
    before = _nodes(clf)
    scores_before = clf.decision_function(X)
    clf.partial_fit(X[~old], y[~old])  # adds "ball" and "plant"
    assert clf.classes_.tolist() == ["ball", "box", "chair", "fan", "plant"]
    _assert_same_nodes([_nodes(clf)[k] for k in (1, 2, 3)], before)
    np.testing.assert_array_equal(clf.decision_function(X)[:, [1, 2, 3]], scores_before)
    # and the result is that of training every class at once
    _assert_same_nodes(_nodes(clf), _nodes(RBFSetClassifier().fit(X, y)))


def test_partial_fit_continues_a_known_class_only():
    X, y = signatures(n_classes=3, seed=4)
    half = np.arange(len(y)) % 2 == 0
    clf = RBFSetClassifier().partial_fit(X[half], y[half], classes=np.unique(y))
    before = _nodes(clf)
    more = ~half & (y == "box")
    clf.partial_fit(X[more], y[more])
    after = _nodes(clf)
    _assert_same_nodes([after[0], after[2]], [before[0], before[2]])  # ball, chair untouched
    assert clf.sigma_[1].tolist() == [s for _, _, s in before[1]]  # box: width kept
    # box's networks went on from their nodes: same as the network's own warm start
    net = RBFSetClassifier().fit(X[half], y[half]).networks_[1][0]
    net.partial_fit(X[more][:, :3])
    np.testing.assert_array_equal(clf.networks_[1][0].weights_, net.weights_)


def test_groups_by_list_dict_and_auto():
    X = np.random.default_rng(0).normal(size=(20, 5))
    y = np.repeat([0, 1], 10)
    assert RBFSetClassifier().fit(X, y).group_names_ == ["all"]
    clf = RBFSetClassifier(groups=[[0, 1], [4, 2, 3]]).fit(X, y)
    assert clf.group_names_ == ["group0", "group1"]
    assert [g.tolist() for g in clf.groups_] == [[0, 1], [4, 2, 3]]
    clf = RBFSetClassifier(groups={"shape": [0, 1, 2], "colour": [3, 4]}).fit(X, y)
    assert clf.group_names_ == ["shape", "colour"] and clf.sigma_.shape == (2, 2)


@pytest.mark.parametrize(
    ("groups", "match"),
    [
        ([[0, 1], [2]], r"column\(s\) \[3, 4\] of the 5 are in no group"),
        ([[0, 1, 2], [2, 3, 4]], r"column\(s\) \[2\] appear in more than one group"),
        ([[0, 1, 2, 3, 7]], r"group 'group0' holds column 7; X has 5 columns \(0 to 4\)"),
        ([[0, 1, 2, 3, 4], []], r"group 'group1' is empty"),
        ({"a": [0, 1.5, 2, 3, 4]}, r"group 'a' holds 1\.5; column indices must be integers"),
        ({"a": "01234"}, r"group 'a' must be a list of column indices; got str"),
        ([], r"groups is empty; give at least one group"),
    ],
)
def test_bad_group_spec_raises(groups, match):
    X = np.random.default_rng(0).normal(size=(6, 5))
    with pytest.raises(InputError, match=match):
        RBFSetClassifier(groups=groups).fit(X, [0, 0, 0, 1, 1, 1])


def test_single_sample_class_uses_pooled_width_or_sigma_single():
    X = np.array([[0.0], [1.0], [3.0], [10.0]])
    y = [0, 0, 0, 1]
    clf = RBFSetClassifier().fit(X, y)
    assert clf.sigma_[1, 0] == estimate_sigma(X, 2.1)  # eq. (5) on all samples of the call
    assert RBFSetClassifier(sigma_single=0.3).fit(X, y).sigma_[1, 0] == 0.3
    with pytest.raises(InputError, match=r"class 0 has only one sample \(one distinct point\)"):
        RBFSetClassifier().fit([[1.0, 2.0]], [0])
    with pytest.raises(InputError, match=r"class 'a' has only one sample .* group 'all'"):
        RBFSetClassifier().fit(np.ones((3, 2)), ["a", "b", "b"])  # repeated frames only


@pytest.mark.parametrize(
    ("X", "match"),
    [
        ([[0.0, np.nan], [1.0, 1.0]], r"Input X contains NaN"),
        ([[0.0, np.inf], [1.0, 1.0]], r"Input X contains infinity"),
    ],
)
def test_non_finite_X_raises(X, match):
    with pytest.raises(ValueError, match=match):
        RBFSetClassifier().fit(X, [0, 0])
    clf = RBFSetClassifier().fit([[0.0, 0.0], [1.0, 1.0]], [0, 0])
    with pytest.raises(ValueError, match=match):
        clf.predict_set(X)


def test_wrong_column_count_at_predict_raises(fitted):
    clf, X, _ = fitted
    with pytest.raises(
        ValueError, match=r"X has 11 features, but RBFSetClassifier is expecting 12"
    ):
        clf.predict_set(X[:, :11])
    with pytest.raises(
        ValueError, match=r"X has 11 features, but RBFSetClassifier is expecting 12"
    ):
        clf.partial_fit(X[:, :11], ["new"] * len(X))


def test_empty_class_raises():
    with pytest.raises(InputError, match=r"class\(es\) \['fan'\] have no training samples in y"):
        RBFSetClassifier().partial_fit([[0.0], [1.0]], ["box", "box"], classes=["box", "fan"])
    with pytest.raises(InputError, match=r"y holds label\(s\) \['box'\] that are not in classes"):
        RBFSetClassifier().partial_fit([[0.0], [1.0]], ["box", "box"], classes=["fan"])


@pytest.mark.parametrize(
    "y", [["cup", 1, "cup", 1], np.array(["cup", 2.5, 1, "box"], dtype=object)]
)
def test_labels_mixing_strings_and_numbers_raise(y):
    with pytest.raises(InputError, match=r"y mixes string labels \(e\.g\. 'cup'\) with numbers"):
        RBFSetClassifier().fit(np.arange(4.0).reshape(4, 1), y)


def test_adding_labels_of_another_kind_raises():
    clf = RBFSetClassifier().fit([[0.0], [1.0]], ["box", "box"])
    with pytest.raises(InputError, match=r"classes are str labels; the new ones \[7\] are number"):
        clf.partial_fit([[5.0], [6.0]], [7, 7])


@pytest.mark.parametrize("coef", [0.0, -1.0])
def test_non_positive_sigma_coef_raises(coef):
    match = (
        r"The 'sigma_coef' parameter of RBFSetClassifier must be a float in the range "
        r"\(0\.0, inf\)\. Got"
    )
    with pytest.raises(ValueError, match=match):
        RBFSetClassifier(sigma_coef=coef).fit([[0.0], [1.0]], [0, 0])


def test_continuous_targets_raise():
    with pytest.raises(ValueError, match=r"Unknown label type: continuous"):
        RBFSetClassifier().fit([[0.0], [1.0]], [0.5, 1.7])
