"""Workers and the signature cache: what the machine cannot give is said in one line.

``--workers 100000`` started hundreds of processes (and leaked semaphores): it is capped at
the CPU count with a note. An unusable cache folder made every manifest row "bad" and train
said "no object in split 'train'": the cache is named and the command runs without it.
"""

from __future__ import annotations

import csv
import os
from pathlib import Path

import pytest
from _cli import SAMPLE, assert_refused, run


def _small_manifest(folder: Path, n: int = 6) -> Path:
    """The first ``n`` UW crop rows of the shipped sample, paths made absolute."""
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["path"].endswith("_crop.png")][:n]
    out = folder / "manifest.csv"
    with out.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({**r, "path": str(SAMPLE / r["path"])} for r in rows)
    return out


def test_workers_beyond_the_cpu_count_are_capped(tmp_path, capsys):
    out = tmp_path / "f.csv"
    argv = ["features", _small_manifest(tmp_path), "-o", out, "--no-cache", "-q"]
    result = run([*argv, "--workers", "100000"], capsys)
    assert result.code == 0, result.err
    cores = os.cpu_count() or 1
    assert result.err_lines == [
        f"rgbd-rbf: note: --workers 100000: this machine has {cores} CPU(s); using {cores}"
    ]
    assert "6 signatures" in result.out


@pytest.mark.parametrize("value", ["0", "-2", "many"])
def test_workers_that_are_no_count(tmp_path, capsys, value):
    argv = ["features", _small_manifest(tmp_path), "-o", tmp_path / "f.csv", "--workers", value]
    assert_refused(run(argv, capsys), 2, "argument --workers")


def test_an_unusable_cache_is_named_and_skipped(tmp_path, monkeypatch, capsys):
    not_a_folder = tmp_path / "cache"
    not_a_folder.write_text("a file where the cache folder should be")
    monkeypatch.setenv("RGBD_RBF_CACHE", str(not_a_folder))
    out = tmp_path / "m.npz"
    result = run(["train", _small_manifest(tmp_path), "-o", out, "-q"], capsys)
    assert result.code == 0, result.err
    assert len(result.err_lines) == 1, result.err
    assert f"signature cache not usable ({not_a_folder}" in result.err_lines[0]
    assert out.is_file()
