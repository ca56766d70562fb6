"""The live node's recognition step without ROS: its messages are those of watch --record."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.io import read_frame, resolve_intrinsics
from rgbd_rbf.recognition.tracking import FrameHeader, Tracker, watch
from rgbd_rbf.ros._recognition import LiveRecognition, RecognitionSettings, load_model
from rgbd_rbf.ros.messages import frame_messages

DESK = "uw-scenes-v1/rgbd-dataset/desk/desk_1/desk_1_{}{}.png"


def _frame(n: int):
    from rgbd_rbf.datasets import sample_path

    root = sample_path()
    depth, color = root / DESK.format(n, "_depth"), root / DESK.format(n, "")
    return read_frame(depth, color, resolve_intrinsics("uw"))


def test_a_step_gives_the_messages_watch_records(sample_model_path):
    live = LiveRecognition(RecognitionSettings(str(sample_model_path)))
    frames = [_frame(25), _frame(29)]
    headers = [FrameHeader(10**18 + k, "camera") for k in range(2)]
    node_msgs = [live.step(f, h)[1:] for f, h in zip(frames, headers, strict=True)]
    model, signature = load_model(str(sample_model_path))
    tracker = Tracker(model.classes_)
    items = [(f"t{k}", f, h) for k, (f, h) in enumerate(zip(frames, headers, strict=True))]
    watched = watch(items, model, tracker, reuse_plane=False, **signature)
    store = live_store()
    for (det, markers), w in zip(node_msgs, watched, strict=True):
        _, det_w, markers_w = frame_messages(w)
        assert det.header.stamp == det_w.header.stamp
        assert (
            store.serialize_cdr(det, det.__msgtype__).tobytes()
            == store.serialize_cdr(det_w, det_w.__msgtype__).tobytes()
        )
        assert len(markers.markers) == len(markers_w.markers)


def live_store():
    from rgbd_rbf.ros.typestore import detection_typestore

    return detection_typestore()


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"mode": "planes"}, "parameter 'mode' must be one of"),
        ({"min_size": -1}, "parameter 'min_size' must be ≥ 0"),
        ({"gate": 0.0}, "parameter 'gate' must be > 0"),
        ({"max_missed": -2}, "parameter 'max_missed'"),
        ({"fusion_rule": "vote"}, "parameter 'fusion_rule' must be one of"),
        ({"background": "hide"}, "parameter 'background' must be one of"),
    ],
)
def test_settings_out_of_range_name_the_parameter(change, match, sample_model_path):
    with pytest.raises(InputError, match=match):
        LiveRecognition(RecognitionSettings(str(sample_model_path), **change))


def test_damaged_model_file_is_one_error(tmp_path):
    bad = tmp_path / "m.npz"
    bad.write_bytes(b"not a model")
    with pytest.raises(ModelFileError, match=str(bad)):
        load_model(str(bad))


def test_min_size_reaches_the_segmentation(sample_model_path):
    # every region classified: the count is the segmentation's, not the background score's
    small = LiveRecognition(
        RecognitionSettings(str(sample_model_path), min_size=50, background="keep")
    )
    large = LiveRecognition(
        RecognitionSettings(str(sample_model_path), min_size=2000, background="keep")
    )
    frame = _frame(25)
    n_small = len(small.step(frame, FrameHeader(1, "camera"))[0].objects)
    n_large = len(large.step(frame, FrameHeader(1, "camera"))[0].objects)
    assert n_large < n_small and np.isfinite(n_large)


def test_background_reaches_the_recognizer(sample_model_path):
    """``keep`` follows every region; the default marks some of the desk's as background."""
    keep = LiveRecognition(RecognitionSettings(str(sample_model_path), background="keep"))
    mark = LiveRecognition(RecognitionSettings(str(sample_model_path)))
    frame = _frame(25)
    kept = keep.step(frame, FrameHeader(1, "camera"))[0]
    marked = mark.step(frame, FrameHeader(1, "camera"))[0]
    assert all(o.is_object for o in kept.objects)
    assert len(marked.track_ids) < len(kept.track_ids)


def test_a_model_of_the_surface_cues_brings_the_option(tmp_path):
    from rgbd_rbf import train
    from rgbd_rbf.datasets import sample_path

    path = train(sample_path() / "manifest.csv", preset="robust-surface", cache=False).save(
        tmp_path / "surface.npz"
    )
    _, signature = load_model(str(path))
    assert signature == {"units": "si", "colour": "cartesian", "surface": True}
    live = LiveRecognition(RecognitionSettings(str(path)))
    objects = live.step(_frame(61), FrameHeader(10**18, "camera"))[0].objects
    assert any(o.label_set for o in objects) and objects[0].signature.shape == (17,)
