"""Pseudo-instances hidden from a training side: clusters, holdouts and the loss term."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from rgbd_rbf.datasets.rotations import Rotation
from rgbd_rbf.evaluation import (
    instance_holdout_figures,
    mosd_rows,
    pseudo_instances,
    with_instance_term,
)


def _views(rng, side, n, offset=0.0):
    sides = np.tile(side, (n, 1)) * rng.uniform(0.97, 1.03, (n, 3))
    return np.c_[sides, rng.uniform(0.4, 0.6, (n, 9)) + offset]


@pytest.fixture
def table():
    """Three boxes of different sizes (mOSD views) and a ball (UW views)."""
    rng = np.random.default_rng(1)
    X = np.r_[
        _views(rng, [0.30, 0.20, 0.10], 8),
        _views(rng, [0.20, 0.12, 0.06], 8),
        _views(rng, [0.12, 0.08, 0.04], 8),
        _views(rng, [0.10, 0.10, 0.10], 10, offset=2.0),
    ]
    labels = np.array(["box"] * 24 + ["ball"] * 10)
    views = np.array([f"learn{i}" for i in range(24)] + [f"1_{i}" for i in range(10)])
    return SimpleNamespace(X=X, labels=labels, objects=np.array([f"o{i}" for i in range(34)]),
                           views=views)  # fmt: skip


def _rotation(rows):
    return Rotation("r", np.asarray(rows), np.zeros(0, np.int64), (), None, 0, "learn>test")


def test_mosd_rows_are_the_frame_named_views(table):
    assert mosd_rows(table, np.arange(34)).tolist() == list(range(24))


def test_pseudo_instances_are_the_three_sizes(table):
    ids = pseudo_instances(table.X[:24])
    assert [len(set(ids[i : i + 8])) for i in (0, 8, 16)] == [1, 1, 1]
    assert len(set(ids)) == 3


def test_too_few_views_are_one_cluster():
    assert pseudo_instances(np.full((5, 12), 0.1)).tolist() == [0] * 5


def test_every_mosd_view_is_hidden_once(table):
    out = instance_holdout_figures([{}], table, _rotation(np.arange(34)), transform="none")
    assert out["n"] == 24
    assert sorted(n for _, n in out["holdouts"]) == [8, 8, 8]
    assert {label for label, _ in out["holdouts"]} == {"box"}


def test_a_hidden_box_is_still_a_box_to_the_baselines(table):
    out = instance_holdout_figures([{}], table, _rotation(np.arange(34)), transform="none")
    assert out["baseline_top1"] == 1.0
    figures = out["candidates"][0]
    assert 0.0 <= figures["coverage"] <= 1.0
    assert figures["wrong_singletons"] + figures["coverage"] <= 1.0


def test_only_the_training_side_is_read(table):
    """Rows off the training side (the test side) take no part."""
    rotation = _rotation(np.r_[0:16, 24:34])
    out = instance_holdout_figures([{}], table, rotation, transform="none")
    assert out["n"] == 16


def test_a_side_without_mosd_rows_adds_nothing(table):
    out = instance_holdout_figures([{}], table, _rotation(np.arange(24, 34)), transform="none")
    assert out["n"] == 0
    row = with_instance_term({"loss_C": [0.2]}, [{**out["candidates"][0], "baseline_top1": None}])
    assert row["loss_D"] == [0.2]


def test_the_term_counts_both_shortfalls():
    row = with_instance_term(
        {"loss_C": [0.0]}, [{"coverage": 0.5, "wrong_singletons": 0.3, "baseline_top1": 0.9}]
    )
    assert row["instance_term"] == [pytest.approx(0.39 + 0.2)]
    assert row["score_D"] == pytest.approx(0.59)
