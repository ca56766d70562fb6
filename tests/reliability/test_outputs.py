"""No output replaces an input: refused with exit code 2 and one line, before any write.

One guard (``rgbd_rbf.cli._paths``) checks every subcommand's declared outputs against its
inputs before it runs: an output that is, or resolves to, an input; one that two inputs map
to; a file to write that is a folder, a folder to write into that is a file.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from _cli import assert_refused, copy_sample, organized_pcd, run, small_model, snapshot

from rgbd_rbf.cli import build_parser


@pytest.fixture(scope="module")
def sample(tmp_path_factory) -> Path:
    return copy_sample(tmp_path_factory.mktemp("sample") / "sample")


@pytest.fixture
def manifest(sample, request) -> Path:
    """A manifest of its own for each test, in the sample folder (its rows' paths hold)."""
    path = sample.with_name(f"{request.node.name.replace('[', '_').strip(']')}.csv")
    shutil.copy(sample, path)
    return path


@pytest.fixture
def model(tmp_path) -> Path:
    return small_model(tmp_path / "m.npz")


def test_every_subcommand_declares_its_paths():
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name, parser in sub.choices.items():
        assert parser.get_default("paths") is not None, name


@pytest.mark.parametrize(
    "argv",
    [
        ["train", "{m}", "-o", "{m}"],
        ["features", "{m}", "-o", "{m}"],
        ["train", "{m}", "-o", "{link}"],
        ["features", "{m}", "-o", "{hard}"],
        ["sweep", "{m}", "-o", "{dir}"],
    ],
    ids=["train", "features", "train-symlink", "features-hardlink", "sweep-into-its-folder"],
)
def test_manifest_is_never_an_output(manifest, capsys, argv):
    link, hard = manifest.with_suffix(".link.csv"), manifest.with_suffix(".hard.csv")
    link.symlink_to(manifest.name)
    os.link(manifest, hard)
    renamed = manifest.with_name("sweep.csv")  # sweep writes sweep.csv into its folder
    if argv[0] == "sweep":
        manifest.rename(renamed)
        manifest = renamed
    before = snapshot(manifest.parent)
    args = [a.format(m=manifest, link=link, hard=hard, dir=manifest.parent) for a in argv]
    try:
        result = run([*args, "--no-cache", "-q"], capsys)
        assert_refused(result, 2, problem="is the input MANIFEST")
        assert snapshot(manifest.parent) == before
    finally:
        for extra in (link, hard, renamed):
            extra.unlink(missing_ok=True)


def test_train_add_cannot_replace_its_base_model(manifest, model, capsys):
    before = model.read_bytes()
    result = run(["train", manifest, "--add", model, "-o", model, "--no-cache", "-q"], capsys)
    assert_refused(result, 2, model, problem="is the input ADD")
    assert model.read_bytes() == before


def test_watch_rerun_cannot_replace_the_model(tmp_path, model, capsys):
    pytest.importorskip("rerun")
    folder = tmp_path / "frames"
    folder.mkdir()
    organized_pcd(folder / "frame_0.pcd")
    before = snapshot(tmp_path)
    result = run(["watch", folder, "-m", model, "--rerun", model, "-q"], capsys)
    assert_refused(result, 2, model, problem="is the input MODEL")
    assert snapshot(tmp_path) == before


def test_watch_rerun_cannot_replace_a_file_of_the_bag(tmp_path, model, capsys):
    pytest.importorskip("rosbags")
    pytest.importorskip("rerun")
    from _bag_writer import RawFrame, write_bag

    frames = [RawFrame(0, np.full((48, 64), 900, np.uint16), np.zeros((48, 64, 3), np.uint8))]
    bag = write_bag(tmp_path / "bag", frames, storage="mcap")
    storage = next(bag.glob("*.mcap"))
    before = snapshot(tmp_path)
    result = run(["watch", bag, "-m", model, "--rerun", storage, "-q"], capsys)
    assert_refused(result, 2, storage, problem="is the input SOURCE")
    assert snapshot(tmp_path) == before


def test_watch_record_onto_an_existing_path_writes_nothing(tmp_path, model, capsys):
    pytest.importorskip("rerun")
    folder = tmp_path / "frames"
    folder.mkdir()
    organized_pcd(folder / "frame_0.pcd")
    before = snapshot(tmp_path)
    rrd = tmp_path / "run.rrd"
    result = run(["watch", folder, "-m", model, "--record", folder, "--rerun", rrd], capsys)
    assert_refused(result, 2, folder, problem="exists; --record writes a new folder")
    assert snapshot(tmp_path) == before and not rrd.exists()


def test_segment_two_frames_of_one_name(tmp_path, capsys):
    for sub in ("a", "b"):
        (tmp_path / sub).mkdir()
        organized_pcd(tmp_path / sub / "frame.pcd")
    out = tmp_path / "out"
    before = snapshot(tmp_path)
    frames = [tmp_path / "a/frame.pcd", tmp_path / "b/frame.pcd"]
    result = run(["segment", *frames, "-o", out], capsys)
    assert_refused(result, 2, "frame.labels.png", *frames, problem="would be written for both")
    assert snapshot(tmp_path) == before and not out.exists()


def test_segment_same_frame_twice_is_not_a_clash(tmp_path, capsys):
    frame = organized_pcd(tmp_path / "frame.pcd")
    result = run(["segment", frame, frame, "-o", tmp_path / "out", "-q"], capsys)
    assert result.code == 0, result.err


def test_segment_colour_input_is_not_an_output(tmp_path, capsys):
    from PIL import Image

    depth, colour = tmp_path / "desk.png", tmp_path / "desk.overlay.png"
    Image.fromarray(np.full((480, 640), 900, np.uint16)).save(depth)
    Image.fromarray(np.zeros((480, 640, 3), np.uint8)).save(colour)
    before = snapshot(tmp_path)
    result = run(["segment", depth, "--color", colour, "-o", tmp_path], capsys)
    assert_refused(result, 2, colour, problem="is the input COLOR")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("command", ["segment", "sweep", "demo"])
def test_output_folder_that_is_a_file(tmp_path, manifest, capsys, command):
    taken = tmp_path / "taken"
    taken.write_bytes(b"keep me")
    argv = {
        "segment": ["segment", organized_pcd(tmp_path / "f.pcd"), "-o", taken],
        "sweep": ["sweep", manifest, "-o", taken, "--no-cache"],
        "demo": ["demo", "--output", taken],
    }[command]
    result = run([*argv, "-q"], capsys)
    assert_refused(result, 2, taken, problem="is not a folder")
    assert taken.read_bytes() == b"keep me"


@pytest.mark.parametrize("command", ["train", "features", "manifest"])
def test_output_file_that_is_a_folder(tmp_path, manifest, capsys, command):
    folder = tmp_path / "taken"
    folder.mkdir()
    argv = {
        "train": ["train", manifest, "-o", folder, "--no-cache"],
        "features": ["features", manifest, "-o", folder, "--no-cache"],
        "manifest": ["manifest", manifest.parent, "--layout", "uw-objects", "-o", folder],
    }[command]
    result = run([*argv, "-q"], capsys)
    line = assert_refused(result, 2, folder, problem="is a folder")
    assert ".tmp" not in line  # the folder named, not a temporary file beside it
    assert list(folder.iterdir()) == []


def test_output_under_a_file(tmp_path, manifest, capsys):
    result = run(["train", manifest, "-o", manifest / "m.npz", "--no-cache", "-q"], capsys)
    assert_refused(result, 2, manifest, problem="is not a folder")


def test_existing_output_file_is_replaced(tmp_path, manifest, capsys):
    out = tmp_path / "features.csv"
    out.write_text("old\n")
    result = run(["features", manifest, "-o", out, "--no-cache", "-q"], capsys)
    assert result.code == 0, result.err
    assert out.read_text() != "old\n"


CROP = "uw-objects/rgbd-dataset/apple/apple_1/apple_1_1_104"


@pytest.mark.parametrize(
    ("layout", "output"),
    [
        ("uw-objects", f"{CROP}_crop.png"),  # a frame the manifest lists
        ("uw-objects", f"{CROP}_maskcrop.png"),  # its mask, read with it
        ("uw-objects", f"{CROP}_loc.txt"),  # its location in the frame
        ("uw-scenes-v1", "uw-scenes-v1/objects_index.csv"),  # the index of labelled boxes
        ("uw-objects", "link.png"),  # a link to a listed frame
    ],
    ids=["crop", "mask", "loc", "index", "link"],
)
def test_manifest_never_writes_over_a_file_of_its_data(tmp_path, capsys, layout, output):
    data = copy_sample(tmp_path / "data").parent
    (data / "link.png").symlink_to(data / f"{CROP}_crop.png")
    before = snapshot(data)
    result = run(["manifest", data, "--layout", layout, "-o", data / output], capsys)
    assert_refused(result, 2, data / output, problem=f"is a file the {layout} layout reads")
    assert snapshot(data) == before


def test_manifest_inside_its_data_folder_as_the_docs_say(tmp_path, capsys):
    """A new name inside the data folder, or an earlier manifest there, is written."""
    data = copy_sample(tmp_path / "data").parent
    before = snapshot(data)
    for output in (data / "uw-objects" / "new.csv", data / "manifest.csv"):
        result = run(["manifest", data, "--layout", "uw-objects", "-o", output], capsys)
        assert result.code == 0 and result.out.startswith(f"{output}: 76 objects"), result.err
        assert output.read_text().startswith("path,label")
    after = snapshot(data)
    assert after[data / "manifest.csv"] != before[data / "manifest.csv"]  # replaced, as said
    changed = {p for p in after if before.get(p) != after[p]}
    assert changed == {data / "uw-objects" / "new.csv", data / "manifest.csv"}
