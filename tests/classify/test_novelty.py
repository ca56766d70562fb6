"""``novelty="nearest-node"``: a class-free novelty test kept apart from membership (issue 13)."""

import json
from pathlib import Path

import numpy as np
import pytest
from _model_files import as_format
from sklearn.utils._param_validation import InvalidParameterError

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.classify import PRESETS, Options
from rgbd_rbf.classify._calibrate import conformal_threshold, cross_fit_folds
from rgbd_rbf.errors import InputError, ModelFileError

GROUPS = [[0], [1]]  # two one-column groups: the per-group sum is visible
PARAMS = {"combine": "sum-centre-distance", "coverage": 0.9, "calibration": "global",
          "groups": GROUPS, "novelty": "nearest-node", "novelty_coverage": 0.8}  # fmt: skip
MODELS = Path(__file__).parents[1] / "data" / "models"


def _data(seed=0):
    """Two 2-D classes, 10 calibration groups of 12 rows each."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal(0.0, 1.0, (60, 2)), rng.normal(6.0, 0.5, (60, 2))])
    y = np.repeat(["wide", "tight"], 60)
    return X, y, np.arange(120) // 12


def _nearest(points, centres):
    """Distance of each point to its nearest centre, by brute force."""
    return np.sqrt(((points[:, None, :] - centres[None, :, :]) ** 2).sum(-1)).min(axis=1)


def _brute_novelty(clf, X, frames=False):
    """Sum over groups of the distance to the nearest centre of any class (model space)."""
    Xm = clf.state_.model_space(np.asarray(X, float))
    total = np.zeros(len(Xm))
    for g, cols in enumerate(clf.groups_):
        centres = []
        for k, nets in enumerate(clf.networks_):
            c = nets[g].centers_
            if frames:
                c = c * clf.class_scale_[k, cols] + clf.class_shift_[k, cols]
            centres.append(c)
        total += _nearest(Xm[:, cols], np.concatenate(centres))
    return total


def _reference_threshold(X, y, groups, coverage):
    """Cross-fit every class by hand: own fold nodes, the other class's final nodes."""
    finals = {c: RBFSetClassifier(groups=GROUPS).fit(X[y == c], y[y == c]) for c in np.unique(y)}
    scores = []
    for label in np.unique(y):
        rows = np.flatnonzero(y == label)
        other = next(c for c in finals if c != label)
        for hold in cross_fit_folds(groups[rows].astype(str), len(rows), 5):
            fold = RBFSetClassifier(groups=GROUPS).fit(X[rows[~hold]], y[rows[~hold]])
            held = X[rows[hold]]
            per_group = [
                np.minimum(
                    _nearest(held[:, [g]], fold.networks_[0][g].centers_),
                    _nearest(held[:, [g]], finals[other].networks_[0][g].centers_),
                )
                for g in range(2)
            ]
            scores.append(np.sum(per_group, axis=0))
    return conformal_threshold(np.concatenate(scores), coverage)[0]


def test_threshold_is_the_conformal_rank_of_the_cross_fitted_novelty():
    X, y, groups = _data()
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    assert clf.novelty_threshold_ == pytest.approx(_reference_threshold(X, y, groups, 0.8))


def test_novelty_score_is_the_summed_distance_to_any_class_nearest_node():
    X, y, groups = _data(1)
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    Xt = np.random.default_rng(2).uniform(-4.0, 10.0, (300, 2))
    np.testing.assert_allclose(clf.novelty_score(Xt), _brute_novelty(clf, Xt), rtol=1e-12)
    # each group may take its nearest node from a different class: (0, 6) is near both
    assert clf.novelty_score([[0.0, 6.0]])[0] < 1.0
    assert clf.nonconformity([[0.0, 6.0]]).min() > 3.0


def test_novelty_score_undoes_the_class_frames():
    X, y, groups = _data(3)
    clf = RBFSetClassifier(**PARAMS, scaling="class").fit(X, y, groups=groups)
    Xt = np.random.default_rng(4).uniform(-4.0, 10.0, (200, 2))
    expected = _brute_novelty(clf, Xt, frames=True)
    np.testing.assert_allclose(clf.novelty_score(Xt), expected, rtol=1e-10)


def test_sets_are_emptied_beyond_the_threshold_and_kept_otherwise():
    X, y, groups = _data(5)
    off = RBFSetClassifier(**{**PARAMS, "novelty": None}).fit(X, y, groups=groups)
    on = RBFSetClassifier(**PARAMS, outlier_label="unknown").fit(X, y, groups=groups)
    Xt = np.random.default_rng(6).uniform(-6.0, 12.0, (600, 2))
    novel = on.novelty_score(Xt) > on.novelty_threshold_
    assert 0 < novel.sum() < len(Xt)
    expected = off.predict_set(Xt) & ~novel[:, None]
    np.testing.assert_array_equal(on.predict_set(Xt), expected)
    np.testing.assert_array_equal(on.decision_function(Xt) >= 0.5, expected)
    assert (on.predict(Xt)[novel] == "unknown").all()
    # membership itself is untouched: same networks, same class scores
    np.testing.assert_array_equal(on.nonconformity(Xt), off.nonconformity(Xt))


