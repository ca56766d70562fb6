"""Options beyond the paper (issue 6): transforms, combines, calibrated coverage, presets."""

import math

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.classify import PRESETS
from rgbd_rbf.classify._calibrate import class_scale, conformal_threshold, cross_fit_folds
from rgbd_rbf.errors import InputError
from rgbd_rbf.rbf import GaussianRBFNetwork, estimate_sigma

ROBUST_OPTIONS = [
    {},
    {"shape_transform": "log"},
    {"scaling": "standard"},
    {"scaling": "class"},
    {"sigma_rule": "median-nn"},
    {"combine": "product"},
    {"combine": "mean"},
    {"combine": "sum-distance"},
    {"combine": "sum-centre-distance"},
    {"coverage": 0.9},
    {"coverage": 0.9, "combine": "sum-distance", "group_weights": "calibrated"},
    {"coverage": 0.9, "calibration": "class"},
    PRESETS["robust"],
]


def _blobs(seed=0, n=30, n_classes=3):
    """Positive 12-column signatures (log-safe), classes far apart, 3 groups of 10 rows."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(1.0, 10.0, size=(n_classes, 12))
    X = np.concatenate([c * np.exp(rng.normal(0, 0.05, (n, 12))) for c in centres])
    y = np.repeat(np.array(["a", "b", "c"][:n_classes]), n)
    groups = np.tile(np.repeat(["g0", "g1", "g2"], n // 3), n_classes)
    return X, y, groups


def test_default_is_the_paper_and_presets():
    assert RBFSetClassifier().get_params() == RBFSetClassifier.from_preset("paper").get_params()
    robust = RBFSetClassifier.from_preset("robust", coverage=0.9)
    assert robust.coverage == 0.9 and robust.shape_transform == "log-var"
    expected = r"preset must be one of \['paper', 'robust', 'robust-surface'\]"
    with pytest.raises(InputError, match=expected):
        RBFSetClassifier.from_preset("fast")


@pytest.mark.parametrize("params", ROBUST_OPTIONS)
def test_each_option_fits_and_predicts_its_own_classes(params):
    X, y, groups = _blobs()
    clf = RBFSetClassifier(**params).fit(X, y, groups=groups)
    sets = clf.predict_set(X)
    assert sets.shape == (90, 3)
    hit = sets[np.arange(90), np.searchsorted(clf.classes_, y)]
    assert hit.mean() >= 0.8
    assert (clf.predict(X) == y).mean() == 1.0
    groups_of = 5 if clf.form_cues else 4  # the form cues are a fifth group
    assert clf.thresholds_.shape == (3,) and clf.group_weights_.shape == (3, groups_of)


@pytest.mark.parametrize("params", ROBUST_OPTIONS)
def test_adding_a_class_leaves_the_others_bit_identical(params):
    X, y, groups = _blobs()
    first = y != "c"
    clf = RBFSetClassifier(**params).fit(X[first], y[first], groups=groups[first])
    before = clf.decision_function(X).copy(), clf.predict_set(X).copy(), clf.thresholds_.copy()
    nonconformity = clf.nonconformity(X).copy()
    clf.partial_fit(X[~first], y[~first], groups=groups[~first])
    assert clf.classes_.tolist() == ["a", "b", "c"]
    np.testing.assert_array_equal(clf.nonconformity(X)[:, :2], nonconformity)
    np.testing.assert_array_equal(clf.thresholds_[:2], before[2])
    if params.get("relative_margin") is None:
        np.testing.assert_array_equal(clf.decision_function(X)[:, :2], before[0])
        np.testing.assert_array_equal(clf.predict_set(X)[:, :2], before[1])
    else:  # the relative rule: a better new class can only remove old labels from a set
        assert not (clf.predict_set(X)[:, :2] & ~before[1]).any()


@pytest.mark.parametrize("params", ROBUST_OPTIONS)
def test_save_load_keeps_options_and_thresholds(tmp_path, params):
    X, y, groups = _blobs()
    clf = RBFSetClassifier(**params).fit(X, y, groups=groups)
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    Xq = X * np.exp(np.random.default_rng(1).normal(0, 0.2, X.shape))
    np.testing.assert_array_equal(loaded.decision_function(Xq), clf.decision_function(Xq))
    np.testing.assert_array_equal(loaded.predict_set(Xq), clf.predict_set(Xq))
    np.testing.assert_array_equal(loaded.thresholds_, clf.thresholds_)
    np.testing.assert_array_equal(loaded.input_scale_, clf.input_scale_)
    assert loaded.get_params() == clf.get_params()


def test_version_1_file_still_loads(tmp_path):
    X, y, _ = _blobs()
    clf = RBFSetClassifier().fit(X, y)
    path = save_model(clf, tmp_path / "m.npz")
    import json

    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files if not k.startswith(("learned_", "exemplars_"))}
    header = json.loads(arrays["header"].tobytes())
    header["format_version"] = 1
    for key in ("shape_transform", "scaling", "sigma_rule", "combine", "coverage",
                "calibration", "calibration_folds", "group_weights"):  # fmt: skip
        header["params"].pop(key)
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    np.savez(tmp_path / "v1.npz", **arrays)
    loaded = load_model(tmp_path / "v1.npz")
    np.testing.assert_array_equal(loaded.predict_set(X), clf.predict_set(X))


def test_log_transform_and_standard_scaling_exact():
    X = np.array([[math.e] * 6 + [0.0] * 6, [math.e**3] * 6 + [2.0] * 6])
    clf = RBFSetClassifier(shape_transform="log", scaling="standard").fit(X, [0, 1])
    np.testing.assert_allclose(clf.input_shift_, [2.0] * 6 + [1.0] * 6)
    np.testing.assert_allclose(clf.input_scale_, [1.0] * 12)
    np.testing.assert_array_equal(clf.log_columns_, np.arange(6))
    with pytest.raises(InputError, match=r"shape_transform='log' takes the log of the groups"):
        RBFSetClassifier(shape_transform="log").fit([[1.0], [2.0]], [0, 1])


def test_global_scaling_is_frozen_at_the_first_fit():
    X, y, _ = _blobs()
    clf = RBFSetClassifier(scaling="standard").fit(X[y == "a"], y[y == "a"])
    shift = clf.input_shift_.copy()
    clf.partial_fit(X[y == "b"] * 100, y[y == "b"])
    np.testing.assert_array_equal(clf.input_shift_, shift)


def test_centre_distance_and_uncalibrated_threshold_exact():
    clf = RBFSetClassifier(combine="sum-centre-distance").fit([[0.0], [1.0]], [0, 0])
    # eq. (5): sigma = 2.1 × ½ × 1; nodes at 0 and 1 (1 > 0.5 sigma apart)
    assert clf.n_nodes_.tolist() == [[2]]
    np.testing.assert_allclose(clf.nonconformity([[3.0], [0.5]]), [[2.0], [0.5]])
    assert clf.thresholds_[0] == pytest.approx(1.05 * math.sqrt(2 * math.log(2)))
    assert clf.predict_set([[1.5], [3.0]]).ravel().tolist() == [True, False]


def test_soft_distance_inverts_one_gaussian():
    net = GaussianRBFNetwork.from_nodes([[0.0, 0.0]], [1.0], sigma=0.5)
    x = np.array([[0.3, 0.4]])
    np.testing.assert_allclose(net.distance(x), [0.5])
    np.testing.assert_allclose(net.log_predict(x), np.log(net.predict(x)))
    assert net.log_predict([[60.0, 0.0]])[0] == pytest.approx(-7200.0)  # no underflow
    with pytest.raises(InputError, match=r"kind must be 'soft' or 'centre'"):
        net.distance(x, kind="mahalanobis")


def test_negative_weight_nodes_are_left_out_of_the_log():
    net = GaussianRBFNetwork.from_nodes([[0.0], [5.0]], [1.0, -0.5], sigma=1.0)
    assert net.log_predict([[0.0]])[0] == pytest.approx(0.0)
    assert net.log_predict([[5.0]])[0] == pytest.approx(-12.5)


def test_median_sigma_rule():
    X = np.array([[0.0], [1.0], [2.0], [10.0]])
    assert estimate_sigma(X, 1.0, rule="median-nn") == 0.5
    assert estimate_sigma(X, 1.0) == 4.0
    with pytest.raises(InputError, match=r"rule must be one of \('max-nn', 'median-nn'\)"):
        estimate_sigma(X, rule="mean")


def test_conformal_threshold_and_folds():
    assert conformal_threshold(np.arange(1.0, 20.0), 0.9) == (18.0, True)  # ceil(20·0.9)=18
    assert conformal_threshold(np.arange(5.0), 0.95) == (4.0, False)
    with pytest.raises(InputError, match=r"at least one calibration score"):
        conformal_threshold(np.array([]), 0.9)
    folds = cross_fit_folds(np.array(["v1", "v4", "v1", "v4"]), 4, 5)
    assert [f.tolist() for f in folds] == [[True, False, True, False], [False, True, False, True]]
    assert class_scale(np.zeros(5)) == 1.0


def test_calibrated_coverage_on_exchangeable_data():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(600, 2))
    y = np.repeat(["a", "b"], 300)
    X[y == "b"] += 1.0
    groups = np.arange(600) // 20
    clf = RBFSetClassifier(combine="sum-centre-distance", coverage=0.9).fit(X, y, groups=groups)
    Xt = rng.normal(size=(4000, 2))
    yt = np.repeat(["a", "b"], 2000)
    Xt[yt == "b"] += 1.0
    hit = clf.predict_set(Xt)[np.arange(4000), np.searchsorted(clf.classes_, yt)]
    assert 0.85 <= hit.mean() <= 0.97
    assert clf.coverage_exact_.all() and clf.n_calibration_.tolist() == [300, 300]


def test_small_class_borrows_the_pooled_threshold():
    X, y, groups = _blobs(n=30)
    keep = (y != "c") | (np.arange(len(y)) % 30 < 6)  # class c: 6 samples
    clf = RBFSetClassifier(coverage=0.95, calibration="class").fit(
        X[keep], y[keep], groups=groups[keep]
    )
    assert clf.coverage_exact_.tolist() == [True, True, False]  # ceil(7 · 0.95) = 7 > 6
    k = 2
    assert clf.thresholds_[k] == pytest.approx(clf.pooled_threshold_ * clf.calibration_scale_[k])


@pytest.mark.parametrize(
    ("params", "fit_kwargs", "match"),
    [
        ({"group_weights": "calibrated"}, {}, r"group_weights='calibrated' .* needs coverage"),
        ({"coverage": 1.5}, {}, r"'coverage' parameter of RBFSetClassifier must be"),
        ({"combine": "or"}, {}, r"'combine' parameter of RBFSetClassifier must be"),
        ({"coverage": 0.9}, {"groups": ["g"] * 3}, r"one calibration group per sample \(4\)"),
    ],
)
def test_bad_options_raise(params, fit_kwargs, match):
    X, y = [[0.0], [1.0], [5.0], [6.0]], ["a", "a", "b", "b"]
    # scikit-learn's InvalidParameterError and our InputError are both ValueErrors
    with pytest.raises(ValueError, match=match):
        RBFSetClassifier(**params).fit(X, y, **fit_kwargs)


def test_calibration_needs_two_samples_per_class():
    with pytest.raises(InputError, match=r"at least 2 samples of each class; class 'b' has 1"):
        RBFSetClassifier(coverage=0.9).fit([[0.0], [1.0], [5.0]], ["a", "a", "b"])
