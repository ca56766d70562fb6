"""Messages that named no file, or the wrong one, and warnings that took two lines."""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import pytest
from _cli import PCD_UNORGANIZED, SAMPLE, assert_refused, organized_pcd, run, small_model


def test_watch_folder_with_an_unorganized_cloud_names_it(tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    unorganized = folder / "milk.pcd"
    unorganized.write_bytes(PCD_UNORGANIZED.read_bytes())
    model = small_model(tmp_path / "m.npz")
    result = run(["watch", folder, "-m", model, "-q"], capsys)
    assert_refused(result, 2, unorganized, problem="needs an organized cloud")


def test_a_class_with_one_sample_names_the_manifest(tmp_path, capsys):
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["split"] == "train"]
    apple = [r for r in rows if r["label"] == "apple"][:1]
    balls = [r for r in rows if r["label"] == "ball"][:3]
    manifest = tmp_path / "few.csv"
    with manifest.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({**r, "path": SAMPLE / r["path"]} for r in apple + balls)
    result = run(["train", manifest, "-o", tmp_path / "m.npz", "--no-cache", "-q"], capsys)
    assert_refused(result, 2, manifest, problem="class 'apple' has 1")


@pytest.fixture
def damaged_kernels(tmp_path):
    from rgbd_rbf._runtime.kernels import compiled_path

    env = {**os.environ, "RGBD_RBF_CACHE": str(tmp_path / "cache"), "RGBD_RBF_KERNELS": "manual"}
    code = "from rgbd_rbf._runtime.kernels import compiled_path; print(compiled_path())"
    module = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.strip()
    assert module.startswith(str(tmp_path)) and compiled_path().name.endswith(".so")
    path = tmp_path / "cache" / "kernels" / module.rsplit("/", 1)[1]
    path.parent.mkdir(parents=True)
    path.write_bytes(b"half a shared library")
    path.with_name(path.name.split(".", 1)[0] + ".digest").write_text("00\n")
    return env, path


def _cli(env, *argv):
    return subprocess.run(
        [sys.executable, "-m", "rgbd_rbf", *map(str, argv)],
        env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def test_compile_check_calls_a_damaged_module_damaged(damaged_kernels):
    env, path = damaged_kernels
    proc = _cli(env, "compile", "--check")
    assert proc.returncode == 1, proc.stderr
    assert proc.stdout.strip() == f"{path}: damaged (unreadable, or not the file its digest " \
        "describes): compile --force"  # fmt: skip


def test_a_damaged_module_is_one_warning_line(damaged_kernels, tmp_path):
    env, path = damaged_kernels
    frame = organized_pcd(tmp_path / "frame.pcd")
    proc = _cli(env, "segment", frame, "-o", tmp_path / "out", "-q")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        f"rgbd-rbf: warning: {path}: compiled kernels not loaded (its digest does not match: "
        "the file is damaged); `rgbd-rbf compile --force` rebuilds them"
    ]
