"""Form cues (``form_cues=True``), ``shape_transform="log-skew"`` and ``exemplars="all"``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _model_files import as_format

from rgbd_rbf import load_model, load_predictor, save_model
from rgbd_rbf.classify import FORM_CUE_NAMES, Options, RBFSetClassifier, skew_reducing_columns
from rgbd_rbf.classify._cues import append_form_cues
from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.evaluation import ColumnLog
from rgbd_rbf.models.parallel import fit_parallel
from rgbd_rbf.models.persistence import FORMAT_VERSION

ROBUST = {"scaling": "standard", "combine": "sum-centre-distance", "coverage": 0.9,
          "calibration": "global", "membership": "exemplars", "novelty": "nearest-exemplar",
          "relative_margin": 1.1}  # fmt: skip


def _box(sides: tuple[float, float, float], colour: float) -> np.ndarray:
    """A signature row of a solid box: sides, the variances of a uniform slab, a colour."""
    s = np.array(sides)
    return np.r_[s, s**2 / 12.0, [colour, 0.1, 0.5], [0.01, 0.005, 0.001]]


def _signatures(seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two classes of 12-number signatures, positive, spread over decades."""
    rng = np.random.default_rng(seed)
    flat = [_box((rng.uniform(0.1, 0.4), rng.uniform(0.05, 0.1), 0.01), 0.2) for _ in range(40)]
    cube = [_box(tuple(rng.uniform(0.05, 0.4) * np.r_[1.0, 0.9, 0.8]), 0.6) for _ in range(40)]
    X = np.array(flat + cube) * rng.uniform(0.95, 1.05, (80, 12))
    y = np.repeat(["flat", "cube"], 40)
    groups = np.array([f"{label}{i % 4}" for i, label in enumerate(y)])
    return X, y, groups


def test_cues_are_the_documented_ratios() -> None:
    cues = append_form_cues(_box((4.0, 2.0, 1.0), 0.3)[None])[0, 12:]
    # a solid slab: every fill ratio is 1/12
    np.testing.assert_allclose(cues, [0.5, 0.25, 0.25, 1 / 16, 1 / 12, 1 / 12, 1 / 12])
    assert len(FORM_CUE_NAMES) == 7


def test_cues_do_not_depend_on_size_or_colour() -> None:
    small = _box((0.4, 0.2, 0.1), 0.1)
    large = _box((1.2, 0.6, 0.3), 0.9)  # three times the size, another colour
    np.testing.assert_allclose(
        append_form_cues(small[None])[0, 12:], append_form_cues(large[None])[0, 12:], rtol=1e-12
    )


def test_degenerate_region_gives_finite_cues() -> None:
    point = np.zeros((1, 12))
    assert np.isfinite(append_form_cues(point)).all()


def test_classifier_with_cues_has_a_form_group_and_twelve_inputs() -> None:
    X, y, groups = _signatures()
    clf = RBFSetClassifier(**ROBUST, form_cues=True, exemplars=16, shape_transform="log-positive")
    clf.fit(X, y, groups=groups)
    assert clf.n_features_in_ == 12 and clf.state_.n_features == 19
    assert clf.group_names_[-1] == "form" and clf.groups_[-1].tolist() == list(range(12, 19))
    assert all(e.shape[1] == 19 for e in clf.exemplars_)
    # the exemplars are the training samples with their cues, in model space
    Xm = clf.state_.model_space(X)
    np.testing.assert_array_equal(Xm[:, :12], clf.state_.model_space(X)[:, :12])
    assert all(np.any(np.all(Xm == e, axis=1)) for e in clf.exemplars_[0])
    assert (clf.predict(X) == y).mean() > 0.9
    with pytest.raises(ValueError, match="X has 19 features"):
        clf.predict(np.c_[X, X[:, :7]])


def test_cues_change_the_answer_only_when_on() -> None:
    X, y, groups = _signatures()
    off = RBFSetClassifier(**ROBUST, exemplars=16).fit(X, y, groups=groups)
    default = RBFSetClassifier(**ROBUST, exemplars=16, form_cues=False).fit(X, y, groups=groups)
    np.testing.assert_array_equal(off.decision_function(X), default.decision_function(X))
    on = RBFSetClassifier(**ROBUST, exemplars=16, form_cues=True).fit(X, y, groups=groups)
    assert on.decision_function(X).shape == off.decision_function(X).shape
    assert not np.array_equal(on.nonconformity(X), off.nonconformity(X))


def test_cues_need_the_twelve_column_signature() -> None:
    with pytest.raises(InputError, match="needs the 12-column signature; got 3 columns"):
        RBFSetClassifier(form_cues=True).fit(np.ones((4, 3)) + np.arange(4)[:, None], [0, 0, 1, 1])


def test_partial_fit_with_cues_leaves_the_other_class_unchanged() -> None:
    X, y, groups = _signatures()
    first = y == "flat"
    clf = RBFSetClassifier(**ROBUST, form_cues=True, exemplars=16)
    clf.fit(X[first], y[first], groups=groups[first])
    before = clf.nonconformity(X)[:, 0]
    clf.partial_fit(X[~first], y[~first], groups=groups[~first])
    assert clf.classes_.tolist() == ["cube", "flat"]
    np.testing.assert_array_equal(clf.nonconformity(X)[:, 1], before)


