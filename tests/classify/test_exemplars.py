"""Exemplars beside the nodes: membership, nearest-exemplar novelty, the cascade, the file."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf import load_model, save_model
from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.errors import ModelFileError

BASE = {"combine": "sum-centre-distance", "scaling": "standard", "coverage": 0.9,
        "calibration": "global"}  # fmt: skip


def _ring(n: int, radius: float, centre: tuple[float, float], seed: int) -> np.ndarray:
    """Points on a ring: nodes (averages) sit inside it, samples on it."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi, n)
    return np.c_[np.cos(angle), np.sin(angle)] * radius + np.array(centre)


def _data() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    X = np.r_[_ring(60, 1.0, (0.0, 0.0), 0), _ring(60, 1.0, (6.0, 0.0), 1)]
    y = np.repeat(["a", "b"], 60)
    groups = np.array([f"{label}{i % 4}" for i, label in enumerate(y)])
    return X, y, groups


def test_exemplars_are_bounded_and_are_training_samples() -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=10).fit(X, y, groups=groups)
    assert clf.n_exemplars_.tolist() == [10, 10]
    Xm = clf.state_.model_space(X)
    for k, label in enumerate(clf.classes_):
        kept = clf.exemplars_[k]
        own = Xm[y == label]
        assert all(np.any(np.all(own == e, axis=1)) for e in kept)


def test_no_exemplars_by_default_and_answers_unchanged() -> None:
    X, y, groups = _data()
    plain = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    kept = RBFSetClassifier(**BASE, exemplars=8).fit(X, y, groups=groups)
    assert plain.n_exemplars_.tolist() == [0, 0]
    # membership "nodes" never reads the exemplars: same sets and scores
    np.testing.assert_array_equal(plain.decision_function(X), kept.decision_function(X))


def test_exemplar_membership_is_the_distance_to_the_nearest_kept_sample() -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=200, membership="exemplars").fit(X, y, groups=groups)
    Xm = clf.state_.model_space(X[:5])
    E = clf.exemplars_[0]
    expected = np.sqrt(((Xm[:, None, :] - E[None]) ** 2).sum(axis=2)).min(axis=1)  # one group
    np.testing.assert_allclose(clf.nonconformity(X[:5])[:, 0], expected, rtol=1e-12)
    both = RBFSetClassifier(**BASE, exemplars=200, membership="nodes-or-exemplars")
    both.fit(X, y, groups=groups)
    nodes = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    np.testing.assert_array_equal(
        both.nonconformity(X), np.minimum(nodes.nonconformity(X), clf.nonconformity(X))
    )


def test_nearest_exemplar_novelty_empties_far_objects_only() -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=30, novelty="nearest-exemplar",
                           novelty_coverage=0.95).fit(X, y, groups=groups)  # fmt: skip
    far = np.array([[3.0, 9.0], [-8.0, -8.0]])
    assert not clf.predict_set(far).any()
    assert clf.novelty_score(far).min() > clf.novelty_threshold_
    assert clf.predict_set(X).any(axis=1).mean() > 0.9


def test_cascade_picks_the_nearest_exemplar_among_the_set() -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=60, cascade=True, outlier_label="none")
    clf.fit(X, y, groups=groups)
    sets = clf.predict_set(X)
    Xm = clf.state_.model_space(X)
    dist = np.stack([np.sqrt(((Xm[:, None] - E[None]) ** 2).sum(axis=2)).min(axis=1)
                     for E in clf.exemplars_], axis=1)  # fmt: skip
    expected = np.where(
        sets.any(axis=1), clf.classes_[np.argmin(np.where(sets, dist, np.inf), axis=1)], "none"
    )
    np.testing.assert_array_equal(clf.predict(X), expected)


def test_partial_fit_adds_the_new_class_exemplars_only() -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=5).fit(X, y, groups=groups)
    before = [e.copy() for e in clf.exemplars_]
    clf.partial_fit(_ring(20, 1.0, (0.0, 9.0), 2), ["c"] * 20)
    assert clf.n_exemplars_.tolist() == [5, 5, 5]
    for old, new in zip(before, clf.exemplars_[:2], strict=True):
        np.testing.assert_array_equal(old, new)


