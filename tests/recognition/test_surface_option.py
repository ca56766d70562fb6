"""Signatures with the surface cues in the recognizer: a model trained on them gets them."""

import numpy as np
import pytest

from rgbd_rbf import CameraIntrinsics, RBFSetClassifier, read_rgbd, recognize, train
from rgbd_rbf.datasets import sample_path
from rgbd_rbf.features import surface_cues
from rgbd_rbf.recognition.pipeline import FrameRecognizer

pytestmark = pytest.mark.real

DESK = sample_path() / "uw-scenes-v1" / "rgbd-dataset" / "desk" / "desk_1"


@pytest.fixture(scope="module")
def desk_frame():
    camera = CameraIntrinsics(570.3, 570.3, 319.0, 239.0, 640, 480)
    return read_rgbd(DESK / "desk_1_61_depth.png", DESK / "desk_1_61.png", intrinsics=camera)


@pytest.fixture(scope="module")
def surface_model():
    return train(sample_path() / "manifest.csv", preset="robust-surface", cache=False)


def test_the_classified_regions_carry_their_cues_and_sets(desk_frame, surface_model):
    objects = recognize(desk_frame, surface_model)
    classified = [o for o in objects if o.is_object]
    assert classified and len(classified) < len(objects)
    for obj in objects:
        assert obj.signature.shape == (17,)
        if obj.is_object:
            np.testing.assert_allclose(obj.signature[12:], surface_cues(obj.points), atol=1e-12)
        else:
            assert np.isnan(obj.signature[12:]).all()
    X = np.array([o.signature for o in classified])
    sets = surface_model.predict_set(X)
    names = surface_model.classes_
    assert [o.label_set for o in classified] == [tuple(names[row]) for row in sets]
    assert any(o.label_set for o in classified)


def test_a_bare_estimator_is_given_the_option(desk_frame, surface_model):
    from rgbd_rbf.errors import InputError

    with pytest.raises(InputError, match=r"reads 17 numbers per object.*pass surface=True"):
        FrameRecognizer(surface_model.estimator)
    given = FrameRecognizer(surface_model, background="keep", min_size=400)(desk_frame)
    bare = FrameRecognizer(surface_model.estimator, background="keep", min_size=400,
                           surface=True)(desk_frame)  # fmt: skip
    assert len(given) > 5 and all(o.signature.shape == (17,) for o in given)
    assert [o.label_set for o in bare] == [o.label_set for o in given]
    with pytest.raises(InputError, match="surface=False: the model was trained on"):
        FrameRecognizer(surface_model, surface=False)


def test_a_region_too_small_for_the_cues_is_not_classified():
    from rgbd_rbf.io import PointCloud

    rng = np.random.default_rng(0)
    model = RBFSetClassifier().fit(rng.normal(size=(20, 17)), ["a", "b"] * 10)
    xyz = np.full((8, 8, 3), np.nan, np.float32)
    xyz[1:4, 1:4] = [0.0, 0.0, 1.0]  # 9 points: too few for a 16-point neighbourhood
    objs = recognize(PointCloud(xyz=xyz, rgb=np.zeros((8, 8, 3), np.uint8)), model,
                     remove_plane=False, min_size=1, background="keep", surface=True)  # fmt: skip
    assert [o.background for o in objs] == ["small"] and objs[0].label_set == ()
