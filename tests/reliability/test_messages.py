"""Messages that named no file, or the wrong one, and warnings that took two lines."""

from __future__ import annotations

import csv
import os
import subprocess
import sys

import pytest
from _cli import (
    PCD_UNORGANIZED,
    SAMPLE,
    assert_refused,
    organized_pcd,
    run,
    small_model,
    snapshot,
)


def test_watch_folder_with_an_unorganized_cloud_names_it(tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    unorganized = folder / "milk.pcd"
    unorganized.write_bytes(PCD_UNORGANIZED.read_bytes())
    model = small_model(tmp_path / "m.npz")
    result = run(["watch", folder, "-m", model, "-q"], capsys)
    assert_refused(result, 2, unorganized, problem="needs an organized cloud")


def _few(path, counts):
    """A manifest of the sample's first ``counts[label]`` training rows of each label."""
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["split"] == "train"]
    chosen = [
        r for label, n in counts.items() for r in [r for r in rows if r["label"] == label][:n]
    ]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({**r, "path": SAMPLE / r["path"]} for r in chosen)
    return path


@pytest.mark.parametrize(
    ("options", "advice"),
    [
        ([], "or train with --preset paper (uncalibrated sets)"),
        (["--coverage", "0.9"], "or train with --preset paper"),
        (["--preset", "paper", "--coverage", "0.9"], "or leave out --coverage"),
    ],
    ids=["robust", "robust-coverage", "paper-coverage"],
)
def test_a_class_with_one_sample_gets_a_command_line_answer(tmp_path, capsys, options, advice):
    manifest = _few(tmp_path / "few.csv", {"apple": 1, "ball": 3})
    before, model = snapshot(tmp_path), tmp_path / "m.npz"
    result = run(["train", manifest, "-o", model, "--no-cache", "-q", *options], capsys)
    line = assert_refused(result, 2, manifest, problem="class 'apple' has 1 sample in split")
    assert "at least 2 of each class" in line and advice in line
    assert "coverage=None" not in line and "=" not in line.split("error: ", 1)[1], line
    assert snapshot(tmp_path) == before and not model.exists()


def test_the_advice_for_one_sample_trains(tmp_path, capsys):
    manifest = _few(tmp_path / "few.csv", {"apple": 1, "ball": 3})
    result = run(["train", manifest, "-o", tmp_path / "m.npz", "--no-cache", "-q",
                  "--preset", "paper"], capsys)  # fmt: skip
    assert result.code == 0 and "apple, ball" in result.out, result.err


def test_one_sample_added_to_a_calibrated_model(tmp_path, capsys):
    base = tmp_path / "base.npz"
    trained = _few(tmp_path / "base.csv", {"banana": 4, "bowl": 4})
    assert run(["train", trained, "-o", base, "--no-cache", "-q"], capsys).code == 0
    manifest = _few(tmp_path / "few.csv", {"ball": 1, "apple": 3})
    before = snapshot(tmp_path)
    result = run(["train", manifest, "--add", base, "-o", tmp_path / "m.npz", "--no-cache",
                  "-q"], capsys)  # fmt: skip
    line = assert_refused(result, 2, manifest, problem="class 'ball' has 1 sample")
    assert "the model of --add calibrates" in line and "--preset paper" in line
    assert snapshot(tmp_path) == before


def test_a_lone_sample_whose_width_cannot_be_set(tmp_path, capsys):
    manifest = _few(tmp_path / "alone.csv", {"ball": 1})
    before = snapshot(tmp_path)
    result = run(["train", manifest, "-o", tmp_path / "m.npz", "--no-cache", "-q", "--preset",
                  "paper"], capsys)  # fmt: skip
    line = assert_refused(result, 2, manifest, problem="class 'ball' has one distinct signature")
    assert "sigma_single" not in line and "add views of 'ball'" in line
    assert snapshot(tmp_path) == before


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


def test_sweep_on_a_class_too_small_for_a_baseline_names_the_manifest(tmp_path, capsys):
    manifest = _few(tmp_path / "few.csv", {"apple": 1, "ball": 3})
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        tests = [r for r in csv.DictReader(handle) if r["split"] == "test"]
    with manifest.open("a", newline="") as handle:  # the sample's test views of both classes
        writer = csv.DictWriter(handle, fieldnames=list(tests[0]))
        writer.writerows({**r, "path": SAMPLE / r["path"]} for r in tests
                         if r["label"] in ("apple", "ball"))  # fmt: skip
    before = snapshot(tmp_path)
    result = run(["sweep", manifest, "-o", tmp_path / "out", "--coef-num", "2", "--no-cache",
                  "-q"], capsys)  # fmt: skip
    assert_refused(result, 2, manifest, problem="split 'train': ")
    assert snapshot(tmp_path) == before
