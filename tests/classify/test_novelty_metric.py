"""``novelty_metric="euclidean"``: the novelty's exemplar distance as one norm."""

import numpy as np
import pytest
from _model_files import as_format
from sklearn.utils._param_validation import InvalidParameterError

from rgbd_rbf import RBFSetClassifier, load_model, load_predictor, save_model
from rgbd_rbf.errors import InputError, ModelFileError

BASE = {"combine": "sum-centre-distance", "coverage": 0.9, "calibration": "global",
        "groups": [[0, 1], [2, 3]], "exemplars": 40, "membership": "exemplars",
        "novelty": "nearest-exemplar", "novelty_coverage": 0.95}  # fmt: skip


def _data(seed=0, n=48):
    """Three classes in two 2-column groups; 12 calibration groups."""
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0, 0.0, 0.0], [6.0, 0.0, 3.0, 0.0], [0.0, 7.0, 0.0, 5.0]])
    X = np.concatenate([rng.normal(c, 1.0, (n, 4)) for c in centres])
    y = np.repeat(["a", "b", "c"], n)
    return X, y, np.arange(3 * n) * 12 // (3 * n)


def _nearest(clf, X, euclidean):
    """Distance of raw rows to the nearest exemplar of any class, by hand."""
    Xm = clf.state_.model_space(X)
    best = np.full(len(X), np.inf)
    for e in clf.exemplars_:
        diff = Xm[:, None] - e[None]
        if euclidean:
            d = np.sqrt((diff**2).sum(axis=2))
        else:  # the sum of the two groups' norms
            d = np.sqrt((diff[..., :2] ** 2).sum(axis=2)) + np.sqrt(
                (diff[..., 2:] ** 2).sum(axis=2)
            )
        best = np.minimum(best, d.min(axis=1))
    return best


@pytest.mark.parametrize("metric", ["sum", "euclidean"])
def test_the_score_is_the_nearest_exemplar_in_that_norm(metric):
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, novelty_metric=metric).fit(X, y, groups=groups)
    query = np.concatenate([X, X * 1.5 + 2.0])
    expected = _nearest(clf, query, metric == "euclidean")
    np.testing.assert_allclose(clf.novelty_score(query), expected, rtol=1e-12)


def test_the_threshold_is_calibrated_in_that_norm():
    X, y, groups = _data(1)
    summed = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    euclid = RBFSetClassifier(**BASE, novelty_metric="euclidean").fit(X, y, groups=groups)
    # one norm over both groups is at most their sum: the threshold follows it down
    assert 0 < euclid.novelty_threshold_ < summed.novelty_threshold_
    # about the calibration coverage of the known objects passes, as with the sum
    assert (euclid.novelty_score(X) <= euclid.novelty_threshold_).mean() > 0.9


def test_membership_is_unchanged():
    X, y, groups = _data(2)
    summed = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    euclid = RBFSetClassifier(**BASE, novelty_metric="euclidean").fit(X, y, groups=groups)
    np.testing.assert_array_equal(euclid.decision_function(X), summed.decision_function(X))


def test_sets_are_membership_and_the_novelty_test():
    X, y, groups = _data(3)
    params = {**BASE, "novelty_metric": "euclidean", "membership": "nodes"}
    clf = RBFSetClassifier(**params).fit(X, y, groups=groups)
    without = RBFSetClassifier(**{**params, "novelty": None, "novelty_metric": "sum"}).fit(
        X, y, groups=groups
    )
    grid = np.stack(np.meshgrid(*[np.linspace(-6, 12, 7)] * 4), -1).reshape(-1, 4)
    inside = clf.novelty_score(grid) <= clf.novelty_threshold_
    np.testing.assert_array_equal(
        clf.predict_set(grid), without.predict_set(grid) & inside[:, None]
    )
    assert (without.predict_set(grid).any(axis=1) & ~inside).any()  # the test bites here


def test_saved_and_loaded_it_answers_the_same(tmp_path):
    X, y, groups = _data(4)
    clf = RBFSetClassifier(**BASE, novelty_metric="euclidean", novelty_accept=0.2)
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    loaded, predictor = load_model(path), load_predictor(path)
    assert loaded.novelty_metric == "euclidean"
    query = X * 1.3 - 2.0
    np.testing.assert_array_equal(loaded.predict_set(query), clf.predict_set(query))
    np.testing.assert_array_equal(predictor.predict_set(query), clf.predict_set(query))
    np.testing.assert_array_equal(predictor.novelty_score(query), clf.novelty_score(query))


def test_an_older_format_file_claiming_it_is_refused(tmp_path):
    X, y, groups = _data(5)
    clf = RBFSetClassifier(**BASE, novelty_metric="euclidean")
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    old = as_format(path, tmp_path / "old.npz", 8)
    with pytest.raises(ModelFileError, match=r"old\.npz.*came with format 9"):
        load_model(old)


@pytest.mark.parametrize(
    "change", [{"novelty": "nearest-node"}, {"novelty_scale": "class"}, {"novelty": None}]
)
def test_it_needs_the_plain_exemplar_novelty_test(change):
    X, y, groups = _data(6)
    with pytest.raises(InputError, match=r"novelty_metric='euclidean'.*nearest-exemplar"):
        RBFSetClassifier(**{**BASE, **change}, novelty_metric="euclidean").fit(X, y, groups=groups)


def test_an_unknown_metric_is_refused():
    X, y, groups = _data(7)
    with pytest.raises(InvalidParameterError, match="'novelty_metric' parameter"):
        RBFSetClassifier(**BASE, novelty_metric="manhattan").fit(X, y, groups=groups)
