import doctest

import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.datasets.cache import compute_features
from rgbd_rbf.datasets.layouts import write_manifest_for_layout
from rgbd_rbf.datasets.manifest import load_manifest
from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import fusion as fusion_eval
from rgbd_rbf.evaluation.fusion import (
    FUSION_COLUMNS,
    draw_view_groups,
    evaluate_fused,
    fuse_view_groups,
    fusion_curve,
    fusion_table,
)
from rgbd_rbf.evaluation.rejection import add_class_check

CLASSES = np.array(["a", "b", "c"])


def test_docstring_examples_run():
    assert doctest.testmod(fusion_eval).failed == 0


def test_groups_are_non_overlapping_single_object_and_seeded():
    ids = np.repeat(["x", "y", "z"], [7, 4, 2])
    groups, skipped = draw_view_groups(ids, 3, random_state=1)
    assert groups.shape == (3, 3)  # 7 // 3 + 4 // 3 + 2 // 3
    assert skipped == 1
    assert len(np.unique(groups)) == groups.size
    assert all(len(set(ids[row])) == 1 for row in groups)
    again, _ = draw_view_groups(ids, 3, random_state=1)
    np.testing.assert_array_equal(groups, again)
    other, _ = draw_view_groups(ids, 3, random_state=2)
    assert not np.array_equal(groups, other)


def test_k_one_uses_every_view_once():
    groups, skipped = draw_view_groups(["p", "q", "p"], 1)
    assert skipped == 0
    np.testing.assert_array_equal(np.sort(groups[:, 0]), [0, 1, 2])


def _views():
    """Object 'o1' (class a): each view holds 'a' plus one random extra label; 'o2' (b): exact."""
    rng = np.random.default_rng(0)
    n = 30
    sets = np.zeros((2 * n, 3), dtype=bool)
    sets[:n, 0] = True
    sets[np.arange(n), rng.integers(1, 3, n)] = True
    sets[n:, 1] = True
    scores = np.where(sets, 0.8, 0.2)
    y = np.repeat(["a", "b"], n)
    objects = np.repeat(["o1", "o2"], n)
    return sets, scores, y, objects


def test_fusion_curve_intersection_shrinks_sets_to_the_true_label():
    sets, scores, y, objects = _views()
    rows = fusion_curve(sets, scores, y, objects, CLASSES, ks=(1, 5), rules=("intersection",))
    one, five = rows
    assert one["mean_labels"] == pytest.approx(1.5)
    assert one["singleton_correct_rate"] == pytest.approx(0.5)
    assert five["coverage"] == 1.0
    assert five["n_groups"] == 12
    # Five random extras drawn from {b, c} are all the same with probability 2 / 32 per group.
    assert five["singleton_correct_rate"] > 0.8
    assert set(rows[0]) == set(FUSION_COLUMNS)


def test_mean_rule_tolerates_one_bad_view_where_intersection_does_not():
    scores = np.array([[0.9, 0.1], [0.9, 0.1], [0.3, 0.6]])  # the third view misses "a"
    sets = scores >= 0.5
    groups = np.array([[0, 1, 2]])
    inter = fuse_view_groups(groups, sets=sets, rule="intersection", fallback="empty")
    mean = fuse_view_groups(groups, scores=scores, rule="mean")
    np.testing.assert_array_equal(inter, [[False, False]])
    np.testing.assert_array_equal(mean, [[True, False]])


class _TableModel:
    """A fitted-model stand-in that looks its answers up by row."""

    classes_ = CLASSES

    def __init__(self, scores):
        self.scores = scores

    def decision_function(self, X):
        return self.scores[X[:, 0].astype(int)]

    def predict_set(self, X):
        return self.decision_function(X) >= 0.5


def test_evaluate_fused_has_the_evaluate_json_structure():
    _sets, scores, y, objects = _views()
    y = y.copy()
    y[-6:] = "unseen"
    objects = objects.copy()
    objects[-6:] = "o3"
    X = np.arange(len(y))[:, None].astype(float)
    report = evaluate_fused(_TableModel(scores), X, y, objects, 3)
    assert set(report) == {"overall", "per_class", "unknown", "parameters"}
    assert report["overall"]["n"] == 10 + 8
    assert report["unknown"]["n"] == 2
    assert set(report["per_class"]) == {"a", "b"}
    assert set(report["overall"]) >= {
        "n", "correct", "multi_labelled", "false_negatives", "empty", "wrong", "singleton_correct",
        "coverage", "mean_labels",
    }  # fmt: skip
    assert report["parameters"]["fuse_views"] == 3
    assert report["parameters"]["n_groups"] == 20


def test_fusion_table_lists_every_row():
    sets, scores, y, objects = _views()
    rows = fusion_curve(sets, scores, y, objects, CLASSES, ks=(1, 40))
    table = fusion_table(rows)
    assert len(table.splitlines()) == 2 + len(rows)
    assert "–" in table  # k = 40 > 30 views: no group, rates shown as a dash


def test_errors():
    with pytest.raises(InputError, match="k \\(views fused per group\\) must be an integer >= 1"):
        draw_view_groups(["a"], 0)
    with pytest.raises(InputError, match="needs sets; got None"):
        fuse_view_groups(np.array([[0]]), scores=np.ones((1, 2)))
    with pytest.raises(InputError, match="needs scores; got None"):
        fuse_view_groups(np.array([[0]]), sets=np.ones((1, 2), dtype=bool), rule="mean")


# Real UW turntable views (a small subset of ../shared/data).


@pytest.fixture(scope="module")
def uw_table(shared_data, tmp_path_factory):
    out = tmp_path_factory.mktemp("uw") / "uw.csv"
    write_manifest_for_layout(shared_data, "uw-objects", out)
    manifest = load_manifest(out)
    # Every 8th view keeps the test fast; the split (by video) is the honest one.
    subset = type(manifest)(manifest.path, manifest.rows[::8], manifest.report)
    return compute_features(subset, cache=False, progress=False)


@pytest.mark.shared
@pytest.mark.real
def test_fusion_curve_and_evaluate_fused_on_real_views(uw_table):
    train, test = uw_table.select("train"), uw_table.select("test")
    model = RBFSetClassifier().fit(train.X, train.y)
    sets, scores = model.predict_set(test.X), model.decision_function(test.X)
    rows = fusion_curve(sets, scores, test.y, test.objects, model.classes_, ks=(1, 3))
    single = [r for r in rows if r["k"] == 1]
    assert {r["n_groups"] for r in single} == {len(test)}
    assert len({r["coverage"] for r in single}) == 1  # one view: every rule is the view itself
    report = evaluate_fused(model, test.X, test.y, test.objects, 3)
    assert report["overall"]["n"] == sum(len(test.objects[test.objects == o]) // 3
                                         for o in np.unique(test.objects))  # fmt: skip


@pytest.mark.shared
@pytest.mark.real
def test_adding_a_real_class_leaves_the_others_untouched(uw_table):
    train, test = uw_table.select("train"), uw_table.select("test")
    result = add_class_check(RBFSetClassifier(), train.X, train.y, test.X, test.y, "bowl")
    assert result["networks_identical"] is True
    assert result["sets_identical"] is True
