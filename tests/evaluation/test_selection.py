"""The robust preset's selection rule: loss, tie rule, unknown objects accepted."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rgbd_rbf.datasets.rotations import Fold, Rotation
from rgbd_rbf.evaluation import (
    SELECTION_TARGETS,
    earliest_best,
    report_figures,
    selection_loss,
    unknown_accepted,
)


def _figures(**changes):
    val = {"coverage": 0.98, "worst_class": ["box", 0.95], "mean_labels": 1.0,
           "known_wrong": 0.01}  # fmt: skip
    return {**val, **changes}


def test_the_loss_is_zero_when_every_target_is_met_and_adds_each_shortfall():
    assert selection_loss(_figures()) == 0.0
    assert selection_loss(_figures(coverage=0.96)) == np.float64(0.97 - 0.96)
    both = selection_loss(_figures(mean_labels=1.10, known_wrong=0.05))
    assert np.isclose(both, 0.05 + 0.03)
    assert selection_loss(_figures(worst_class=None)) == SELECTION_TARGETS["worst_class"]


def test_ties_go_to_the_candidate_listed_first():
    assert earliest_best([0.5, 0.2, 0.204]) == 1
    assert earliest_best([0.204, 0.2]) == 0
    assert earliest_best([0.3, 0.2], tie=0.0) == 1


def test_report_figures_keep_coverage_per_class_only():
    val = {**_figures(), "n": 3, "singleton_correct": 1.0, "empty": 0.0, "known_emptied": 0.0,
           "per_class": {"box": {"coverage": 0.95, "n": 3}}, "extra": 1}  # fmt: skip
    kept = report_figures(val)
    assert kept["per_class"] == {"box": 0.95} and "extra" not in kept


def test_a_hidden_class_near_a_known_one_is_accepted():
    # "c" sits on top of "a": left out, its objects fall inside a's networks
    X = np.array([[0.0], [0.1], [0.2], [9.0], [9.1], [9.2], [0.05], [0.15], [0.1]])
    table = SimpleNamespace(
        X=X, labels=np.array(["a"] * 3 + ["b"] * 3 + ["c"] * 3),
        objects=np.array(["a_1"] * 3 + ["b_1"] * 3 + ["c_1"] * 3),
        views=np.array(["1_1", "1_2", "1_3"] * 3),
    )  # fmt: skip
    fold = Fold("fold0", np.array([0, 1, 3, 4, 6, 7]), np.array([2, 5, 8]))
    rotation = Rotation("r", np.arange(9), np.array([], np.int64), (fold,), None, 0, "")
    rate = unknown_accepted({}, table, rotation)
    assert 0.0 < rate <= 1.0
