"""``novelty_accept``: the novelty threshold bounded by the unknown objects it would accept."""

import numpy as np
import pytest
from _model_files import as_format
from sklearn.utils._param_validation import InvalidParameterError

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.classify._calibrate import class_balanced_quantile
from rgbd_rbf.errors import ModelFileError

BASE = {"combine": "sum-centre-distance", "coverage": 0.9, "calibration": "global",
        "groups": [[0, 1]], "exemplars": 40, "membership": "exemplars"}  # fmt: skip


def _data(seed=0):
    """Three 2-D classes, two near each other and one far; 12 calibration groups."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal((0.0, 0.0), 1.0, (48, 2)), rng.normal((4.0, 0.0), 1.0, (48, 2)),
                        rng.normal((30.0, 30.0), 1.0, (48, 2))])  # fmt: skip
    y = np.repeat(["a", "b", "far"], 48)
    return X, y, np.arange(144) // 12


def _brute_other_class_novelty(clf, X, y):
    """Each class's rows: distance to the nearest exemplar of the other classes, by hand."""
    Xm = clf.state_.model_space(X)
    parts = []
    for k, label in enumerate(clf.classes_):
        others = np.concatenate([e for j, e in enumerate(clf.exemplars_) if j != k])
        rows = Xm[y == label]
        parts.append(np.sqrt(((rows[:, None] - others[None]) ** 2).sum(axis=2)).min(axis=1))
    return parts


def test_class_balanced_quantile_weighs_each_class_the_same():
    small, big = np.array([5.0]), np.arange(1.0, 101.0)
    # share(v) = (1[v >= 5] + v / 100) / 2; pooled, the 40 % quantile would be about 40
    assert class_balanced_quantile([small, big], 0.4) == 5.0
    assert class_balanced_quantile([small, big], 0.6) == 20.0
    assert class_balanced_quantile([np.zeros(0)], 0.5) == np.inf
    assert class_balanced_quantile([], 0.5) == np.inf


@pytest.mark.parametrize("level", [0.1, 0.3, 0.7])
def test_class_balanced_quantile_is_the_smallest_score_reaching_the_level(level):
    rng = np.random.default_rng(3)
    parts = [rng.uniform(0, 1, 7), rng.uniform(0, 2, 30), rng.uniform(1, 3, 3)]
    t = class_balanced_quantile(parts, level)

    def share(v):
        return np.mean([np.mean(p <= v) for p in parts])

    below = np.concatenate(parts)
    below = below[below < t]
    assert share(t) >= level - 1e-12
    assert below.size == 0 or share(below.max()) < level


@pytest.mark.parametrize("novelty", ["nearest-exemplar", "nearest-node"])
def test_the_bound_never_loosens_the_conformal_threshold(novelty):
    X, y, groups = _data()
    free = RBFSetClassifier(**BASE, novelty=novelty, novelty_coverage=0.99).fit(X, y, groups=groups)
    for q in (0.05, 0.5, 0.95):
        bound = RBFSetClassifier(**BASE, novelty=novelty, novelty_coverage=0.99,
                                 novelty_accept=q).fit(X, y, groups=groups)  # fmt: skip
        assert bound.novelty_threshold_ <= free.novelty_threshold_
        # only the threshold differs: the classes' own thresholds are the same
        np.testing.assert_array_equal(bound.thresholds_, free.thresholds_)


def test_the_exemplar_bound_is_the_quantile_of_the_other_class_novelty():
    X, y, groups = _data(1)
    clf = RBFSetClassifier(**BASE, novelty="nearest-exemplar", novelty_coverage=0.99,
                           novelty_accept=0.25).fit(X, y, groups=groups)  # fmt: skip
    free = RBFSetClassifier(**BASE, novelty="nearest-exemplar", novelty_coverage=0.99)
    free.fit(X, y, groups=groups)
    expected = class_balanced_quantile(_brute_other_class_novelty(clf, X, y), 0.25)
    assert expected < free.novelty_threshold_  # the far class makes the bound bite
    assert clf.novelty_threshold_ == pytest.approx(expected, rel=1e-12)


def test_the_bound_empties_exactly_the_objects_beyond_it():
    X, y, groups = _data(2)
    params = {**BASE, "novelty": "nearest-exemplar", "novelty_coverage": 0.99}
    free = RBFSetClassifier(**params).fit(X, y, groups=groups)
    bound = RBFSetClassifier(**params, novelty_accept=0.05).fit(X, y, groups=groups)
    grid = np.stack(np.meshgrid(np.linspace(-6, 36, 60), np.linspace(-6, 36, 60)), -1)
    query = np.concatenate([X, grid.reshape(-1, 2)])
    inside = bound.novelty_score(query) <= bound.novelty_threshold_
    np.testing.assert_array_equal(
        bound.predict_set(query), free.predict_set(query) & inside[:, None]
    )
    emptied = free.predict_set(query).any(axis=1) & ~inside
    assert emptied.any()  # the bound bites on this data


def test_the_bound_is_saved_and_loaded(tmp_path):
    X, y, groups = _data(4)
    clf = RBFSetClassifier(**BASE, novelty="nearest-exemplar", novelty_accept=0.2)
    clf.fit(X, y, groups=groups)
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    assert loaded.novelty_accept == 0.2
    assert loaded.novelty_threshold_ == clf.novelty_threshold_
    np.testing.assert_array_equal(loaded.predict_set(X * 1.3), clf.predict_set(X * 1.3))


@pytest.mark.parametrize(
    ("params", "error", "match"),
    [
        ({"novelty_accept": 0.0}, InvalidParameterError, r"'novelty_accept' parameter"),
        ({"novelty_accept": 1.0}, InvalidParameterError, r"'novelty_accept' parameter"),
    ],
)
def test_bad_parameters_raise(params, error, match):
    X, y, groups = _data(5)
    with pytest.raises(error, match=match):
        RBFSetClassifier(**{**BASE, "novelty": "nearest-exemplar", **params}).fit(
            X, y, groups=groups
        )


def test_without_a_novelty_test_the_bound_changes_nothing():
    X, y, groups = _data(7)
    plain = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    bound = RBFSetClassifier(**BASE, novelty_accept=0.2).fit(
        X, y, groups=groups
    )  # as novelty_coverage
    assert np.isnan(bound.novelty_threshold_)
    np.testing.assert_array_equal(bound.predict_set(X * 1.2), plain.predict_set(X * 1.2))


def test_an_older_format_file_claiming_the_bound_is_refused(tmp_path):
    X, y, groups = _data(6)
    clf = RBFSetClassifier(**BASE, novelty="nearest-exemplar", novelty_accept=0.2)
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    old = as_format(path, tmp_path / "old.npz", 6)
    with pytest.raises(ModelFileError, match=r"old\.npz.*came with format 7"):
        load_model(old)
