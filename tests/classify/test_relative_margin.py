"""The relative rule (``relative_margin``) and the score/set invariant in every mode (issue 6)."""

import itertools
import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.classify._relative import (
    RELATIVE_ALPHA,
    auto_margin,
    normalised,
    ratios,
    relative_keep,
)
from rgbd_rbf.errors import InputError, ModelFileError


def _blobs(seed=0, n=24, n_classes=3, spread=0.3):
    """Positive 12-column signatures, overlapping classes (so sets hold several labels)."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(1.0, 3.0, size=(n_classes, 12))
    X = np.concatenate([c * np.exp(rng.normal(0, spread, (n, 12))) for c in centres])
    y = np.repeat(np.array(["a", "b", "c", "d"][:n_classes]), n)
    groups = np.tile(np.repeat(["g0", "g1", "g2", "g3"], n // 4), n_classes)
    return X, y, groups


def _grid():
    """Every combination of the options that change how sets and scores are made."""
    for combine, coverage, margin, scaling in itertools.product(
        ("and", "product", "mean", "sum-distance", "sum-centre-distance"),
        (None, 0.9),
        (None, 1.5, "auto"),
        (None, "standard", "class"),
    ):
        if margin == "auto" and coverage is None:
            continue
        weights = [None]
        if coverage is not None and combine.startswith("sum"):
            weights.append("calibrated")
        for w in weights:
            yield {"combine": combine, "coverage": coverage, "relative_margin": margin,
                   "scaling": scaling, "shape_transform": "log", "group_weights": w}  # fmt: skip


def test_sets_are_scores_at_least_one_half_in_every_mode():
    X, y, groups = _blobs()
    rng = np.random.default_rng(1)
    Xq = np.concatenate([X, X * np.exp(rng.normal(0, 0.5, X.shape))])
    n_modes = 0
    for params in _grid():
        clf = RBFSetClassifier(**params).fit(X, y, groups=groups)
        sets, scores = clf.predict_set(Xq), clf.decision_function(Xq)
        np.testing.assert_array_equal(sets, scores >= 0.5, err_msg=str(params))
        # larger = more typical: the best class of predict is one with the largest score
        assert (scores[np.arange(len(Xq)), np.searchsorted(clf.classes_, clf.predict(Xq))]
                == scores.max(axis=1)).all()  # fmt: skip
        n_modes += 1
    assert n_modes == 93


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    margin=st.one_of(st.none(), st.floats(1.0, 4.0), st.just("auto")),
    combine=st.sampled_from(["and", "sum-distance", "sum-centre-distance"]),
)
def test_invariant_holds_on_random_data(seed, margin, combine):
    X, y, groups = _blobs(seed=seed, n=12, spread=0.5)
    clf = RBFSetClassifier(coverage=0.8, combine=combine, relative_margin=margin)
    clf.fit(X, y, groups=groups)
    Xq = np.random.default_rng(seed).uniform(0.5, 4.0, size=(50, 12))
    np.testing.assert_array_equal(clf.predict_set(Xq), clf.decision_function(Xq) >= 0.5)


def test_calibrated_score_is_two_to_the_minus_normalised_nonconformity():
    X, y, groups = _blobs()
    clf = RBFSetClassifier(combine="sum-centre-distance", coverage=0.9).fit(X, y, groups=groups)
    r = clf.nonconformity(X) / clf.thresholds_
    scores = clf.decision_function(X)
    away = np.abs(r - 1.0) > 1e-9  # off the boundary, where the clamp to 0.5 may act
    np.testing.assert_allclose(scores[away], np.exp2(-r[away]), rtol=1e-12)


def test_relative_rule_against_its_definition():
    X, y, groups = _blobs()
    base = RBFSetClassifier(combine="sum-centre-distance", coverage=0.9).fit(X, y, groups=groups)
    clf = RBFSetClassifier(combine="sum-centre-distance", coverage=0.9, relative_margin=1.5)
    clf.fit(X, y, groups=groups)
    r = base.nonconformity(X) / base.thresholds_
    expected = (r <= 1.0) & (r <= 1.5 * r.min(axis=1, keepdims=True))
    np.testing.assert_array_equal(clf.predict_set(X), expected)
    assert clf.relative_margin_ == 1.5 and np.isinf(base.relative_margin_)
    assert base.predict_set(X).sum() > clf.predict_set(X).sum()  # the rule removed labels
    np.testing.assert_array_equal(clf.nonconformity(X), base.nonconformity(X))


def test_relative_rule_in_the_paper_output_mode():
    X, y, _ = _blobs()
    paper = RBFSetClassifier().fit(X, y)
    clf = RBFSetClassifier(relative_margin=2.0).fit(X, y)
    out = paper.decision_function(X)
    r = np.maximum(0.0, -np.log2(np.maximum(out, 1e-300)))
    expected = (out >= 0.5) & (r <= 2.0 * r.min(axis=1, keepdims=True))
    np.testing.assert_array_equal(clf.predict_set(X), expected)
    kept = clf.predict_set(X)
    np.testing.assert_array_equal(clf.decision_function(X)[kept], out[kept])


def test_auto_margin_is_the_conformal_quantile_of_held_out_ratios():
    X, y, groups = _blobs()
    clf = RBFSetClassifier(combine="sum-centre-distance", coverage=0.9, relative_margin="auto")
    clf.fit(X, y, groups=groups)
    assert 1.0 <= clf.relative_margin_ < np.inf
    rho = np.array([1.0, 1.0, 2.0, 3.0, 1.5])
    assert auto_margin(rho) == 3.0  # ceil(6 · 0.99) = 6 > 5: the largest
    assert RELATIVE_ALPHA == 0.01
    assert auto_margin(np.array([1.0, np.inf] * 10)) == np.inf


def test_ratio_and_normalisation_edge_cases():
    r_all = np.array([[0.0, 0.0], [2.0, 0.5]])
    np.testing.assert_array_equal(ratios(np.array([0.0, 1.0]), r_all, np.array([0, 0])),
                                  [1.0, 2.0])  # fmt: skip
    np.testing.assert_array_equal(ratios(np.array([0.5]), np.array([[0.0, 0.0]]), np.array([1])),
                                  [np.inf])  # fmt: skip
    r = normalised(np.array([[1.0, 3.0]]), np.array([np.inf, 3.0]))
    np.testing.assert_array_equal(r, [[0.0, 1.0]])
    np.testing.assert_array_equal(relative_keep(np.array([[0.0, 0.1]]), 5.0), [[True, False]])


def test_adding_a_class_only_removes_labels_under_the_relative_rule():
    X, y, groups = _blobs()
    first = y != "c"
    clf = RBFSetClassifier.from_preset("robust", relative_margin="auto", coverage=0.9)
    clf.fit(X[first], y[first], groups=groups[first])
    margin, nc, sets = clf.relative_margin_, clf.nonconformity(X), clf.predict_set(X)
    nets = [[(n.centers_.copy(), n.weights_.copy()) for n in row] for row in clf.networks_]
    clf.partial_fit(X[~first], y[~first], groups=groups[~first])
    assert clf.relative_margin_ == margin  # frozen at the first fit
    np.testing.assert_array_equal(clf.nonconformity(X)[:, :2], nc)
    for old, row in zip(nets, clf.networks_[:2], strict=True):
        for (c, w), net in zip(old, row, strict=True):
            np.testing.assert_array_equal(net.centers_, c)
            np.testing.assert_array_equal(net.weights_, w)
    assert not (clf.predict_set(X)[:, :2] & ~sets).any()


@pytest.mark.parametrize("margin", [None, 1.25, "auto"])
def test_save_load_keeps_the_margin(tmp_path, margin):
    X, y, groups = _blobs()
    clf = RBFSetClassifier.from_preset("robust", relative_margin=margin).fit(X, y, groups=groups)
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    assert loaded.relative_margin_ == clf.relative_margin_
    np.testing.assert_array_equal(loaded.predict_set(X), clf.predict_set(X))
    np.testing.assert_array_equal(loaded.decision_function(X), clf.decision_function(X))


def _rewrite(path, out, *, margin=None, version=None, drop=False):
    with np.load(path) as npz:
        arrays = {k: npz[k] for k in npz.files}
    header = json.loads(arrays["header"].tobytes())
    if version is not None:
        header["format_version"] = version
        arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
    if margin is not None:
        arrays["learned_relative_margin"] = np.array([margin])
    if drop:
        del arrays["learned_relative_margin"]
    if version is not None and version < 4:  # the novelty threshold came with format 4
        del arrays["learned_novelty"]
    if version is not None and version < 5:  # the exemplars came with format 5
        arrays = {k: v for k, v in arrays.items() if not k.startswith("exemplars_")}
    np.savez(out, **arrays)
    return out


def test_version_2_file_loads_with_the_rule_off(tmp_path):
    X, y, groups = _blobs()
    # format 2 predates the novelty test, the exemplars and the fitted log columns too
    old = {"relative_margin": None, "novelty": None, "novelty_accept": None, "exemplars": None,
           "group_scale": None, "form_cues": False,
           "membership": "nodes", "shape_transform": "log"}  # fmt: skip
    clf = RBFSetClassifier.from_preset("robust", **old)
    clf.fit(X, y, groups=groups)
    path = save_model(clf, tmp_path / "m.npz")
    loaded = load_model(_rewrite(path, tmp_path / "v2.npz", version=2, drop=True))
    assert loaded.relative_margin_ == np.inf
    np.testing.assert_array_equal(loaded.predict_set(X), clf.predict_set(X))


@pytest.mark.parametrize(
    ("margin_param", "saved", "match"),
    [
        (None, 2.0, r"learned_relative_margin is 2\.0; expected inf for relative_margin=None"),
        ("auto", 0.5, r"learned_relative_margin is 0\.5; expected inf .* a number >= 1"),
        ("auto", np.nan, r"learned_relative_margin holds NaN"),
        (1.25, 2.0, r"learned_relative_margin is 2\.0 but relative_margin=1\.25"),
    ],
)
def test_tampered_margin_is_refused(tmp_path, margin_param, saved, match):
    X, y, groups = _blobs()
    clf = RBFSetClassifier.from_preset("robust", relative_margin=margin_param)
    path = save_model(clf.fit(X, y, groups=groups), tmp_path / "m.npz")
    with pytest.raises(ModelFileError, match=match):
        load_model(_rewrite(path, tmp_path / "bad.npz", margin=saved))


def test_bad_margins_raise():
    X, y = [[0.0], [1.0], [5.0], [6.0]], ["a", "a", "b", "b"]
    with pytest.raises(InputError, match=r"relative_margin='auto' .* needs coverage=<float>"):
        RBFSetClassifier(relative_margin="auto").fit(X, y)
    with pytest.raises(ValueError, match=r"'relative_margin' parameter of RBFSetClassifier"):
        RBFSetClassifier(relative_margin=0.5).fit(X, y)
