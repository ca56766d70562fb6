"""Pseudo-instances and the calibration groups that keep a scene's physical object together."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.datasets import calibration_groups, instance_calibration_groups, pseudo_instances
from rgbd_rbf.errors import InputError


def _boxes(rng, sides, n):
    return np.r_[[np.asarray(s) * rng.uniform(0.97, 1.03, (n, 3)) for s in sides]].reshape(-1, 3)


@pytest.fixture
def rows():
    """Three boxes of three sizes in 18 mOSD frames, and an apple on two turntable videos."""
    rng = np.random.default_rng(3)
    boxes = _boxes(rng, [[0.30, 0.20, 0.10], [0.20, 0.12, 0.06], [0.12, 0.08, 0.04]], 6)
    order = rng.permutation(18)  # the frames show the boxes in no order of size
    X = np.r_[boxes[order], np.full((4, 3), 0.08)]
    views = [f"learn{i}" for i in range(18)] + ["1_1", "1_2", "2_1", "2_2"]
    objects = [f"box#{i % 4}" for i in range(18)] + ["apple_1"] * 4
    labels = ["box"] * 18 + ["apple"] * 4
    truth = np.r_[np.repeat(np.arange(3), 6)[order], [-1] * 4]
    return objects, views, labels, X, truth


def test_pseudo_instances_follow_the_box_sides(rows):
    _objects, _views, _labels, X, truth = rows
    ids = pseudo_instances(X[:18])
    assert len(set(zip(ids, truth[:18], strict=True))) == 3  # one cluster per physical box


def test_scene_views_are_grouped_by_physical_box(rows):
    objects, views, labels, X, truth = rows
    groups = instance_calibration_groups(objects, views, labels, X)
    assert len(set(groups[:18])) == 3
    for box in range(3):
        assert len(set(groups[:18][truth[:18] == box])) == 1
    assert all(g.startswith("box:instance") for g in groups[:18])


def test_turntable_rows_keep_their_groups(rows):
    objects, views, labels, X, _truth = rows
    groups = instance_calibration_groups(objects, views, labels, X)
    assert groups[18:].tolist() == calibration_groups(objects, views)[18:].tolist()


def test_each_class_is_clustered_apart(rows):
    objects, views, _labels, X, _truth = rows
    labels = ["box"] * 9 + ["cylinder"] * 9 + ["apple"] * 4
    groups = instance_calibration_groups(objects, views, labels, X)
    assert not set(groups[:9]) & set(groups[9:18])


def test_lengths_must_agree(rows):
    objects, views, labels, X, _truth = rows
    with pytest.raises(InputError, match="same length"):
        instance_calibration_groups(objects, views, labels[:-1], X)