def test_exemplars_round_trip_through_the_model_file(tmp_path) -> None:
    X, y, groups = _data()
    options = {"membership": "nodes-or-exemplars", "novelty": "nearest-exemplar", "cascade": True}
    clf = RBFSetClassifier(**BASE, exemplars=12, **options).fit(X, y, groups=groups)
    path = save_model(clf, tmp_path / "m.npz")
    again = load_model(path)
    for a, b in zip(clf.exemplars_, again.exemplars_, strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(clf.decision_function(X), again.decision_function(X))
    np.testing.assert_array_equal(clf.predict(X), again.predict(X))


def test_a_file_with_too_many_exemplars_is_refused(tmp_path) -> None:
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=3).fit(X, y, groups=groups)
    clf.state_.models[0].exemplars = np.zeros((4, 2))
    path = save_model(clf, tmp_path / "m.npz")
    with pytest.raises(ModelFileError, match="exemplars_0 holds 4 exemplars"):
        load_model(path)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"membership": "exemplars"}, r"\['membership'\] read the classes' exemplars"),
        ({"cascade": True}, r"\['cascade'\] read the classes' exemplars"),
        ({"novelty": "nearest-exemplar"}, r"\['novelty'\] read"),
        (
            {"membership": "exemplars", "exemplars": 4, "combine": "and"},
            "needs combine='sum-centre-distance'",
        ),
        ({"exemplars": 0}, "The 'exemplars' parameter"),
    ],
)
def test_exemplar_options_without_meaning_are_refused(params, match) -> None:
    X, y, groups = _data()
    with pytest.raises(ValueError, match=match):  # InputError or scikit-learn's
        RBFSetClassifier(**{**BASE, **params}).fit(X, y, groups=groups)


@pytest.mark.parametrize("transform", ["log-var", "log-positive"])
def test_log_transforms_choose_their_columns(transform) -> None:
    rng = np.random.default_rng(0)
    X = np.abs(rng.normal(1.0, 0.2, (40, 12)))
    X[:, 6] -= 1.0  # a signed colour coordinate
    y = np.repeat(["a", "b"], 20)
    clf = RBFSetClassifier(shape_transform=transform).fit(X, y)
    expected = (
        [0, 1, 2, 3, 4, 5, 9, 10, 11]
        if transform == "log-var"
        else (np.flatnonzero((X > 0).all(axis=0)).tolist())
    )
    assert clf.log_columns_.tolist() == expected
    assert 6 not in clf.log_columns_.tolist()


@pytest.mark.parametrize(
    "options",
    [
        {"membership": "exemplars", "novelty": "nearest-exemplar", "cascade": True},
        {"membership": "nodes-or-exemplars", "novelty": "nearest-exemplar"},
        {"membership": "nodes-or-exemplars", "cascade": True},
        {"membership": "exemplars", "relative_margin": 1.1},
    ],
)
def test_sets_scores_and_labels_agree_near_and_far(options) -> None:
    # predict_set, predict and decision_function each read the exemplar distances: they
    # must agree everywhere, near the classes and far from them
    X, y, groups = _data()
    clf = RBFSetClassifier(**BASE, exemplars=20, **options).fit(X, y, groups=groups)
    rng = np.random.default_rng(5)
    Q = np.r_[X, rng.uniform(-4.0, 10.0, (300, 2))]
    np.testing.assert_array_equal(clf.predict_set(Q), clf.decision_function(Q) >= 0.5)
    sets = clf.decision_function(Q) >= 0.5
    state = clf.state_
    near = state.exemplar_distances(state.model_space(Q))
    if options.get("cascade"):
        among = np.where(sets, near, np.inf)
        best = np.where(sets.any(axis=1), np.argmin(among, axis=1), np.argmin(near, axis=1))
    else:
        best = np.argmax(clf.decision_function(Q), axis=1)
    np.testing.assert_array_equal(clf.predict(Q), clf.classes_[best])
