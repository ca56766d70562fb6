"""``novelty_scale="class"``: each class's nearest-exemplar distance in its own spread."""

import numpy as np
import pytest
from _model_files import as_format

from rgbd_rbf import RBFSetClassifier, load_model, load_predictor, save_model
from rgbd_rbf.classify._calibrate import class_balanced_quantile
from rgbd_rbf.errors import InputError, ModelFileError

BASE = {"combine": "sum-centre-distance", "coverage": 0.9, "calibration": "global",
        "groups": [[0, 1]], "exemplars": 40, "membership": "exemplars",
        "novelty": "nearest-exemplar", "novelty_coverage": 0.95}  # fmt: skip


def _data(seed=0, n=48):
    """A compact class, a wide one (spread 6× larger) and a far one; 12 calibration groups."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal((0.0, 0.0), 0.5, (n, 2)), rng.normal((12.0, 0.0), 3.0, (n, 2)),
                        rng.normal((40.0, 40.0), 0.5, (n, 2))])  # fmt: skip
    y = np.repeat(["compact", "wide", "far"], n)
    return X, y, np.arange(3 * n) * 12 // (3 * n)


def _distances(clf, X):
    """Distance ``(n, K)`` of raw rows to each class's nearest exemplar, by hand."""
    Xm = clf.state_.model_space(X)
    return np.stack(
        [np.sqrt(((Xm[:, None] - e[None]) ** 2).sum(axis=2)).min(axis=1) for e in clf.exemplars_],
        axis=1,
    )


def test_the_score_is_the_smallest_scaled_class_distance():
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, novelty_scale="class").fit(X, y, groups=groups)
    query = np.concatenate([X, X * 1.4 + 3.0])
    expected = (_distances(clf, query) / clf.calibration_scale_).min(axis=1)
    np.testing.assert_allclose(clf.novelty_score(query), expected, rtol=1e-12)
    assert clf.calibration_scale_[list(clf.classes_).index("wide")] > 3 * min(
        clf.calibration_scale_
    )  # the wide class's own spread is the larger one


def _reach(clf, centre):
    """Raw offset along +y from ``centre`` at which the novelty first exceeds the threshold."""
    steps = np.arange(0.0, 40.0, 0.05)
    ray = np.asarray(centre, dtype=float) + np.outer(steps, [0.0, 1.0])
    return float(steps[np.argmax(clf.novelty_score(ray) > clf.novelty_threshold_)])


def test_the_wide_class_reaches_further_than_the_compact_one():
    X, y, groups = _data(1)
    flat = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    scaled = RBFSetClassifier(**BASE, novelty_scale="class").fit(X, y, groups=groups)
    # in each class's own spread the wide class reaches further and the compact one less
    # far than with one distance for every class
    assert _reach(scaled, (12.0, 0.0)) > 1.3 * _reach(flat, (12.0, 0.0))
    assert _reach(scaled, (0.0, 0.0)) < 0.8 * _reach(flat, (0.0, 0.0))


def test_new_draws_of_each_class_are_kept_alike():
    X, y, groups = _data(2, n=240)
    fresh, labels, _ = _data(12, n=240)  # new draws of the same three classes
    flat = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    scaled = RBFSetClassifier(**BASE, novelty_scale="class").fit(X, y, groups=groups)

    def kept(clf, label):
        return float((clf.novelty_score(fresh[labels == label]) <= clf.novelty_threshold_).mean())

    classes = ("compact", "wide", "far")
    flat_kept = [kept(flat, label) for label in classes]
    scaled_kept = [kept(scaled, label) for label in classes]
    # one distance for every class: the wide class pays for the others' slack
    assert flat_kept[1] < flat_kept[0] - 0.08
    # in each class's own spread the coverage is shared out: every class keeps about as much
    assert max(scaled_kept) - min(scaled_kept) < 0.5 * (max(flat_kept) - min(flat_kept))
    assert min(scaled_kept) >= 0.9


def test_the_bound_is_the_quantile_of_the_scaled_other_class_novelty():
    X, y, groups = _data(3)
    clf = RBFSetClassifier(**BASE, novelty_scale="class", novelty_accept=0.25)
    clf.fit(X, y, groups=groups)
    free = RBFSetClassifier(**BASE, novelty_scale="class").fit(X, y, groups=groups)
    near = _distances(clf, X) / clf.calibration_scale_
    parts = []
    for k, label in enumerate(clf.classes_):
        others = np.delete(near[y == label], k, axis=1)
        parts.append(others.min(axis=1))
    expected = class_balanced_quantile(parts, 0.25)
    assert clf.novelty_threshold_ == pytest.approx(min(expected, free.novelty_threshold_))


def test_sets_are_emptied_exactly_beyond_the_threshold():
    X, y, groups = _data(4)
    params = {**BASE, "novelty_coverage": 0.99}
    scaled = RBFSetClassifier(**params, novelty_scale="class", novelty_accept=0.3)
    scaled.fit(X, y, groups=groups)
    without = RBFSetClassifier(**{**params, "novelty": None}).fit(X, y, groups=groups)
    grid = np.stack(np.meshgrid(np.linspace(-8, 45, 50), np.linspace(-8, 45, 50)), -1)
    query = np.concatenate([X, grid.reshape(-1, 2)])
    inside = scaled.novelty_score(query) <= scaled.novelty_threshold_
    np.testing.assert_array_equal(
        scaled.predict_set(query), without.predict_set(query) & inside[:, None]
    )
    assert (without.predict_set(query).any(axis=1) & ~inside).any()  # the test bites here


def test_a_class_added_later_is_scaled_by_its_own_spread():
    X, y, groups = _data(5)
    known = y != "far"
    clf = RBFSetClassifier(**BASE, novelty_scale="class")
    clf.fit(X[known], y[known], groups=groups[known])
    threshold = clf.novelty_threshold_
    clf.partial_fit(X[y == "far"], y[y == "far"], groups=groups[y == "far"])
    assert clf.novelty_threshold_ == threshold  # frozen at the first fit
    far = list(clf.classes_).index("far")
    assert clf.calibration_scale_[far] > 0
    assert clf.predict_set(X[y == "far"])[:, far].mean() > 0.8


def test_saved_and_loaded_it_answers_the_same(tmp_path):
    X, y, groups = _data(6)
    clf = RBFSetClassifier(**BASE, novelty_scale="class", novelty_accept=0.2)
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    loaded, predictor = load_model(path), load_predictor(path)
    assert loaded.novelty_scale == "class"
    query = X * 1.3 - 2.0
    np.testing.assert_array_equal(loaded.predict_set(query), clf.predict_set(query))
    np.testing.assert_array_equal(predictor.predict_set(query), clf.predict_set(query))
    np.testing.assert_array_equal(predictor.novelty_score(query), clf.novelty_score(query))


def test_an_older_format_file_claiming_it_is_refused(tmp_path):
    X, y, groups = _data(7)
    clf = RBFSetClassifier(**BASE, novelty_scale="class")
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    old = as_format(path, tmp_path / "old.npz", 7)
    with pytest.raises(ModelFileError, match=r"old\.npz.*came with format 8"):
        load_model(old)


def test_it_needs_the_exemplar_novelty_test():
    X, y, groups = _data(8)
    with pytest.raises(InputError, match=r"novelty_scale='class'.*novelty='nearest-exemplar'"):
        RBFSetClassifier(**{**BASE, "novelty": "nearest-node"}, novelty_scale="class").fit(
            X, y, groups=groups
        )
