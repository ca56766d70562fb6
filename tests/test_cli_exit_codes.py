"""Exit codes of ``rgbd-rbf``: 0 ok, 2 usage error or bad input, 1 runtime failure (issue 15)."""

from __future__ import annotations

import errno
import os
import subprocess
import sys
from pathlib import Path

import pytest

from rgbd_rbf.cli import EXIT_CODES, main

MILK = Path(__file__).parent / "data" / "pcd" / "milk.pcd"  # binary_compressed (LZF)
FRAME = Path(__file__).parent / "data" / "images" / "TUM_depth.png"


def _one_line(capsys, *needles: str) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("rgbd-rbf: error: "), err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


COMMANDS = ("segment", "classify", "manifest", "features", "train", "evaluate", "sweep", "demo",
            "stream", "watch", "node", "fuse-node", "compile")  # fmt: skip


@pytest.mark.parametrize("argv", [["--help"]] + [[command, "--help"] for command in COMMANDS])
def test_help_lists_the_exit_codes(capsys, argv):
    # the table keeps its lines in every command's help (a formatter that reflows it does not)
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert EXIT_CODES in out
    for code in ("0 ", "1 ", "2 ", "130"):
        assert f"\n  {code}" in out


def test_the_codes_are_documented_in_the_cli_page():
    page = (Path(__file__).parents[1] / "docs" / "cli.md").read_text(encoding="utf-8")
    assert "# Exit codes" in page
    for line in ("| 0 |", "| 1 |", "| 2 |", "| 130 |"):
        assert line in page


@pytest.mark.parametrize(
    "argv",
    [[], ["no-such-command"], ["classify"], ["segment", "x.pcd"], ["train", "--sigma-coef", "x"]],
)
def test_usage_errors_exit_2(capsys, argv):
    assert main(argv) == 2
    _one_line(capsys)


def test_missing_input_exits_2(capsys, tmp_path, sample_model_path):
    assert main(["classify", str(sample_model_path), str(tmp_path / "none.pcd")]) == 2
    _one_line(capsys, "none.pcd")


def test_damaged_model_exits_2(capsys, tmp_path):
    bad = tmp_path / "model.npz"
    bad.write_bytes(b"PK\x03\x04 not really")
    assert main(["classify", str(bad), str(MILK)]) == 2
    _one_line(capsys, "model.npz")


@pytest.mark.real
def test_a_missing_extra_exits_1_naming_it(capsys, monkeypatch, sample_model_path):
    monkeypatch.setitem(sys.modules, "lzf", None)  # as if installed without the 'lzf' extra
    assert main(["classify", str(sample_model_path), str(MILK)]) == 1
    _one_line(capsys, "milk.pcd", "pip install 'rgbd-rbf[lzf]'")


@pytest.mark.real
def test_disk_full_while_writing_exits_1(capsys, monkeypatch, tmp_path):
    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr("rgbd_rbf.io._files.os.fsync", full)
    assert main(["segment", str(FRAME), "-o", str(tmp_path), "--intrinsics", "kinect_v1"]) == 1
    _one_line(capsys, "No space left on device")
    assert list(tmp_path.iterdir()) == []  # no temporary left behind


def test_permission_denied_exits_1(capsys, monkeypatch, tmp_path, sample_model_path):
    def refuse(args, path):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))

    monkeypatch.setattr("rgbd_rbf.cli._common.trained_model", refuse)
    assert main(["classify", str(sample_model_path), str(MILK)]) == 1
    _one_line(capsys, f"{sample_model_path}: Permission denied")


def test_out_of_memory_exits_1(capsys, monkeypatch, sample_model_path):
    def exhaust(args, path):
        raise MemoryError

    monkeypatch.setattr("rgbd_rbf.cli._common.trained_model", exhaust)
    assert main(["classify", str(sample_model_path), str(MILK)]) == 1
    _one_line(capsys, "out of memory")


def test_interrupt_exits_130(capsys, monkeypatch, sample_model_path):
    def interrupt(args, path):
        raise KeyboardInterrupt

    monkeypatch.setattr("rgbd_rbf.cli._common.trained_model", interrupt)
    assert main(["classify", str(sample_model_path), str(MILK)]) == 130
    assert "interrupted" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "code"), [(["--version"], 0), (["--frobnicate"], 2)])
def test_the_process_exit_status_is_mains(argv, code):
    done = subprocess.run(
        [sys.executable, "-m", "rgbd_rbf", *argv], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == code, done.stderr
