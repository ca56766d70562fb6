"""The baselines' representations: the form cues' transform is the robust preset's own space."""

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import FormCues, GroupWeights, transformed_baseline


def _signatures(seed=0, n=40):
    rng = np.random.default_rng(seed)
    X = np.abs(rng.normal(1.0, 0.3, (n, 12))) + 0.05
    X[:, :3] = np.sort(X[:, :3], axis=1)[:, ::-1]  # box sides s1 >= s2 >= s3, as signatures
    y = np.array(["a", "b"] * (n // 2))
    return X, y


def test_the_form_transform_is_the_robust_presets_model_space():
    X, y = _signatures()
    groups = np.tile(np.repeat(["g0", "g1"], 10), 2)
    model = RBFSetClassifier.from_preset("robust").fit(X, y, groups=groups)
    assert model.form_cues  # the preset appends the cues
    baseline = transformed_baseline("1-nn", "log-var-weighted-form").fit(X, y)
    np.testing.assert_allclose(baseline[:-1].transform(X), model.state_.model_space(X), atol=1e-9)


def test_the_plain_weighted_transform_keeps_the_twelve_columns():
    X, y = _signatures()
    assert transformed_baseline("1-nn", "log-var-weighted").fit(X, y)[:-1].transform(X).shape == (
        40,
        12,
    )


def test_form_cues_need_the_signature_and_a_form_weight_needs_the_cues():
    with pytest.raises(InputError, match="12-column signature"):
        FormCues().fit(np.ones((2, 13)))
    with pytest.raises(InputError, match="form cues' columns"):
        GroupWeights({"form": 2.0}).fit(np.ones((2, 12)))
    out = GroupWeights({"form": 2.0}).fit(np.ones((1, 19))).transform(np.ones((1, 19)))
    assert out[0, :12].tolist() == [1.0] * 12 and out[0, 12:].tolist() == [2.0] * 7
