"""`rgbd_rbf.train`: the job of ``rgbd-rbf train`` as one library call."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, TrainedModel, train
from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import (
    DEFAULT_SETTINGS,
    calibration_groups,
    compute_features,
    load_sample_manifest,
    sample_path,
)
from rgbd_rbf.errors import InputError, TooFewSamplesError
from rgbd_rbf.models import fit_table

pytestmark = pytest.mark.real

MANIFEST = sample_path() / "manifest.csv"


@pytest.fixture(scope="module")
def table():
    return compute_features(load_sample_manifest(), cache=False, progress=False)


def test_train_fits_the_robust_preset_as_the_cli_did(table):
    model = train(MANIFEST, cache=False)
    assert model.settings == DEFAULT_SETTINGS
    assert model.metadata == {"preset": "robust", "manifest": str(MANIFEST)}
    assert model.run.summary() == f"{len(table.select('train'))} objects, preset robust"
    # the fit written out once: the preset and train's calibration groups
    part = table.select("train")
    groups = calibration_groups(part.objects, part.views)
    by_hand = RBFSetClassifier(**PRESETS["robust"]).fit(part.X, part.y, groups=groups)
    X = table.select("test").X
    assert np.array_equal(model.decision_function(X), by_hand.decision_function(X))
    assert np.array_equal(fit_table(part).decision_function(X), by_hand.decision_function(X))


def test_adding_classes_keeps_the_others_and_the_settings(tmp_path, table):
    part = table.select("train")
    without = part.take(np.flatnonzero(part.y != "apple"))
    base = TrainedModel(fit_table(without, preset="paper"), DEFAULT_SETTINGS, {"preset": "paper"})
    apples = tmp_path / "apples.csv"
    rows = [line for line in MANIFEST.read_text().splitlines()[1:] if ",apple," in line]
    apples.write_text(
        "path,label,object,view,split,region,color,intrinsics\n"
        + "\n".join(f"{sample_path() / r.split(',', 1)[0]},{r.split(',', 1)[1]}" for r in rows)
    )
    grown = train(apples, add=base, preset=None, cache=False)
    assert "apple" in grown.classes_ and grown.settings == DEFAULT_SETTINGS
    assert grown.run.summary().endswith("kept unchanged") and grown.run.preset is None
    assert grown.metadata == {"preset": "paper", "manifest": str(apples)}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"preset": "robust"}, "trained with the paper preset and --add keeps its parameters"),
        ({"preset": None, "coverage": 0.9}, "--add keeps the model's parameters"),
        ({"preset": None, "sigma_coef": 1.0}, "--add keeps the model's parameters"),
    ],
)
def test_add_refuses_what_it_cannot_apply(kwargs, match, table):
    part = table.select("train")
    base = TrainedModel(fit_table(part, preset="paper"), DEFAULT_SETTINGS, {"preset": "paper"})
    with pytest.raises(InputError, match=match):
        train(MANIFEST, add=base, cache=False, **kwargs)


def test_errors_name_what_is_wrong():
    with pytest.raises(InputError, match=r"manifest\.csv: no object in split 'nope'"):
        train(MANIFEST, split="nope", cache=False)
    with pytest.raises(InputError, match="one of 'paper', 'robust', 'robust-surface'; got 'fast'"):
        train(MANIFEST, preset="fast", cache=False)
    with pytest.raises(InputError, match="--coverage none needs --preset paper"):
        train(MANIFEST, coverage="none", cache=False)


def _manifest_of(path, counts):
    """A manifest of the sample's first ``counts[label]`` training rows of each label."""
    rows = [line for line in MANIFEST.read_text().splitlines()[1:] if ",train," in line]
    chosen = [r for label, n in counts.items() for r in [r for r in rows if f",{label}," in r][:n]]
    path.write_text(
        "path,label,object,view,split,region,color,intrinsics\n"
        + "\n".join(f"{sample_path() / r.split(',', 1)[0]},{r.split(',', 1)[1]}" for r in chosen)
    )
    return path


def test_a_class_too_small_is_explained_in_this_calls_terms(tmp_path):
    few = _manifest_of(tmp_path / "few.csv", {"apple": 1, "ball": 3})
    with pytest.raises(TooFewSamplesError, match=r"few\.csv: .*class 'apple' has 1: .*"
                       r"preset='paper'") as caught:  # fmt: skip
        train(few, cache=False)
    error = caught.value
    assert (error.label, error.count, error.need) == ("apple", 1, "calibration")
    assert "coverage=None" not in str(error)  # train's coverage=None keeps the preset's
    assert "apple" in train(few, preset="paper", cache=False).classes_  # the advice holds
    alone = _manifest_of(tmp_path / "alone.csv", {"ball": 1})
    with pytest.raises(TooFewSamplesError, match=r"alone\.csv: class 'ball' has one distinct"):
        train(alone, preset="paper", cache=False)


