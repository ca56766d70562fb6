"""``rgbd-rbf watch``: bags and folders of frames, tracking, JSON lines, summary, Rerun file."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rgbd_rbf.cli import main
from rgbd_rbf.errors import InputError
from rgbd_rbf.recognition.tracking import Tracker


def _json_lines(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


@pytest.mark.shared
@pytest.mark.real
def test_watch_folder_json(sample_model_path, desk_folder, capsys):
    # every region classified, so that the frames share objects to follow whatever the
    # background score marks
    args = ["watch", str(desk_folder), "--model", str(sample_model_path), "--intrinsics", "uw",
            "--background", "keep"]  # fmt: skip
    assert main([*args, "--json", "-q"]) == 0
    docs = _json_lines(capsys.readouterr().out)
    frames, summary = docs[:-1], docs[-1]["summary"]
    assert [f["name"] for f in frames] == [f"desk_1_{n}_depth.png" for n in (1, 3, 5)]
    assert summary["frames"] == 3 and summary["fps"] > 0
    tracks = {o["track"] for f in frames for o in f["objects"]}
    closed = {o["track"] for f in frames for o in f.get("closed", [])}
    assert {o["track"] for o in summary["objects"]} | closed == tracks
    assert summary["closed_tracks"] == len(closed)
    # a track seen in several frames: the same object, followed
    assert max(o["views"] for o in summary["objects"]) >= 2
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "3 frames in" in text and "frames/s" in text
    # max_missed 0: a track not seen in the very next frame is closed and reported
    assert main([*args, "--json", "-q", "--max-missed", "0"]) == 0
    docs = _json_lines(capsys.readouterr().out)
    closed = [o for f in docs[:-1] for o in f.get("closed", [])]
    assert docs[-1]["summary"]["closed_tracks"] == len(closed)
    open_ids = {o["track"] for o in docs[-1]["summary"]["objects"]}
    assert not open_ids & {o["track"] for o in closed}
    assert all(o["last_frame"] < o["first_frame"] + o["views"] + 1 for o in closed)


@pytest.mark.shared
@pytest.mark.real
def test_watch_bag_equals_folder(sample_model_path, desk_folder, shared_data, tmp_path, capsys):
    pytest.importorskip("rosbags")
    from _bag_writer import desk1_frames, write_bag

    bag = write_bag(tmp_path / "desk.bag", desk1_frames(shared_data))
    assert main(["watch", str(bag), "--model", str(sample_model_path), "--json", "-q"]) == 0
    from_bag = _json_lines(capsys.readouterr().out)[:-1]
    main(
        [
            "watch",
            str(desk_folder),
            "--model",
            str(sample_model_path),
            "--intrinsics",
            "uw",
            "--json",
        ]
    )
    from_folder = _json_lines(capsys.readouterr().out)[:-1]
    for a, b in zip(from_bag, from_folder, strict=True):
        assert a["objects"] == b["objects"]  # same frames, same intrinsics: same result


def test_tracker_follows_and_fuses():
    t = Tracker(["a", "b", "c"], gate=0.05)
    t.update(0, [[0, 0, 1], [1, 0, 1]], [[1, 1, 0], [0, 0, 1]], [[0.9, 0.7, 0], [0, 0, 0.8]])
    ids = t.update(1, [[1.01, 0, 1], [0.01, 0, 1]], [[0, 0, 1], [1, 0, 0]], [[0, 0, 1], [1, 0, 0]])
    assert ids == [1, 0]
    assert t.labels(t.tracks[0]) == ["a"]  # {a, b} ∩ {a}
    assert t.update(2, [[3, 0, 1]], [[1, 0, 0]], [[1, 0, 0]]) == [2]  # beyond the gate: new
    pose = np.eye(4)
    pose[0, 3] = -3.0  # world frame: the camera moved 3 m, the object did not
    assert t.update(3, [[3.0, 0, 1]], [[1, 0, 0]], [[1, 0, 0]], cam2world=pose) == [0]
    mean = Tracker(["a", "b"], rule="mean")
    mean.update(0, [[0, 0, 1]], [[1, 0]], [[0.9, 0.2]])
    mean.update(1, [[0, 0, 1]], [[0, 0]], [[0.3, 0.2]])
    assert mean.labels(mean.tracks[0]) == ["a"]  # mean 0.6 >= 0.5
    with pytest.raises(InputError, match=r"fusion rule must be one of"):
        Tracker(["a"], rule="vote")


def test_watch_bad_source(sample_model_path, tmp_path, capsys):
    assert main(["watch", str(tmp_path), "--model", str(sample_model_path)]) == 2
    assert "no *.pcd files and no *_depth.png" in capsys.readouterr().err
    (tmp_path / "x.txt").write_text("")
    assert main(["watch", str(tmp_path / "x.txt"), "--model", str(sample_model_path)]) == 2
    assert "expected a bag" in capsys.readouterr().err
