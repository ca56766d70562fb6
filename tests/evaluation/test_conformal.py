import numpy as np
import pytest
from sklearn.neighbors import KNeighborsClassifier

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import (
    SplitConformalClassifier,
    calibration_split,
    compare_baselines,
    conformal_quantile,
    format_baselines,
)


def test_quantile_rank():
    s = np.arange(1, 20) / 20.0  # 19 scores 0.05 … 0.95
    assert conformal_quantile(s, 0.1) == pytest.approx(s[17])  # ceil(20 * 0.9) = 18th
    assert conformal_quantile(s, 0.5) == pytest.approx(s[9])  # ceil(20 * 0.5) = 10th
    assert conformal_quantile(s, 0.01) == np.inf
    with pytest.raises(InputError, match=r"alpha must be in \(0, 1\)"):
        conformal_quantile(s, 1.5)
    with pytest.raises(InputError, match="at least one calibration object"):
        conformal_quantile(np.array([]), 0.1)


def test_exact_coverage_on_constructed_case():
    # the quantile is a calibration score: a test score equal to it is covered, one above is not
    s = np.array([0.1, 0.2, 0.3, 0.4])
    q = conformal_quantile(s, 0.4)
    assert q == 0.3 and (s <= q).mean() == 0.75


def test_group_split_keeps_groups_whole():
    y = np.repeat(["a", "b"], 20)
    groups = np.repeat(np.arange(8), 5)
    fit, cal = calibration_split(y, groups, fraction=0.25, random_state=3)
    assert set(groups[fit]).isdisjoint(groups[cal])
    assert set(y[fit]) == set(y[cal]) == {"a", "b"}
    assert np.array_equal(np.sort(np.r_[fit, cal]), np.arange(40))
    with pytest.raises(InputError, match="fraction must be in"):
        calibration_split(y, fraction=1.0)
    with pytest.raises(InputError, match="one entry per object"):
        calibration_split(y, groups[:3])


def test_marginal_coverage_over_many_seeds():
    # overlapping classes; exchangeable calibration and test data: mean coverage >= 1 - alpha
    alpha, covs = 0.2, []
    for seed in range(30):
        rng = np.random.default_rng(seed)
        y = rng.integers(0, 3, 260).astype(str)
        X = y.astype(float)[:, None] + rng.normal(0, 0.9, (260, 1))
        cp = SplitConformalClassifier(KNeighborsClassifier(7), alpha=alpha, random_state=seed)
        cp.fit(X[:160], y[:160])
        sets = cp.predict_set(X[160:])
        col = {c: k for k, c in enumerate(cp.classes_)}
        covs.append(np.mean([sets[i, col[c]] for i, c in enumerate(y[160:])]))
    assert np.mean(covs) >= 1 - alpha - 0.02
    assert np.mean(covs) <= 1 - alpha + 0.1


def test_unfitted_raises():
    with pytest.raises(InputError, match="not fitted"):
        SplitConformalClassifier(KNeighborsClassifier()).predict_set(np.zeros((1, 1)))


def test_compare_baselines_rows():
    rng = np.random.default_rng(0)
    X = np.r_[rng.normal(0, 1, (60, 3)), rng.normal(3, 1, (60, 3))]
    y = np.repeat(["a", "b"], 60)
    rows = compare_baselines(
        X[::2],
        y[::2],
        np.r_[X[1::2], X[:1]],
        np.r_[y[1::2], ["zz"]],
        target_coverage=0.9,
        groups=np.arange(60) // 6,
    )
    assert [r.method for r in rows] == ["knn", "knn+conformal", "svm", "svm+conformal"]
    assert rows[0].top1_accuracy > 0.9 and rows[1].target_coverage == pytest.approx(0.9)
    assert 0 < rows[1].mean_labels <= 2
    assert format_baselines(rows).count("\n") == 6
    with pytest.raises(InputError, match="no test object has a label seen"):
        compare_baselines(X, y, X[:2], ["q", "q"], target_coverage=0.9)


def test_compare_baselines_several_targets():
    rng = np.random.default_rng(1)
    X = np.r_[rng.normal(0, 1, (40, 2)), rng.normal(1, 1, (40, 2))]
    y = np.repeat(["a", "b"], 40)
    rows = compare_baselines(X[::2], y[::2], X[1::2], y[1::2], target_coverage=(0.5, 0.9))
    conf = [r for r in rows if r.method == "knn+conformal"]
    assert [r.target_coverage for r in conf] == pytest.approx([0.5, 0.9])
    assert conf[0].mean_labels <= conf[1].mean_labels


def test_platt_svc_needs_two_per_class():
    from rgbd_rbf.evaluation.baselines import PlattSVC

    with pytest.raises(InputError, match="at least 2 training objects per class"):
        PlattSVC().fit(np.arange(5.0)[:, None], ["a", "a", "a", "a", "b"])


def test_fold_conformal_threshold_is_the_quantile_of_the_pooled_out_of_fold_scores():
    from rgbd_rbf.evaluation import FoldConformalClassifier

    rng = np.random.default_rng(0)
    X = np.r_[rng.normal(0, 1, (30, 2)), rng.normal(2, 1, (30, 2))]
    y = np.array(["a"] * 30 + ["b"] * 30)
    first = np.r_[0:15, 30:45]
    second = np.r_[15:30, 45:60]
    folds = [(first, second), (second, first)]
    knn = KNeighborsClassifier(5)
    cp = FoldConformalClassifier(knn, alpha=0.2).fit(X, y, folds)
    scores = []
    for fit, val in folds:
        model = KNeighborsClassifier(5).fit(X[fit], y[fit])
        p = model.predict_proba(X[val])
        scores.append(1 - p[np.arange(len(val)), np.searchsorted(model.classes_, y[val])])
    assert cp.threshold_ == conformal_quantile(np.concatenate(scores), 0.2)
    assert cp.n_calibration_ == 60
    proba = KNeighborsClassifier(5).fit(X, y).predict_proba(X)
    assert np.array_equal(cp.predict_set(X), 1 - proba <= cp.threshold_)
    assert not hasattr(knn, "classes_")  # the estimator given is cloned, never fitted


def test_fold_conformal_refuses_empty_folds_and_predicting_unfitted():
    from rgbd_rbf.evaluation import FoldConformalClassifier

    X, y = np.zeros((4, 1)), ["a", "a", "b", "b"]
    cp = FoldConformalClassifier(KNeighborsClassifier(1))
    with pytest.raises(
        InputError, match="at least one fold with rows to fit and to validate; got no fold"
    ):
        cp.fit(X, y, [])
    with pytest.raises(InputError, match="got 1 folds"):
        cp.fit(X, y, [(np.arange(4), np.arange(0))])
    with pytest.raises(InputError, match="not fitted yet"):
        cp.predict_set(X)


def test_nearest_sample_distance_in_training_standard_deviations():
    from rgbd_rbf.evaluation import nearest_sample_distance

    X_train = np.array([[0.0, 0.0], [2.0, 20.0]])  # std 1 and 10
    d = nearest_sample_distance(X_train, np.array([[2.0, 30.0], [0.0, 0.0]]))
    assert d.tolist() == pytest.approx([1.0, 0.0])
    with pytest.raises(InputError, match="same columns; got 2 and 3"):
        nearest_sample_distance(X_train, np.zeros((1, 3)))
    with pytest.raises(InputError, match=r"non-empty \(n, d\) array"):
        nearest_sample_distance(np.zeros((0, 2)), np.zeros((1, 2)))
