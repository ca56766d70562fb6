import numpy as np
import pytest

from rgbd_rbf.evaluation import log_shape_1nn
from rgbd_rbf.features import FEATURE_GROUPS


def test_size_compared_in_log_not_linear():
    # two classes whose sizes differ by a factor (0.01 m vs 0.1 m) and one much larger size
    # spread: in linear units the big spread of class "b" would dominate standardisation
    rng = np.random.default_rng(0)
    a = np.abs(rng.normal(1.0, 0.01, (30, 12)))
    b = np.abs(rng.normal(1.0, 0.01, (30, 12)))
    a[:, :3] = 0.01 * rng.uniform(0.9, 1.1, (30, 3))
    b[:, :3] = 0.1 * rng.uniform(0.9, 1.1, (30, 3))
    b[:5, :3] = 10.0  # a few huge outliers of class b
    X = np.r_[a, b]
    y = np.array(["a"] * 30 + ["b"] * 30)
    query = np.abs(rng.normal(1.0, 0.01, (2, 12)))
    query[0, :3], query[1, :3] = 0.012, 0.09
    assert log_shape_1nn().fit(X, y).predict(query).tolist() == ["a", "b"]


def test_zero_variance_is_finite():
    X = np.ones((4, 12))
    X[:2, 3:6] = 0.0  # a flat object: variance of mass exactly 0
    y = np.array(["flat", "flat", "solid", "solid"])
    assert log_shape_1nn().fit(X, y).predict(X).tolist() == y.tolist()


def test_transformed_baseline_refuses_an_unknown_kind() -> None:
    from rgbd_rbf.evaluation import transformed_baseline

    with pytest.raises(ValueError, match="kind must be one of"):
        transformed_baseline("forest", "log")


def test_column_log_refuses_an_unknown_transform() -> None:
    from rgbd_rbf.evaluation import ColumnLog

    with pytest.raises(ValueError, match="kind must be one of"):
        ColumnLog("sqrt").fit(np.ones((2, 12)))


def test_column_log_positive_logs_only_positive_columns() -> None:
    from rgbd_rbf.evaluation import ColumnLog

    X = np.array([[1.0, -1.0, np.e], [np.e, 2.0, 1.0]])
    out = ColumnLog("log-positive").fit(X).transform(X)
    np.testing.assert_allclose(out, [[0.0, -1.0, 1.0], [1.0, 2.0, 0.0]])


def test_the_weighted_representation_is_log_var_with_the_presets_group_weights():
    from rgbd_rbf.classify import PRESETS
    from rgbd_rbf.evaluation import transformed_baseline

    rng = np.random.default_rng(3)
    X = np.abs(rng.normal(1.0, 0.3, (30, 12))) + 0.1
    y = np.repeat(["a", "b", "c"], 10)
    plain = transformed_baseline("1-nn", "log-var").fit(X, y)
    weighted = transformed_baseline("1-nn", "log-var-weighted").fit(X, y)
    a = plain[:-1].transform(X)
    b = weighted[:-1].transform(X)
    expected = a.copy()
    for name, weight in PRESETS["robust"]["group_scale"].items():
        if name in FEATURE_GROUPS:  # the form group is the preset's own cues, not a column
            expected[:, list(FEATURE_GROUPS[name])] *= weight
    np.testing.assert_allclose(b, expected)
    assert not np.allclose(a, b)  # the preset weighs its groups