def test_default_is_off_and_changes_nothing():
    X, y, groups = _data(7)
    clf = RBFSetClassifier(**{**PARAMS, "novelty": None}).fit(X, y, groups=groups)
    assert np.isnan(clf.novelty_threshold_)
    other = RBFSetClassifier(**{**PARAMS, "novelty": None, "novelty_coverage": 0.5})
    other.fit(X, y, groups=groups)
    Xt = np.random.default_rng(8).uniform(-6.0, 12.0, (400, 2))
    np.testing.assert_array_equal(clf.predict_set(Xt), other.predict_set(Xt))
    assert RBFSetClassifier().get_params()["novelty"] is None and Options().novelty is None
    assert "novelty" not in PRESETS["paper"]


@pytest.mark.parametrize("coverage", [0.5, 0.8, 0.95])
def test_novelty_coverage_orders_the_thresholds(coverage):
    X, y, groups = _data(9)
    low = RBFSetClassifier(**{**PARAMS, "novelty_coverage": coverage}).fit(X, y, groups=groups)
    high = RBFSetClassifier(**{**PARAMS, "novelty_coverage": 0.99}).fit(X, y, groups=groups)
    assert low.novelty_threshold_ < high.novelty_threshold_
    np.testing.assert_array_equal(low.thresholds_, high.thresholds_)


def test_partial_fit_adds_nodes_to_the_pool_and_freezes_everything_else():
    X, y, groups = _data(10)
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    before = {k: [(n.centers_.copy(), n.weights_.copy()) for n in nets]
              for k, nets in zip(clf.classes_, clf.networks_, strict=True)}  # fmt: skip
    thresholds, novelty_threshold = clf.thresholds_.copy(), clf.novelty_threshold_
    new = np.random.default_rng(11).normal(-10.0, 0.5, (30, 2))
    assert (clf.novelty_score(new) > novelty_threshold).all()  # novel before the class exists
    clf.partial_fit(new, ["far"] * 30, groups=np.arange(30) // 10)
    assert clf.novelty_threshold_ == novelty_threshold
    for label, nets in zip(clf.classes_, clf.networks_, strict=True):
        if label in before:
            for (c, w), net in zip(before[label], nets, strict=True):
                assert np.array_equal(c, net.centers_) and np.array_equal(w, net.weights_)
    kept = clf.classes_ != "far"
    np.testing.assert_array_equal(clf.thresholds_[kept], thresholds)
    np.testing.assert_allclose(clf.novelty_score(new), _brute_novelty(clf, new), rtol=1e-12)
    assert (clf.novelty_score(new) <= novelty_threshold).mean() > 0.9  # its nodes joined


def test_model_file_round_trip(tmp_path):
    X, y, groups = _data(12)
    clf = RBFSetClassifier(**PARAMS).fit(X, y, groups=groups)
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    assert loaded.novelty_threshold_ == clf.novelty_threshold_
    Xt = np.random.default_rng(13).uniform(-6.0, 12.0, (300, 2))
    np.testing.assert_array_equal(loaded.novelty_score(Xt), clf.novelty_score(Xt))
    np.testing.assert_array_equal(loaded.predict_set(Xt), clf.predict_set(Xt))


def test_an_old_format_file_claiming_novelty_is_refused(tmp_path):
    X, y, groups = _data(16)
    path = save_model(RBFSetClassifier(**PARAMS).fit(X, y, groups=groups), tmp_path / "m.npz")
    newer = ("learned_novelty", "exemplars_")  # entries format 3 did not have
    old = as_format(path, tmp_path / "v3.npz", 3, drop=lambda name: name.startswith(newer))
    with pytest.raises(ModelFileError, match=r"novelty='nearest-node' but a format-3 file"):
        load_model(old)


def test_a_format_3_file_loads_with_novelty_off():
    model = load_model(MODELS / "robust_v3.npz")
    assert model.novelty is None and np.isnan(model.novelty_threshold_)


def _tamper(path, out, value, novelty):
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    header = json.loads(arrays["header"].tobytes())
    header["params"]["novelty"] = novelty
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    arrays["learned_novelty"] = np.array([value])
    np.savez(out, **arrays)
    return out


@pytest.mark.parametrize(
    ("novelty", "value", "match"),
    [
        ("nearest-node", np.nan, r"learned_novelty is nan; expected NaN for novelty=None"),
        ("nearest-node", -1.0, r"learned_novelty is -1\.0; .* finite number >= 0"),
        (None, 2.0, r"learned_novelty is 2\.0; expected NaN for novelty=None"),
    ],
)
def test_a_tampered_novelty_threshold_is_refused(tmp_path, novelty, value, match):
    X, y, groups = _data(14)
    path = save_model(RBFSetClassifier(**PARAMS).fit(X, y, groups=groups), tmp_path / "m.npz")
    with pytest.raises(ModelFileError, match=match):
        load_model(_tamper(path, tmp_path / "bad.npz", value, novelty))


@pytest.mark.parametrize(
    ("params", "error", "match"),
    [
        ({"novelty": "nearest-sample"}, InvalidParameterError, r"'novelty' parameter"),
        ({"novelty_coverage": 1.0}, InvalidParameterError, r"'novelty_coverage' parameter"),
        ({"novelty_coverage": 0.0}, InvalidParameterError, r"'novelty_coverage' parameter"),
        ({"coverage": None}, InputError, r"novelty='nearest-node' .* needs coverage=<float>"),
    ],
)
def test_bad_parameters_raise(params, error, match):
    X, y, groups = _data(15)
    with pytest.raises(error, match=match):
        RBFSetClassifier(**{**PARAMS, **params}).fit(X, y, groups=groups)


def test_novelty_couples_the_classes():
    assert "novelty" in Options(coverage=0.9, novelty="nearest-node").coupled()
    assert "novelty" not in Options(coverage=0.9).coupled()
