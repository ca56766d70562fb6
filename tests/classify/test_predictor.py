"""SetPredictor: the estimator's answers from its state, and the rules checked without sklearn."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import InvalidParameterError

from rgbd_rbf.classify import PRESETS, Options, RBFSetClassifier, SetPredictor
from rgbd_rbf.classify._params import PARAMETER_RULES, check_parameters, random_state
from rgbd_rbf.errors import InputError


def _data(seed=0, n=20):
    rng = np.random.default_rng(seed)
    means = rng.uniform(0.05, 1.0, size=(3, 12))
    X = np.concatenate([m * (1 + 0.2 * rng.normal(size=(n, 12))) for m in means])
    return np.abs(X), np.repeat(["cup", "box", "fan"], n), np.repeat(np.arange(3 * n) // 5, 1)


@pytest.mark.parametrize(
    "params",
    [
        PRESETS["robust"],
        PRESETS["paper"],
        {"combine": "product", "outlier_label": "none", "scaling": "class"},
        {**PRESETS["robust"], "relative_margin": "auto", "novelty": None},
    ],
)
def test_the_predictor_answers_as_the_estimator_bit_for_bit(params):
    X, y, groups = _data()
    clf = RBFSetClassifier(**params).fit(X, y, groups=groups)
    predictor = SetPredictor(clf.state_, Options.from_params(clf.get_params()))
    Xq = X * np.random.default_rng(1).uniform(0.7, 1.4, size=X.shape)
    for name in ("decision_function", "predict_set", "predict", "nonconformity", "novelty_score"):
        np.testing.assert_array_equal(getattr(predictor, name)(Xq), getattr(clf, name)(Xq))
    assert predictor.classes_ is clf.state_.classes and predictor.n_features_in_ == 12


def test_bad_rows_are_refused_with_a_message():
    X, y, _ = _data()
    predictor = SetPredictor(RBFSetClassifier().fit(X, y).state_, Options())
    with pytest.raises(InputError, match=r"X has 3 features, but this model expects 12"):
        predictor.predict_set(X[:, :3])
    with pytest.raises(InputError, match=r"X must be a 2-D array"):
        predictor.decision_function(X[0])
    bad = X[:2].copy()
    bad[1, 4] = np.nan
    with pytest.raises(InputError, match=r"X contains NaN or infinity"):
        predictor.predict(bad)


# JSON values a tampered model file could hold, for every parameter
_VALUES = [
    *(None, True, False, 0, 1, 2, -1, 5, 2**32, 0.0, 0.5, 1.0, 1.5, -0.5),
    *(float("nan"), float("inf"), float("-inf"), "", [0, 1], {"a": [0]}),
    *("auto", "log", "standard", "class", "and", "max", "pooled", "global", "calibrated"),
    *("nearest-node", "max-nn", "sum-centre-distance"),
]


@pytest.mark.parametrize("name", sorted(PARAMETER_RULES))
def test_the_rules_accept_exactly_what_sklearn_accepts(name):
    for value in _VALUES:
        try:
            RBFSetClassifier(**{name: value})._validate_params()
            sklearn_ok = True
        except InvalidParameterError:
            sklearn_ok = False
        try:
            check_parameters({name: value})
            ours_ok = True
        except InputError as err:
            assert f"The {name!r} parameter of RBFSetClassifier must be" in str(err)
            ours_ok = False
        assert ours_ok == sklearn_ok, (name, value)


def test_random_state_is_sklearns():
    assert random_state(None) is check_random_state(None)
    rng = np.random.RandomState(4)
    assert random_state(rng) is rng
    assert random_state(7).randint(1000, size=5).tolist() == (
        check_random_state(7).randint(1000, size=5).tolist()
    )
    with pytest.raises(InputError, match=r"random_state must be None, an int or a RandomState"):
        random_state("seven")


def test_the_options_defaults_are_the_estimators():
    # a model file records only the parameters it was saved with; loading without
    # scikit-learn fills the others from Options, which must be the estimator's defaults
    assert Options().params() == RBFSetClassifier().get_params()


def test_predictor_of_our_estimator_answers_as_it_does():
    from rgbd_rbf.classify import predictor_of

    X, y, _ = _data()
    clf = RBFSetClassifier().fit(X, y)
    predictor = predictor_of(clf)
    assert isinstance(predictor, SetPredictor) and predictor_of(predictor) is predictor
    np.testing.assert_array_equal(predictor.decision_function(X), clf.decision_function(X))
    clf.set_params(threshold=0.7)  # the current parameters, not those of an earlier call
    np.testing.assert_array_equal(predictor_of(clf).predict_set(X), clf.predict_set(X))

    class Subclass(RBFSetClassifier):
        pass

    assert predictor_of(Subclass().fit(X, y)) is None and predictor_of(object()) is None
    with pytest.raises(InputError, match="NaN or infinity"):
        predictor.decision_function(np.full((1, 12), np.nan))


def test_predictor_of_a_trained_model_is_its_estimators():
    from rgbd_rbf.classify import predictor_of
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.models.trained import TrainedModel

    X, y, _ = _data()
    clf = RBFSetClassifier().fit(X, y)
    predictor = predictor_of(TrainedModel(clf, DEFAULT_SETTINGS))
    np.testing.assert_array_equal(predictor.decision_function(X), clf.decision_function(X))
    kept = SetPredictor(clf.state_, clf._options())
    assert predictor_of(TrainedModel(kept, DEFAULT_SETTINGS)) is kept
    assert predictor_of(TrainedModel(object(), DEFAULT_SETTINGS)) is None
