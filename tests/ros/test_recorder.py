"""``watch --record``: a bag of Detection3DArray + MarkerArray, decoded from its own schemas."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from _bag_writer import desk1_frames, write_bag
from rgbd_rbf.cli import main
from rgbd_rbf.errors import InputError
from rgbd_rbf.ros import DETECTIONS_TOPIC, MARKERS_TOPIC, DetectionRecorder


def _read_own_schemas(path: Path) -> list[tuple[str, int, object]]:
    """Every message of a bag, decoded with an EMPTY type store: only the bag's definitions."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        return [
            (conn.topic, t, reader.deserialize(raw, conn.msgtype))
            for conn, t, raw in reader.messages()
        ]


def _frames_json(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()][:-1]


@pytest.mark.shared
@pytest.mark.real
@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_record_detections_of_a_real_bag(storage, shared_data, sample_model_path, tmp_path, capsys):
    frames = desk1_frames(shared_data)
    bag = write_bag(tmp_path / "in.bag", frames)
    out = tmp_path / "detections"
    args = ["watch", str(bag), "--model", str(sample_model_path), "--record", str(out)]
    # every region classified, so that rejected and accepted detections are both written
    args += ["--background", "keep"]
    assert main([*args, "--record-storage", storage, "--json", "-q"]) == 0
    watched = _frames_json(capsys.readouterr().out)
    if storage == "mcap":
        assert sorted(p.suffix for p in out.iterdir()) == [".mcap", ".yaml"]
    messages = _read_own_schemas(out)
    detections = [(t, m) for topic, t, m in messages if topic == DETECTIONS_TOPIC]
    markers = [(t, m) for topic, t, m in messages if topic == MARKERS_TOPIC]
    assert len(detections) == len(markers) == len(frames) == len(watched)
    classes = {"apple", "ball", "banana", "bowl", "cap", "coffee_mug", "soda_can"}
    n_rejected = n_accepted = 0
    for raw, doc, (t, det), (_, mark) in zip(frames, watched, detections, markers, strict=True):
        assert t == raw.stamp_ns  # bag time and header: the input depth image's stamp
        stamp = det.header.stamp.sec * 1_000_000_000 + det.header.stamp.nanosec
        assert stamp == raw.stamp_ns and det.header.frame_id == "camera"
        assert len(det.detections) == len(doc["objects"])
        for d, obj in zip(det.detections, doc["objects"], strict=True):
            assert d.id == str(obj["track"])
            assert [r.hypothesis.class_id for r in d.results] == obj["labels"]
            assert {r.hypothesis.class_id for r in d.results} <= classes
            assert all(r.hypothesis.score >= 0.5 for r in d.results)  # accepted: ≥ 0.5
            n_rejected += not d.results
            n_accepted += bool(d.results)
            centroid = [r.pose.pose.position for r in d.results]
            for p in centroid:
                assert np.allclose([p.x, p.y, p.z], obj["centroid_m"], atol=1e-3)
            size = d.bbox.size
            assert size.x > 0 and size.y >= 0 and size.z >= 0 and size.x < 2.0
            q = d.bbox.center.orientation
            assert abs(np.linalg.norm([q.x, q.y, q.z, q.w]) - 1) < 1e-9
        assert mark.markers[0].action == 3  # DELETEALL, then a box and a text per object
        texts = [m.text for m in mark.markers if m.ns == "rgbd_rbf/labels"]
        assert texts == [
            f"#{o['track']} {{{', '.join(o['fused_labels'])}}}" for o in doc["objects"]
        ]
        assert sum(m.ns == "rgbd_rbf/boxes" for m in mark.markers) == len(doc["objects"])
    assert n_rejected > 0 and n_accepted > 0  # both kinds of detection were written


def test_record_refuses_an_existing_bag(sample_model_path, tmp_path, capsys):
    (tmp_path / "frames").mkdir()
    (tmp_path / "out").mkdir()
    args = ["watch", str(tmp_path / "frames"), "--model", str(sample_model_path)]
    assert main([*args, "--record", str(tmp_path / "out")]) == 2
    assert "exists; --record writes a new folder" in capsys.readouterr().err
    with pytest.raises(InputError, match=r"record storage must be one of \['mcap', 'sqlite3'\]"):
        DetectionRecorder(tmp_path / "new", storage="bag")


@pytest.mark.shared
@pytest.mark.real
def test_record_a_folder_of_frames(sample_model_path, desk_folder, tmp_path, capsys):
    """Frames without a header (files) are stamped index × 1/30 s in frame 'camera'."""
    out = tmp_path / "rec"
    args = ["watch", str(desk_folder), "--model", str(sample_model_path), "--intrinsics", "uw"]
    assert main([*args, "--record", str(out), "-q"]) == 0
    capsys.readouterr()
    found = [(t, m) for topic, t, m in _read_own_schemas(out) if topic == DETECTIONS_TOPIC]
    assert [t for t, _ in found] == [0, 33_333_333, 66_666_666]
    assert {m.header.frame_id for _, m in found} == {"camera"}


@pytest.mark.real
def test_record_a_librealsense_recording(sample_model_path, tmp_path, capsys):
    """librealsense's own .db3 in, Detection3DArray + MarkerArray out at its depth stamps."""
    recording = Path(__file__).resolve().parents[1] / "data/realsense/desk_rs.db3"
    out = tmp_path / "rs_detections"
    args = ["watch", str(recording), "--model", str(sample_model_path), "--tolerance", "0.05"]
    assert main([*args, "--record", str(out), "--json", "-q"]) == 0
    watched = _frames_json(capsys.readouterr().out)
    found = [(t, m) for topic, t, m in _read_own_schemas(out) if topic == DETECTIONS_TOPIC]
    from rgbd_rbf.io import read_bag_stamped

    inputs = [(t, frame_id) for t, frame_id, _ in read_bag_stamped(recording, tolerance=0.05)]
    assert inputs == [(6440, "Depth"), (3660998982, "Depth")]
    assert [(t, m.header.frame_id) for t, m in found] == inputs
    assert [len(m.detections) for _, m in found] == [len(w["objects"]) for w in watched]
