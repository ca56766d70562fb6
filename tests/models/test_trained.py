"""`TrainedModel`: a model with the signature settings it was trained on, saved and read back."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, TrainedModel, load_model, save_model, train
from rgbd_rbf.classify import SetPredictor
from rgbd_rbf.datasets import DEFAULT_SETTINGS, PAPER_SETTINGS, sample_path
from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.models import read_model_metadata

MANIFEST = sample_path() / "manifest.csv"


@pytest.fixture(scope="module")
def paper_model() -> TrainedModel:
    return train(MANIFEST, preset="paper", settings=PAPER_SETTINGS, cache=False)


def _toy() -> RBFSetClassifier:
    X = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.1, 5.0]])
    return RBFSetClassifier().fit(X, ["cup", "cup", "box", "box"])


def test_saving_and_loading_gives_the_same_model_and_settings(paper_model, tmp_path):
    path = paper_model.save(tmp_path / "m.npz")
    again = TrainedModel.load(path)
    assert again.settings == PAPER_SETTINGS and again.path == str(path)
    assert again.metadata == {"preset": "paper", "manifest": str(MANIFEST)}
    X = np.random.default_rng(0).normal(size=(30, 12)) * 50
    assert np.array_equal(again.decision_function(X), paper_model.decision_function(X))
    # the file's header holds the settings first, as `rgbd-rbf train` always wrote them
    assert list(read_model_metadata(path)) == ["features", "preset", "manifest"]
    assert read_model_metadata(path)["features"] == {
        "clean": False,
        "units": "paper",
        "colour": "degrees",
    }


def test_predict_only_reads_a_set_predictor_with_the_same_answers(paper_model, tmp_path):
    path = paper_model.save(tmp_path / "m.npz")
    fast = TrainedModel.load(path, predict_only=True)
    assert isinstance(fast.estimator, SetPredictor)
    X = np.random.default_rng(1).normal(size=(10, 12)) * 50
    assert np.array_equal(fast.predict_set(X), paper_model.predict_set(X))


def test_a_file_saved_without_settings_is_refused_in_one_line(tmp_path):
    path = save_model(_toy(), tmp_path / "bare.npz")
    with pytest.raises(ModelFileError, match=r"bare\.npz: the file records no signature settings"):
        TrainedModel.load(path)
    load_model(path)  # the bare estimator itself still reads (the library's own call)


def test_save_model_records_the_settings_it_is_given(tmp_path):
    path = save_model(_toy(), tmp_path / "m.npz", settings=PAPER_SETTINGS, metadata={"a": 1})
    assert read_model_metadata(path) == {"features": PAPER_SETTINGS.entry(), "a": 1}
    assert TrainedModel.load(path).settings == PAPER_SETTINGS
    with pytest.raises(InputError, match=r"settings must be a rgbd_rbf\.datasets\.FeatureSettings"):
        save_model(_toy(), tmp_path / "x.npz", settings={"units": "si"})


def test_another_signature_is_refused(tmp_path):
    path = save_model(_toy(), tmp_path / "m.npz", settings=DEFAULT_SETTINGS)
    with pytest.raises(InputError, match=r"m\.npz: the model was trained on signatures clean=True"):
        TrainedModel.load(path, settings=PAPER_SETTINGS)
    assert TrainedModel.load(path, settings=DEFAULT_SETTINGS).settings == DEFAULT_SETTINGS


def test_the_signature_is_computed_with_the_models_settings(paper_model):
    points = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0], [0.0, 0.1, 1.1]])
    colors = np.array([[200, 10, 10], [190, 20, 10], [210, 0, 5]], np.uint8)
    from rgbd_rbf.features import compute_signature

    expected = compute_signature(points, colors, units="paper", colour="degrees")
    assert np.array_equal(paper_model.signature(points, colors), expected)
    assert paper_model.signature_options == {"units": "paper", "colour": "degrees"}


def test_recognize_takes_the_units_from_the_model_and_refuses_others(paper_model):
    from rgbd_rbf.io import PointCloud
    from rgbd_rbf.recognition import recognize

    xyz = np.full((8, 8, 3), np.nan, np.float32)
    xyz[2:6, 2:6] = [0.0, 0.0, 1.0]
    xyz[2:6, 2:6, 0] += np.arange(4, dtype=np.float32) * 0.01
    frame = PointCloud(xyz=xyz, rgb=np.zeros((8, 8, 3), np.uint8))
    options = {"remove_plane": False, "min_size": 1, "mode": "depth-gap"}
    found = recognize(frame, paper_model, **options)
    bare = recognize(frame, paper_model.estimator, units="paper", colour="degrees", **options)
    assert [o.signature.tolist() for o in found] == [o.signature.tolist() for o in bare]
    with pytest.raises(InputError, match="units='si': the model was trained on signatures"):
        recognize(frame, paper_model, units="si", **options)
