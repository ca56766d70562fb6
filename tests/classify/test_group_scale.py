"""``group_scale``: weights of the feature groups' standardised columns."""

import numpy as np
import pytest
from _model_files import as_format

from rgbd_rbf import RBFSetClassifier, load_model, load_predictor, save_model
from rgbd_rbf.errors import InputError, ModelFileError

GROUPS = {"a": [0, 1], "b": [2]}
BASE = {"scaling": "standard", "combine": "sum-centre-distance", "coverage": 0.9,
        "calibration": "global", "groups": GROUPS, "exemplars": 20,
        "membership": "exemplars", "novelty": "nearest-exemplar"}  # fmt: skip


def _data(seed=0):
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal((0, 0, 0), 1.0, (40, 3)), rng.normal((3, 0, 4), 1.0, (40, 3))])
    return X, np.repeat(["p", "q"], 40), np.arange(80) // 8


def test_a_weight_multiplies_its_groups_model_columns():
    X, y, groups = _data()
    plain = RBFSetClassifier(**BASE).fit(X, y, groups=groups)
    weighted = RBFSetClassifier(**BASE, group_scale={"b": 3.0}).fit(X, y, groups=groups)
    query = X[::7] + 0.5
    a, b = plain.state_.model_space(query), weighted.state_.model_space(query)
    np.testing.assert_allclose(b[:, :2], a[:, :2])
    np.testing.assert_allclose(b[:, 2], 3.0 * a[:, 2])


def test_the_weighted_group_counts_more_in_the_class_distance():
    X, y, groups = _data(1)
    weighted = RBFSetClassifier(**BASE, group_scale={"b": 3.0}).fit(X, y, groups=groups)
    Xm = weighted.state_.model_space(X[:5])
    # membership by the nearest exemplar: the summed group distances in the weighted space
    for k, exemplars in enumerate(weighted.exemplars_):
        diff = Xm[:, None] - exemplars[None]
        by_hand = (np.hypot(diff[..., 0], diff[..., 1]) + np.abs(diff[..., 2])).min(axis=1)
        np.testing.assert_allclose(weighted.nonconformity(X[:5])[:, k], by_hand, rtol=1e-12)


def test_it_round_trips_through_the_model_file(tmp_path):
    X, y, groups = _data(2)
    clf = RBFSetClassifier(**BASE, group_scale={"a": 0.5, "b": 2.0}).fit(X, y, groups=groups)
    path = save_model(clf, tmp_path / "m.npz")
    loaded, predictor = load_model(path), load_predictor(path)
    assert loaded.group_scale == {"a": 0.5, "b": 2.0}
    query = X * 1.2 + 0.3
    np.testing.assert_array_equal(loaded.decision_function(query), clf.decision_function(query))
    np.testing.assert_array_equal(predictor.predict_set(query), clf.predict_set(query))
    # the weights were folded into the saved scaling once, not again at loading
    np.testing.assert_array_equal(loaded.state_.model_space(query), clf.state_.model_space(query))


def test_an_older_format_file_claiming_it_is_refused(tmp_path):
    X, y, groups = _data(3)
    clf = RBFSetClassifier(**BASE, group_scale={"b": 2.0}).fit(X, y, groups=groups)
    old = as_format(save_model(clf, tmp_path / "m.npz"), tmp_path / "old.npz", 7)
    with pytest.raises(ModelFileError, match=r"old\.npz.*came with format 8"):
        load_model(old)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"group_scale": {"nope": 2.0}}, r"names groups \['nope'\]"),
        ({"group_scale": {"b": 0.0}}, "weights > 0"),
        ({"group_scale": {"b": "x"}}, "weights > 0"),
        ({"group_scale": {"b": 2.0}, "scaling": None}, "needs scaling='standard'"),
    ],
)
def test_bad_weights_raise(params, match):
    X, y, groups = _data(4)
    with pytest.raises(InputError, match=match):
        RBFSetClassifier(**{**BASE, **params}).fit(X, y, groups=groups)


def test_a_preset_estimator_does_not_share_the_presets_weights():
    from rgbd_rbf.classify import PRESETS
    from rgbd_rbf.models.fitting import preset_parameters

    before = dict(PRESETS["robust"]["group_scale"])
    clf = RBFSetClassifier.from_preset("robust")
    clf.group_scale["size"] = 9.0
    preset_parameters("robust")["group_scale"]["mass"] = 9.0
    assert PRESETS["robust"]["group_scale"] == before
