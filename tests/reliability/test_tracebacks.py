"""Inputs that gave a traceback (exit 1) end with one line and exit code 2, or 1 when refused.

Deeply nested JSON and YAML (a recursive parser's RecursionError), numbers that overflow
(a pairing tolerance of 1e300 s), a Rerun recording that cannot be created, and Ctrl-C while
the kernels compile (swallowed by a callback, then exit 0).
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from _cli import SAMPLE, assert_refused, organized_pcd, run, scene_xyz, small_model, snapshot

DEEP = 100_000


@pytest.fixture(scope="module")
def frame(tmp_path_factory) -> Path:
    return organized_pcd(tmp_path_factory.mktemp("frame") / "frame.pcd")


@pytest.fixture(scope="module")
def model(tmp_path_factory) -> Path:
    return small_model(tmp_path_factory.mktemp("model") / "m.npz")


@pytest.mark.parametrize(
    "text", ["[" * DEEP + "]" * DEEP, '{"a":' * DEEP + "1" + "}" * DEEP], ids=["arrays", "objects"]
)
def test_deep_intrinsics_json(tmp_path, frame, capsys, text):
    deep = tmp_path / "cam.json"
    deep.write_text(text)
    result = run(["segment", frame, "--intrinsics", deep, "-o", tmp_path / "out"], capsys)
    assert_refused(result, 2, deep, problem="nested more than 100 levels")


def _manifest_with_intrinsics(folder: Path, intrinsics: Path) -> Path:
    """The shipped sample's manifest, every row's ``intrinsics`` column set to a file."""
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    out = folder / "manifest.csv"
    with out.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            colour = str(SAMPLE / row["color"]) if row["color"] else ""
            writer.writerow(
                {**row, "path": SAMPLE / row["path"], "color": colour, "intrinsics": intrinsics}
            )
    return out


def test_deep_intrinsics_through_a_manifest(tmp_path, capsys):
    deep = tmp_path / "cam.json"
    deep.write_text("[" * DEEP + "]" * DEEP)
    manifest = _manifest_with_intrinsics(tmp_path, deep)
    argv = ["train", manifest, "-o", tmp_path / "m.npz", "--no-cache", "-q"]
    result = run(argv, capsys)  # the depth-frame rows are skipped, said in one line
    assert result.code == 0 and "Traceback" not in result.err, result.err
    assert len(result.err_lines) == 1 and "row(s) skipped" in result.err_lines[0], result.err
    result = run([*argv, "--strict"], capsys)
    assert_refused(result, 2, deep, problem="nested more than 100 levels")


def _bag(folder: Path) -> Path:
    pytest.importorskip("rosbags")
    from _bag_writer import RawFrame, write_bag

    depth = (scene_xyz(48, 64)[..., 2] * 1000).astype(np.uint16)
    frames = [RawFrame(0, depth, np.zeros((48, 64, 3), np.uint8))]
    return write_bag(folder / "bag", frames, storage="mcap", camera_k=(52.5, 52.5, 31.5, 23.5))


@pytest.mark.parametrize(
    "extra",
    [
        "extra: " + "[" * 5000 + "]" * 5000,
        "extra:\n" + "".join(" " * i + "-\n" for i in range(1, 600)),
        "extra:\n" + "- " * 5000 + "x",
    ],
    ids=["flow", "block", "compact"],
)
def test_deep_bag_metadata_yaml(tmp_path, model, capsys, extra):
    bag = _bag(tmp_path)
    metadata = bag / "metadata.yaml"
    metadata.write_text(metadata.read_text() + "\n" + extra + "\n")
    before = snapshot(bag)
    result = run(["watch", bag, "-m", model, "-q"], capsys)
    assert_refused(result, 2, metadata, problem="YAML nested more than 100 levels")
    assert snapshot(bag) == before


def test_a_real_bag_still_reads(tmp_path, model, capsys):
    result = run(["watch", _bag(tmp_path), "-m", model, "--json", "-q"], capsys)
    assert result.code == 0, result.err
    assert json.loads(result.out.splitlines()[-1])["summary"]["frames"] == 1


@pytest.mark.parametrize("value", ["1e300", "inf", "nan", "-1"])
def test_watch_tolerance_out_of_range(tmp_path, model, capsys, value):
    result = run(["watch", _bag(tmp_path), "-m", model, "--tolerance", value], capsys)
    assert_refused(result, 2, "argument --tolerance", problem="tolerance must lie in [0, 3600] s")


def test_rerun_recording_that_cannot_be_created(tmp_path, frame, model, capsys):
    pytest.importorskip("rerun")
    target = Path("/sys/rgbd-rbf-test.rrd")  # no one may create files in /sys
    if os.access("/sys", os.W_OK) and os.geteuid() != 0:
        pytest.skip("/sys is writable here")
    result = run(["watch", frame.parent, "-m", model, "--rerun", target, "-q"], capsys)
    assert_refused(result, 1, target, problem="cannot write the Rerun recording")


def test_rerun_onto_a_folder(tmp_path, frame, model, capsys):
    result = run(["watch", frame.parent, "-m", model, "--rerun", tmp_path, "-q"], capsys)
    assert_refused(result, 2, tmp_path, problem="is a folder")


def test_interrupt_inside_a_callback_ends_the_build(tmp_path):
    """Ctrl-C while numba or LLVM calls back into Python: exit 130, build folder removed.

    A KeyboardInterrupt raised inside a C callback is printed as "Exception ignored" and
    swallowed; a C sort calling back into Python stands in for the compiler here.
    """
    script = textwrap.dedent(
        """
        import ctypes, os, signal, sys
        from rgbd_rbf._runtime.build import _interrupt_ends_build
        CMP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_int),
                               ctypes.POINTER(ctypes.c_int))
        calls = []
        def compare(a, b):
            calls.append(1)
            if len(calls) == 1:
                os.kill(os.getpid(), signal.SIGINT)
            return a[0] - b[0]
        values = (ctypes.c_int * 64)(*range(64, 0, -1))
        with _interrupt_ends_build(sys.argv[1]):
            ctypes.CDLL(None).qsort(values, 64, ctypes.sizeof(ctypes.c_int), CMP(compare))
        print("the build went on")
        """
    )
    build = tmp_path / ".build-x"
    build.mkdir()
    (build / "half.so").write_bytes(b"half")
    proc = subprocess.run(
        [sys.executable, "-c", script, str(build)], capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 130, (proc.stdout, proc.stderr)
    assert proc.stderr.strip().splitlines() == ["rgbd-rbf: interrupted"]
    assert "the build went on" not in proc.stdout and not build.exists()
