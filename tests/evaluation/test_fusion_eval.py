import doctest

import numpy as np
import pytest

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
        "n", "correct", "multi_labelled", "false_negatives", "empty", "singleton_correct",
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
