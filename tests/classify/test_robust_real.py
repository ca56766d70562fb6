"""The robust preset against the paper's classifier on real captures (the shipped sample).

The sample's train split holds UW turntable views from two camera elevations (videos 1 and
4) and its test split views from a third (video 2), as the full benchmark's honest split does.
The floors are the figures measured when this test was written (robust: 24 of 26 test objects
covered, 0 multi-labelled; paper: 15 of 26); a regression of the preset shows here.
"""

import numpy as np
import pytest

from rgbd_rbf.datasets import compute_features, load_sample_manifest
from rgbd_rbf.evaluation import set_metrics
from rgbd_rbf.models import fit_table

pytestmark = pytest.mark.real


@pytest.fixture(scope="module")
def sample():
    table = compute_features(load_sample_manifest(), cache=False, progress=False)
    return table.select("train"), table.select("test")


def test_robust_preset_covers_a_new_elevation(sample):
    train, test = sample
    robust = fit_table(train, preset="robust")  # as `rgbd-rbf train` fits it
    paper = fit_table(train, preset="paper")
    r = set_metrics(robust.predict_set(test.X), test.y, robust.classes_).overall
    p = set_metrics(paper.predict_set(test.X), test.y, paper.classes_).overall
    assert r.n == 26
    assert r.correct >= 24 and r.mean_labels <= 1.0
    assert p.correct <= 16 < r.correct  # the paper's sets miss a third of the new elevation
    # the four turntable classes are all covered at the new elevation
    uw = np.isin(test.y, ["apple", "ball", "banana", "bowl"])
    sets = robust.predict_set(test.X[uw])
    assert sets[np.arange(uw.sum()), np.searchsorted(robust.classes_, test.y[uw])].all()


def test_robust_predict_set_matches_decision_function_on_real_views(sample):
    train, test = sample
    robust = fit_table(train, preset="robust")
    assert np.array_equal(robust.predict_set(test.X), robust.decision_function(test.X) >= 0.5)