def test_all_exemplars_keeps_every_training_sample() -> None:
    X, y, groups = _signatures()
    clf = RBFSetClassifier(**ROBUST, exemplars="all").fit(X, y, groups=groups)
    assert clf.n_exemplars_.tolist() == [40, 40]


@pytest.mark.parametrize(
    "params",
    [
        {"form_cues": True, "exemplars": "all", "shape_transform": "log-skew"},
        {"form_cues": True, "exemplars": 8, "shape_transform": "log-var", "cascade": True},
    ],
)
def test_new_options_round_trip_through_the_model_file(tmp_path, params) -> None:
    X, y, groups = _signatures()
    clf = RBFSetClassifier(**ROBUST, **params).fit(X, y, groups=groups)
    path = save_model(clf, tmp_path / "m.npz")
    with np.load(path) as npz:
        header = json.loads(npz["header"].tobytes())
    assert header["n_features_in"] == 12 and header["format_version"] == FORMAT_VERSION
    again, predictor = load_model(path), load_predictor(path)
    np.testing.assert_array_equal(again.decision_function(X), clf.decision_function(X))
    np.testing.assert_array_equal(predictor.decision_function(X), clf.decision_function(X))
    assert again.n_features_in_ == predictor.n_features_in_ == 12
    np.testing.assert_array_equal(again.log_columns_, clf.log_columns_)


def test_an_older_format_file_claiming_the_new_options_is_refused(tmp_path) -> None:
    X, y, groups = _signatures()
    clf = RBFSetClassifier(**ROBUST, form_cues=True, exemplars=8).fit(X, y, groups=groups)
    path = save_model(clf, tmp_path / "m.npz")
    with pytest.raises(ModelFileError, match="came with format 6"):
        load_model(as_format(path, tmp_path / "old.npz", 5))


def test_log_skew_logs_the_columns_a_log_makes_symmetric() -> None:
    rng = np.random.default_rng(1)
    X = np.c_[
        np.exp(rng.normal(0.0, 1.5, 200)),  # log-normal: symmetric after the log
        rng.beta(5.0, 1.5, 200) + 0.5,  # positive, skewed left: a log skews it more
        rng.normal(0.0, 1.0, 200),  # signed
    ]
    assert skew_reducing_columns(X).tolist() == [0]
    clf = RBFSetClassifier(shape_transform="log-skew", groups=[[0], [1], [2]])
    clf.fit(X, np.repeat(["a", "b"], 100))
    assert clf.log_columns_.tolist() == [0]
    assert ColumnLog("log-skew").fit(X).columns_.tolist() == [0]


def test_cues_train_class_by_class_as_in_one_fit() -> None:
    # the cues are a function of each row alone: classes trained apart merge into the same model
    X, y, _ = _signatures()
    serial = RBFSetClassifier(form_cues=True, combine="sum-centre-distance").fit(X, y)
    merged = fit_parallel(X, y, 1, form_cues=True, combine="sum-centre-distance")
    np.testing.assert_array_equal(merged.decision_function(X), serial.decision_function(X))
    assert merged.n_features_in_ == 12


@pytest.mark.parametrize("transform", ["log-positive", "log-skew"])
def test_fitted_log_columns_couple_the_classes(transform) -> None:
    assert Options(shape_transform=transform).coupled() == ["shape_transform"]
    assert Options(shape_transform="log-var").coupled() == []
    X, y, _ = _signatures()
    with pytest.raises(InputError, match="shape_transform"):
        fit_parallel(X, y, 1, shape_transform=transform)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"exemplars": "some"}, "The 'exemplars' parameter .* among .*all"),
        ({"form_cues": "yes"}, "The 'form_cues' parameter"),
        ({"shape_transform": "log-skews"}, "The 'shape_transform' parameter"),
    ],
)
def test_new_option_values_out_of_range_are_refused(params, match) -> None:
    X, y, groups = _signatures()
    with pytest.raises(ValueError, match=match):  # scikit-learn's check at fit
        RBFSetClassifier(**params).fit(X, y, groups=groups)
    with pytest.raises(InputError, match=match):  # the same rule when a model file is read
        Options.from_params(params)


def test_cues_read_the_signature_when_further_columns_follow_it() -> None:
    X, y, _ = _signatures()
    extra = np.random.default_rng(1).normal(size=(len(X), 2))
    groups = {"size": [0, 1, 2], "mass": [3, 4, 5], "colour_mean": [6, 7, 8],
              "colour_var": [9, 10, 11], "surface": [12, 13]}  # fmt: skip
    clf = RBFSetClassifier(**ROBUST, exemplars=16, form_cues=True, groups=groups)
    clf.fit(np.hstack([X, extra]), y)
    assert clf.predict_set(np.hstack([X, extra])).shape == (len(X), len(clf.classes_))
    np.testing.assert_array_equal(append_form_cues(np.hstack([X, extra]))[:, 14:],
                                  append_form_cues(X)[:, 12:])  # fmt: skip