def test_a_class_too_small_for_the_model_added_to_names_the_manifest(tmp_path, table):
    part = table.select("train")
    others = part.take(np.flatnonzero(~np.isin(part.y, ["apple", "ball"])))
    base = TrainedModel(fit_table(others), DEFAULT_SETTINGS, {"preset": "robust"})
    few = _manifest_of(tmp_path / "few.csv", {"ball": 1, "apple": 3})
    with pytest.raises(TooFewSamplesError, match=r"few\.csv: .*class 'ball' has 1"):
        train(few, add=base, cache=False)


def test_per_class_calibration_on_one_elevation_warns(table):
    import warnings

    part = table.select("train")
    video = np.array([v.split("_")[0] for v in part.views])
    assert {"1", "4"} <= set(video)  # the sample trains on two elevations
    one = part.take(np.flatnonzero(~np.isin(video, ["4"])))
    with pytest.warns(UserWarning, match="calibration='class' on turntable objects seen from"):
        fit_table(one, calibration="class")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        fit_table(part, calibration="class")  # two elevations: a class's threshold sees both
        fit_table(one)  # the preset's one global threshold


def test_instance_grouping_changes_only_the_calibration_groups(table):
    part = table.select("train")
    views = fit_table(part, grouping="views")
    instances = fit_table(part, grouping="instances")
    # the sample has no scene frames: every row keeps its group, and the model is the same
    X = part.X[:20]
    assert np.array_equal(views.decision_function(X), instances.decision_function(X))


def test_an_unknown_grouping_is_refused(table):
    with pytest.raises(InputError, match="grouping must be one of"):
        fit_table(table.select("train"), grouping="frames")


def test_instance_grouping_reaches_the_fit(monkeypatch):
    from types import SimpleNamespace

    seen = {}

    def fit(self, X, y, groups=None):
        seen["groups"] = groups
        return self

    monkeypatch.setattr(RBFSetClassifier, "fit", fit)
    rng = np.random.default_rng(0)
    X = np.c_[np.r_[np.full((6, 3), 0.3), np.full((6, 3), 0.1)] * rng.uniform(0.98, 1.02, (12, 3)),
              rng.uniform(size=(12, 9))]  # fmt: skip
    part = SimpleNamespace(X=X, y=np.array(["box"] * 12),
                           objects=np.array([f"box#{i}" for i in range(12)]),
                           views=np.array([f"learn{i}" for i in range(12)]))  # fmt: skip
    fit_table(part)  # train's grouping: each frame alone
    assert len(set(seen["groups"])) == 12
    fit_table(part, grouping="instances")
    assert len(set(seen["groups"])) == 3
    assert not set(seen["groups"][:6]) & set(seen["groups"][6:])  # the two boxes never share


def test_the_surface_preset_trains_on_the_cues_and_its_file_says_so(tmp_path, table):
    from rgbd_rbf.datasets import FeatureSettings
    from rgbd_rbf.models import read_model_metadata

    model = train(MANIFEST, preset="robust-surface", cache=False)
    assert model.settings == FeatureSettings(surface=True)
    assert model.signature_options == {"units": "si", "colour": "cartesian", "surface": True}
    wide = compute_features(load_sample_manifest(), settings=model.settings, cache=False,
                            progress=False)  # fmt: skip
    part = wide.select("train")
    groups = calibration_groups(part.objects, part.views)
    by_hand = RBFSetClassifier(**PRESETS["robust-surface"]).fit(part.X, part.y, groups=groups)
    X = wide.select("test").X
    assert X.shape[1] == 17
    assert np.array_equal(model.decision_function(X), by_hand.decision_function(X))
    path = model.save(tmp_path / "surface.npz")
    assert read_model_metadata(path)["features"]["surface"] is True
    back = TrainedModel.load(path)
    assert back.settings.surface and np.array_equal(back.decision_function(X),
                                                    model.decision_function(X))  # fmt: skip
    plain = train(MANIFEST, cache=False).save(tmp_path / "plain.npz")
    assert "surface" not in read_model_metadata(plain)["features"]  # readable as before


def test_a_preset_without_the_surface_group_refuses_signatures_with_it():
    from rgbd_rbf.datasets import FeatureSettings

    with pytest.raises(InputError, match="robust preset has no surface group"):
        train(MANIFEST, settings=FeatureSettings(surface=True), cache=False)
