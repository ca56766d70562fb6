"""Only regular files are read: a folder, a named pipe or a device is refused by what it is.

A FIFO given as a model, a manifest, a bag's storage file or the kernels' digest waited
forever for a writer; ``/dev/zero`` as a model or manifest was read until memory ran out. Each
now ends at once with exit code 2 and one line naming the file and what it is.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _cli import SAMPLE, assert_refused, organized_pcd, run, small_model

MANIFEST = SAMPLE / "manifest.csv"
KIND = {"fifo": "is a named pipe (FIFO)", "folder": "is a folder", "device": "is a device"}


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("kinds")
    # named as frames, so that suffix checks do not refuse them first
    os.mkfifo(folder / "fifo.pcd")
    (folder / "folder.pcd").mkdir()
    return {
        "fifo": folder / "fifo.pcd",
        "folder": folder / "folder.pcd",
        "model": small_model(folder / "m.npz"),
        "frame": organized_pcd(folder / "frame.pcd"),
    }


# argv with {bad} for the path of the wrong kind; {model}, {frame}, {out} for good ones
ARGVS = {
    "classify-model": ["classify", "{bad}", "{frame}"],
    "classify-input": ["classify", "{model}", "{bad}"],
    "evaluate-model": ["evaluate", "{bad}", str(MANIFEST), "--no-cache"],
    "evaluate-manifest": ["evaluate", "{model}", "{bad}", "--no-cache"],
    "train-manifest": ["train", "{bad}", "-o", "{out}/m.npz", "--no-cache"],
    "train-add": ["train", str(MANIFEST), "--add", "{bad}", "-o", "{out}/m.npz", "--no-cache"],
    "features-manifest": ["features", "{bad}", "-o", "{out}/f.csv", "--no-cache"],
    "sweep-manifest": ["sweep", "{bad}", "-o", "{out}/sweep", "--no-cache"],
    "segment-frame": ["segment", "{bad}", "-o", "{out}/seg"],
    "segment-intrinsics": ["segment", "{frame}", "--intrinsics", "{bad}", "-o", "{out}/seg"],
    "stream-model": ["stream", "{bad}", "{frame}"],
    "stream-frame": ["stream", "{model}", "{bad}"],
    "watch-model": ["watch", "{frame_folder}", "-m", "{bad}"],
}


def _argv(name: str, bad: Path, files: dict[str, Path], out: Path) -> list[str]:
    values = {"bad": bad, "out": out, "frame_folder": files["frame"].parent, **files}
    return [a.format(**values) for a in ARGVS[name]] + ["-q"]


@pytest.mark.parametrize("kind", ["fifo", "folder"])
@pytest.mark.parametrize("name", list(ARGVS))
def test_wrong_kind_of_file_is_refused(files, tmp_path, capsys, name, kind):
    if kind == "folder" and name == "watch-model":
        pytest.skip("a folder of frames is a watch SOURCE, not this argument")
    bad = files[kind]
    result = run(_argv(name, bad, files, tmp_path), capsys)
    assert_refused(result, 2, bad, problem=KIND[kind])
    assert list(tmp_path.iterdir()) == []  # nothing written


def _limited_memory() -> None:  # a regression reads /dev/zero until this limit, not the machine's
    resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))


@pytest.mark.parametrize(
    "name", ["classify-model", "evaluate-manifest", "train-manifest", "segment-frame"]
)
def test_dev_zero_is_refused_unread(files, tmp_path, name):
    argv = _argv(name, Path("/dev/zero"), files, tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "rgbd_rbf", *argv],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=_limited_memory,
    )
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "/dev/zero: is a device" in lines[0], proc.stderr


def test_bag_folder_with_a_fifo_storage_file(tmp_path, files, capsys):
    pytest.importorskip("rosbags")
    from _bag_writer import RawFrame, write_bag

    frames = [RawFrame(0, np.full((48, 64), 900, np.uint16), np.zeros((48, 64, 3), np.uint8))]
    bag = write_bag(tmp_path / "bag", frames, storage="mcap")
    storage = next(bag.glob("*.mcap"))
    storage.unlink()
    os.mkfifo(storage)
    result = run(["watch", bag, "-m", files["model"], "-q"], capsys)
    assert_refused(result, 2, storage, problem=KIND["fifo"])


def test_bag_folder_with_a_fifo_metadata(tmp_path, files, capsys):
    bag = tmp_path / "bag"
    bag.mkdir()
    os.mkfifo(bag / "metadata.yaml")
    (bag / "bag_0.mcap").write_bytes(b"")
    result = run(["watch", bag, "-m", files["model"], "-q"], capsys)
    assert result.code == 2 and len(result.err_lines) == 1, result.err


def test_kernel_digest_that_is_a_fifo(tmp_path, monkeypatch, capsys):
    from rgbd_rbf._runtime.kernels import compiled_path

    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path))
    module = compiled_path()
    module.parent.mkdir(parents=True)
    module.write_bytes(b"not a module")
    os.mkfifo(module.with_name(module.name.split(".", 1)[0] + ".digest"))
    result = run(["compile", "--check"], capsys)
    assert result.code == 1 and len(result.err_lines) + len(result.out.splitlines()) == 1
