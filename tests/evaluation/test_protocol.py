"""The shift protocol's shared pieces on small synthetic tables (right answers known)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from rgbd_rbf.datasets.rotations import Fold, Rotation
from rgbd_rbf.evaluation import (
    PooledRejection,
    choose_candidate,
    fit_like_train,
    protocol_markdown,
    relative_folds,
    set_errors,
    set_figures,
    shortfall,
    summarize_rotations,
    thin_curve,
    validation_figures,
)


def _table() -> SimpleNamespace:
    """Two well-separated classes, two videos each (four calibration groups)."""
    rng = np.random.default_rng(0)
    X = np.r_[rng.normal(0.0, 0.1, (20, 2)), rng.normal(5.0, 0.1, (20, 2))]
    labels = np.repeat(["a", "b"], 20)
    objects = np.repeat(["a_1", "b_1"], 20)
    views = np.array([f"{1 + (i % 2)}_{i}" for i in range(40)])
    return SimpleNamespace(X=X, labels=labels, objects=objects, views=views)


def test_set_errors_counts_each_kind_of_mistake_apart() -> None:
    classes = np.array(["a", "b"])
    sets = np.array([[True, False], [False, False], [False, True], [True, True], [False, True]])
    y = np.array(["a", "a", "a", "b", "z"])
    errors = set_errors(sets, classes, y)
    assert errors == {"known_emptied": 0.25, "known_wrong": 0.25, "unknown_accepted": 1.0}


def test_set_errors_none_without_objects_of_a_kind() -> None:
    errors = set_errors(np.array([[True]]), np.array(["a"]), np.array(["a"]))
    assert errors["unknown_accepted"] is None and errors["known_wrong"] == 0.0


def test_set_figures_ignore_unknown_objects_in_coverage() -> None:
    sets = np.array([[True, False], [False, True], [True, False]])
    f = set_figures(
        sets, np.array(["a", "b"]), np.array(["a", "a", "z"]), np.array(["a", "b", "a"])
    )
    assert (f["n"], f["coverage"], f["top1"], f["n_unknown"]) == (2, 0.5, 0.5, 1)
    assert f["per_class"]["a"]["coverage"] == 0.5 and f["worst_class"] == ["a", 0.5]
    assert f["known_wrong"] == 0.5 and f["unknown_accepted"] == 1.0


def test_relative_folds_index_into_the_training_side() -> None:
    rotation = Rotation("r", np.array([2, 4, 6, 8]), np.array([1]),
                        (Fold("f", np.array([2, 8]), np.array([4, 6])),), None, 0, "")  # fmt: skip
    ((fit, val),) = relative_folds(rotation)
    assert fit.tolist() == [0, 3] and val.tolist() == [1, 2]


def test_fit_like_train_uses_the_rows_given() -> None:
    t = _table()
    model = fit_like_train({}, t, np.arange(20))
    assert model.classes_.tolist() == ["a"]


def test_validation_figures_read_only_the_inner_folds() -> None:
    t = _table()
    video1 = np.flatnonzero(np.char.startswith(t.views.astype(str), "1_"))
    video2 = np.flatnonzero(np.char.startswith(t.views.astype(str), "2_"))
    # a test side of NaN rows: any use of it would fail or change the figures
    t.X = np.r_[t.X, np.full((1, 2), np.nan)]
    t.labels, t.objects, t.views = (np.r_[c, c[:1]] for c in (t.labels, t.objects, t.views))
    rotation = Rotation("r", np.arange(40), np.array([40]),
                        (Fold("f", video1, video2),), None, 0, "")  # fmt: skip
    val = validation_figures({"sigma_coef": 4.0}, t, rotation)
    assert val["n"] == len(video2) and val["coverage"] == 1.0


def test_shortfall_is_zero_when_every_target_holds() -> None:
    ok = {"coverage": 0.99, "worst_class": ["a", 0.9], "mean_labels": 1.0}
    assert shortfall(ok) == 0.0
    bad = {"coverage": 0.90, "worst_class": ["a", 0.5], "mean_labels": 1.25}
    assert shortfall(bad) == pytest.approx(0.07 + 0.35 + 0.20)


def _val(coverage: float, single: float) -> dict:
    return {"coverage": coverage, "worst_class": ["a", coverage], "mean_labels": 1.0,
            "singleton_correct": single}  # fmt: skip


def test_choose_candidate_the_worst_rotation_decides() -> None:
    vals = {"steady": [_val(0.95, 0.9), _val(0.95, 0.9)],
            "brittle": [_val(1.0, 0.9), _val(0.80, 0.9)]}  # fmt: skip
    assert choose_candidate(["brittle", "steady"], vals) == "steady"


def test_choose_candidate_ties_go_to_singletons_then_the_order() -> None:
    vals = {"first": [_val(0.99, 0.8)], "second": [_val(0.99, 0.9)], "third": [_val(0.99, 0.9)]}
    assert choose_candidate(["first", "second", "third"], vals) == "second"


def test_summarize_rotations_names_worst_rotation_and_class() -> None:
    def f(cov_a: float, cov_b: float, wrong: float) -> dict:
        return {"coverage": (cov_a + cov_b) / 2, "known_wrong": wrong,
                "per_class": {"a": {"coverage": cov_a}, "b": {"coverage": cov_b}}}  # fmt: skip

    s = summarize_rotations({"r1": {"m": f(1.0, 0.9, 0.01)}, "r2": {"m": f(0.8, 1.0, 0.03)}})
    assert s["m"]["worst_rotation"] == ["r2", 0.9]
    assert s["m"]["worst_class"] == ["a", "r2", 0.8]
    assert s["m"]["max_known_wrong"] == 0.03
    assert s["m"]["mean"]["coverage"] == pytest.approx(0.925)


def test_pooled_rejection_concatenates_hidden_classes() -> None:
    pooled = PooledRejection()
    pooled.add(np.array([0.9]), np.array([False]), np.array([True]), np.array([False]))
    pooled.add(np.array([0.1]), np.array([True]), np.array([False]), np.array([False]))
    assert pooled.curve().auroc == 1.0


def test_thin_curve_keeps_the_ends() -> None:
    assert thin_curve(np.linspace(0, 1, 1000), 5)[::4] == [0.0, 1.0]
    assert len(thin_curve(np.arange(3.0))) == 3


def test_protocol_markdown_renders_every_section() -> None:
    labels = np.array(["a", "b", "b", "z"])
    sets = np.array([[True, False], [False, True], [True, False], [False, False]])
    fig = set_figures(sets, np.array(["a", "b"]), labels, np.array(["a", "b", "a", "a"]))
    curve = {"unknown_empty": 0.5, "known_coverage": 0.9, "auroc": 0.7,
             "best_at_known_0.95": None,
             "curve": {"known_coverage": [], "unknown_rejected": []}}  # fmt: skip
    methods = {"rbf p": fig, "rbf paper": fig, "1-NN top-1 (log)": fig,
               "SVM conformal @ equal labels": fig}  # fmt: skip
    other = {"stacked boxes (box)": {"n": 1, "coverage": 1.0, "mean_labels": 1.0},
             "occluded (no class given)": {"n": 1, "empty": 0.0, "mean_labels": 1.0},
             "unknown categories": {"n": 1, "objects": ["milk"], "empty": 1.0}}  # fmt: skip
    cascade = {"n": 3, "cascade_top1": 1.0, "exact_top1": 0.5,
               "cascade_per_class": {"a": 1.0}, "exact_per_class": {"a": 0.5},
               "seconds": {"sets": 1e-3, "cascade": 2e-3, "exact_stage": 1e-3}}  # fmt: skip
    loco = {"rbf p": curve, "rbf paper": curve, "nearest-sample distance": curve,
            "per_class_unknown_empty": {"a": {"rbf p": 0.5}},
            "default_threshold": {"unknown_empty": 0.9, "hit": 0.95, "wrong": 0.01}}  # fmt: skip
    loio = [{"object": "cap_1", "n": 4, "coverage": 0.5, "wrong_singletons": 0.25,
             "empty": 0.25, "mean_labels": 0.75}]  # fmt: skip
    rotation = {"n_train": 3, "n_test": 4, "methods": methods, "cascade": cascade,
                "loco": loco, "loio": loio, "other": other}  # fmt: skip
    result = {
        "preset": "p",
        "command": "x",
        "seconds": 1.0,
        "commit": "abc",
        "rotations": {"r1": rotation},
        "summary": summarize_rotations({"r1": methods}),
    }
    text = protocol_markdown(result)
    assert "# Shift protocol — preset `p`" in text and "commit `abc`" in text
    for section in ("Per rotation", "Coverage per class", "The cascade", "Leave-one-class-out",
                    "Leave-one-instance-out", "Objects from other captures"):  # fmt: skip
        assert f"## {section}" in text
    assert "| r1 | cap_1 | rbf | 4 | 50.0 | 25.0 | 25.0 | 0.75 |" in text
    assert "90.0 / 95.0 / 1.0" in text  # the default threshold's three figures
