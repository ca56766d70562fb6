"""A frame with nothing in it (all-NaN cloud, all-zero depth) is a frame with no objects.

A RealSense's first frames are blank; a stream must report such a frame as empty and go on,
everywhere a frame flows: ``recognize``, ``run_stream``, ``watch`` (the library call and the
CLI, with ``--record`` and ``--rerun``).
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import pytest
from _cli import scene_xyz
from PIL import Image

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.cli import main
from rgbd_rbf.io import Frame, PointCloud, read_pcd, write_pcd
from rgbd_rbf.recognition.pipeline import recognize
from rgbd_rbf.recognition.stream import run_stream
from rgbd_rbf.recognition.tracking import Tracker, watch

H, W = 480, 640  # the default camera's (Kinect v1) image size


def _blank_xyz() -> np.ndarray:
    return np.full((H, W, 3), np.nan, np.float32)


@pytest.fixture(scope="module")
def model() -> RBFSetClassifier:
    rng = np.random.default_rng(0)
    return RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)


def _zero_cloud(path: Path) -> PointCloud:
    """An organized cloud with every point at the camera centre, written and read back."""
    return read_pcd(write_pcd(path, PointCloud(xyz=np.zeros((H, W, 3), np.float32))),
                    require_points=False)  # fmt: skip


BLANKS = {
    "all-NaN cloud": lambda: PointCloud(xyz=_blank_xyz()),
    "all-zero cloud read": lambda: _zero_cloud(Path(tempfile.mkdtemp()) / "zeros.pcd"),
    "all-zero depth": lambda: Frame(depth=np.zeros((H, W), np.float32)),
    "all-NaN depth": lambda: Frame(depth=np.full((H, W), np.nan, np.float32)),
}


@pytest.mark.parametrize("kind", list(BLANKS))
def test_recognize_gives_no_object_on_a_blank_frame(model, kind):
    assert recognize(BLANKS[kind](), model) == []


@pytest.mark.parametrize("kind", list(BLANKS))
def test_stream_and_watch_go_on_after_a_blank_frame(model, kind):
    frames = [PointCloud(xyz=scene_xyz()), BLANKS[kind](), PointCloud(xyz=scene_xyz())]
    results = list(run_stream(frames, model))
    assert [len(r.objects) > 0 for r in results] == [True, False, True]
    tracker = Tracker(model.classes_)
    named = [(f"f{k}", frame) for k, frame in enumerate(frames)]
    out = list(watch(named, model, tracker))
    assert [w.name for w in out] == ["f0", "f1", "f2"]
    assert out[1].objects == [] and out[1].track_ids == [] and out[1].fused_labels == []
    assert out[1].to_dict(tracker)["objects"] == []
    assert out[2].track_ids == out[0].track_ids  # the track outlived the blank frame


def _cloud_folder(folder: Path, blank: np.ndarray | None = None) -> Path:
    folder.mkdir()
    blank = _blank_xyz() if blank is None else blank
    write_pcd(folder / "frame_0.pcd", PointCloud(xyz=blank))
    write_pcd(folder / "frame_1.pcd", PointCloud(xyz=scene_xyz()))
    write_pcd(folder / "frame_2.pcd", PointCloud(xyz=blank))
    return folder


def _zero_cloud_folder(folder: Path) -> Path:
    """As `_cloud_folder`, the blank frames with every point at (0, 0, 0) instead of NaN."""
    return _cloud_folder(folder, np.zeros((H, W, 3), np.float32))


def _depth_folder(folder: Path) -> Path:
    """Depth PNGs (millimetres) with colour: a blank (all-zero) one, then a scene."""
    folder.mkdir()
    colour = np.full((H, W, 3), 128, np.uint8)
    depths = {"a_0": np.zeros((H, W), np.uint16), "a_1": (scene_xyz()[..., 2] * 1000)}
    for stem, depth in depths.items():
        Image.fromarray(depth.astype(np.uint16)).save(folder / f"{stem}_depth.png")
        Image.fromarray(colour).save(folder / f"{stem}.png")
    return folder


def _snapshot(paths: list[Path]) -> dict[Path, bytes]:
    """Every file of ``paths`` (files, or folders read recursively) and its bytes."""
    files = [f for p in paths for f in ([p] if p.is_file() else sorted(p.rglob("*")))]
    return {f: f.read_bytes() for f in files if f.is_file()}


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


#: the synthetic scene's regions classified whatever the learned background score makes of them
KEEP = ("--background", "keep")
FOLDERS = {"clouds": _cloud_folder, "clouds of zeros": _zero_cloud_folder,
           "depth PNGs": _depth_folder}  # fmt: skip


@pytest.mark.parametrize("layout", list(FOLDERS))
def test_watch_cli_reports_blank_frames_and_goes_on(tmp_path, capsys, model, layout):
    from rgbd_rbf import save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    model_file = save_model(model, tmp_path / "m.npz", settings=DEFAULT_SETTINGS)
    folder = FOLDERS[layout](tmp_path / "frames")
    before = _snapshot([folder])
    code, out, err = _run(
        ["watch", str(folder), "-m", str(model_file), "--json", "-q", *KEEP],
        capsys,
    )
    assert code == 0, err
    assert "Traceback" not in err
    docs = [json.loads(line) for line in out.splitlines()]
    frames, summary = docs[:-1], docs[-1]["summary"]
    assert summary["frames"] == len(frames) == (2 if layout == "depth PNGs" else 3)
    assert frames[0]["objects"] == []
    assert frames[1]["objects"]  # the scene after the blank frame was recognized
    assert _snapshot([folder]) == before


def test_watch_record_and_rerun_keep_blank_frames(tmp_path, capsys, model):
    pytest.importorskip("rosbags")
    pytest.importorskip("rerun")
    from rosbags.rosbag2 import Reader

    from rgbd_rbf import save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.ros.typestore import detection_typestore

    model_file = save_model(model, tmp_path / "m.npz", settings=DEFAULT_SETTINGS)
    folder = _cloud_folder(tmp_path / "frames")
    record, rrd = tmp_path / "detections", tmp_path / "run.rrd"
    argv = ["watch", str(folder), "-m", str(model_file), "-q", *KEEP]
    code, out, err = _run([*argv, "--record", str(record), "--rerun", str(rrd)], capsys)
    assert code == 0, err
    assert "3 frames in" in out
    assert rrd.stat().st_size > 0
    store = detection_typestore()
    with Reader(record) as bag:
        detections = [
            store.deserialize_cdr(raw, conn.msgtype)
            for conn, _, raw in bag.messages()
            if conn.topic == "/rgbd_rbf/detections"
        ]
    assert [len(d.detections) > 0 for d in detections] == [False, True, False]


@pytest.mark.parametrize("storage", ["ros1", "mcap"])
def test_watch_bag_starting_with_blank_depth_goes_on(tmp_path, capsys, model, storage):
    pytest.importorskip("rosbags")
    from _bag_writer import RawFrame, write_bag
    from rgbd_rbf import save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    model_file = save_model(model, tmp_path / "m.npz", settings=DEFAULT_SETTINGS)
    colour = np.full((H, W, 3), 128, np.uint8)
    scene_mm = (scene_xyz()[..., 2] * 1000).astype(np.uint16)
    blank_mm = np.zeros((H, W), np.uint16)  # a RealSense's first frames
    depths = [blank_mm, blank_mm, scene_mm]
    frames = [RawFrame(k * 33_333_333, d, colour) for k, d in enumerate(depths)]
    bag = write_bag(
        tmp_path / ("desk.bag" if storage == "ros1" else "desk"),
        frames,
        storage=storage,
        camera_k=(525.0, 525.0, 319.5, 239.5),
    )
    before = _snapshot([bag])
    code, out, err = _run(["watch", str(bag), "-m", str(model_file), "--json", "-q"], capsys)
    assert code == 0, err
    docs = [json.loads(line) for line in out.splitlines()]
    assert docs[-1]["summary"]["frames"] == 3
    assert [bool(d["objects"]) for d in docs[:-1]] == [False, False, True]
    assert _snapshot([bag]) == before


def test_segment_gives_no_region_on_a_cloud_of_zeros(tmp_path, capsys):
    """Points at the camera centre are pixels without a reading, not one region there."""
    frame = write_pcd(tmp_path / "zeros.pcd", PointCloud(xyz=np.zeros((H, W, 3), np.float32)))
    partly = scene_xyz()
    partly[:, : W // 4] = 0.0  # a quarter of the pixels without a reading
    scene = write_pcd(tmp_path / "partly.pcd", PointCloud(xyz=partly))
    whole = write_pcd(tmp_path / "whole.pcd", PointCloud(xyz=scene_xyz()))
    before = _snapshot([frame, scene, whole])
    out = tmp_path / "out"
    code, _, err = _run(["segment", str(frame), str(scene), str(whole), "-o", str(out)], capsys)
    assert code == 0 and "Traceback" not in err, err
    regions = {p: json.loads((out / f"{p}.regions.json").read_text()) for p in
               ("zeros", "partly", "whole")}  # fmt: skip
    assert regions["zeros"]["n_regions"] == 0
    boxes = [r["box"] for r in regions["partly"]["regions"]]
    assert regions["partly"]["n_regions"] >= 1 and all(box[1] >= W // 4 for box in boxes), boxes
    assert regions["partly"]["n_regions"] == regions["whole"]["n_regions"]
    assert _snapshot([frame, scene, whole]) == before
