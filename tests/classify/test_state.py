"""The learned state: one ClassModel per class, one ClassifierState, checked Options."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.classify import (
    CLASS_VALUES,
    ClassifierState,
    ClassValue,
    Options,
    RBFSetClassifier,
    StateError,
)
from rgbd_rbf.errors import InputError

ROBUST_LIKE = {
    "shape_transform": "log",
    "scaling": "standard",
    "combine": "sum-centre-distance",
    "coverage": 0.9,
    "group_weights": "calibrated",
    "relative_margin": "auto",
}


def _data(seed=0, n=24):
    rng = np.random.default_rng(seed)
    means = rng.uniform(1, 50, size=(3, 12))
    X = np.concatenate([m * rng.uniform(0.8, 1.25, size=(n, 12)) for m in means])
    return X, np.repeat(["a", "b", "c"], n), np.tile(np.repeat(["v0", "v1", "v2"], n // 3), 3)


@pytest.fixture(scope="module")
def fitted():
    X, y, groups = _data()
    return RBFSetClassifier(**ROBUST_LIKE).fit(X, y, groups=groups), X


def test_learned_attributes_are_views_of_the_one_state(fitted):
    clf, _ = fitted
    state = clf.state_
    assert [k for k in vars(clf) if k.endswith("_")] == ["n_features_in_", "state_"]
    for value in CLASS_VALUES:
        stacked = getattr(clf, value.name + "_")
        assert stacked.shape[0] == len(state.models) and stacked.dtype == value.dtype
        np.testing.assert_array_equal(stacked, [getattr(m, value.field) for m in state.models])
    assert clf.networks_[1][2] is state.models[1].networks[2]
    np.testing.assert_array_equal(clf.input_shift_, state.input_shift)
    assert clf.relative_margin_ == state.relative_margin >= 1.0


def test_views_are_absent_before_the_fit():
    clf = RBFSetClassifier()
    assert not hasattr(clf, "classes_") and not hasattr(clf, "thresholds_")


def test_state_round_trips_through_its_arrays(fitted):
    clf, X = fitted
    options = Options.from_params(clf.get_params())
    layout = clf.state_.layout()
    state = ClassifierState.from_arrays(clf.state_.to_arrays(), layout, options, 5)
    again = RBFSetClassifier.from_state(state, **clf.get_params())
    np.testing.assert_array_equal(again.decision_function(X), clf.decision_function(X))
    np.testing.assert_array_equal(again.thresholds_, clf.thresholds_)


def test_from_arrays_refuses_what_no_fit_gives(fitted):
    clf, _ = fitted
    options = Options.from_params(clf.get_params())
    layout = clf.state_.layout()
    arrays = clf.state_.to_arrays()
    with pytest.raises(StateError, match=r"missing or unexpected: \['learned_thresholds'\]"):
        ClassifierState.from_arrays(
            {k: v for k, v in arrays.items() if k != "learned_thresholds"}, layout, options, 5
        )
    bad = {**arrays, "learned_class_scale": -arrays["learned_class_scale"]}
    with pytest.raises(StateError, match=r"a learned scale is not > 0"):
        ClassifierState.from_arrays(bad, layout, options, 5)


def test_partial_fit_adds_a_class_model_and_leaves_the_others(fitted):
    clf, X = fitted
    before = clf.decision_function(X)
    models = list(clf.state_.models)
    grown = RBFSetClassifier.from_state(
        ClassifierState.merge([clf.state_]), **clf.get_params()
    ).partial_fit(X[:24] + 100.0, ["d"] * 24)
    assert grown.classes_.tolist() == ["a", "b", "c", "d"]
    for old, new in zip(models, grown.state_.models[:3], strict=True):
        for a, b in zip(old.networks, new.networks, strict=True):
            np.testing.assert_array_equal(a.centers_, b.centers_)
        assert old.threshold == new.threshold
    np.testing.assert_array_equal(clf.decision_function(X), before)  # the original untouched


def test_options_hold_every_parameter_rule():
    assert set(Options().params()) == set(RBFSetClassifier().get_params())
    with pytest.raises(ValueError, match=r"'sigma_coef' parameter of RBFSetClassifier"):
        Options.from_params({"sigma_coef": -1.0})
    with pytest.raises(InputError, match=r"relative_margin='auto' .* needs coverage"):
        Options.from_params({"relative_margin": "auto"})
    with pytest.raises(InputError, match=r"group_weights='calibrated' .* combine='sum-distance'"):
        Options.from_params({"group_weights": "calibrated", "coverage": 0.9})
    assert Options(shuffle=True, scaling="standard").coupled() == ["shuffle", "scaling"]
    with pytest.raises(InputError, match=r"me trains each class alone, but \['coverage'\]"):
        Options(coverage=0.9).check_independent("me")


def test_from_state_checks_the_parameters(fitted):
    clf, _ = fitted
    with pytest.raises(InputError, match=r"relative_margin='auto' .* needs coverage"):
        RBFSetClassifier.from_state(clf.state_, relative_margin="auto")


def test_a_value_added_in_a_later_format_is_not_expected_in_older_files(fitted, monkeypatch):
    import rgbd_rbf.classify._layout as layout_module

    extra = ClassValue("threshold", "threshold_copy", np.float64, np.float64, since=6)
    monkeypatch.setattr(layout_module, "CLASS_VALUES", (*CLASS_VALUES, extra))
    clf, _ = fitted
    v5, v6 = clf.state_.to_arrays(5), clf.state_.to_arrays(6)
    assert set(v6) - set(v5) == {"learned_threshold_copy"}
    options, layout = Options.from_params(clf.get_params()), clf.state_.layout()
    old = ClassifierState.from_arrays(v5, layout, options, 5)
    np.testing.assert_array_equal(old.stacked("threshold"), clf.thresholds_)
    with pytest.raises(StateError, match=r"missing or unexpected: \['learned_threshold_copy'\]"):
        ClassifierState.from_arrays(v5, layout, options, 6)
