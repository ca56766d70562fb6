"""Running ``rgbd-rbf`` as a user would, and what every refusal must look like.

A refusal is an exit code (2 for bad input, 1 for a system refusal), exactly one line on
stderr naming the file and the problem, no traceback, and every input byte-identical after.
"""

from __future__ import annotations

import shutil
import signal
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.cli import main

TESTS = Path(__file__).resolve().parents[1]
SAMPLE = TESTS.parent / "src/rgbd_rbf/datasets/sample"
PCD_UNORGANIZED = TESTS / "data/pcd/milk.pcd"  # PCL's test cloud, 13,704 points
TIMEOUT_S = 120


@dataclass
class Run:
    code: int
    out: str
    err: str

    @property
    def err_lines(self) -> list[str]:
        return [line for line in self.err.splitlines() if line.strip()]


def _too_long(*_args: object) -> None:
    raise TimeoutError(f"the command ran for more than {TIMEOUT_S} s")


def run(argv: list[object], capsys: pytest.CaptureFixture[str]) -> Run:
    """``main(argv)`` in this process under an alarm; its exit code, stdout and stderr."""
    previous = signal.signal(signal.SIGALRM, _too_long)
    signal.alarm(TIMEOUT_S)
    try:
        code = main([str(a) for a in argv])
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    out, err = capsys.readouterr()
    return Run(code, out, err)


def assert_refused(result: Run, code: int, *names: object, problem: str = "") -> str:
    """Exit ``code``, one stderr line holding every name in ``names`` (and ``problem``)."""
    assert result.code == code, result.err
    assert "Traceback" not in result.err, result.err
    assert len(result.err_lines) == 1, result.err
    line = result.err_lines[0]
    assert line.startswith("rgbd-rbf: error: "), line
    for name in names:
        assert str(name) in line, line
    assert problem in line, line
    return line


def snapshot(*paths: Path) -> dict[Path, bytes]:
    """Every file under ``paths`` (files, or folders read recursively) and its bytes."""
    files = [f for p in paths for f in ([p] if p.is_file() else sorted(p.rglob("*")))]
    return {f: f.read_bytes() for f in files if f.is_file()}


def copy_sample(folder: Path) -> Path:
    """A copy of the shipped sample (real UW crops and its manifest); its manifest's path."""
    shutil.copytree(SAMPLE, folder)
    return folder / "manifest.csv"


def scene_xyz(height: int = 480, width: int = 640) -> np.ndarray:
    """(H, W, 3) float32 metres: a table plane at z = 1 m, a box 10 cm nearer standing on it.

    The box's face bulges 5 cm towards the camera: a perfectly flat plate would be a region
    the default background tests mark ``thin``.
    """
    rows, cols = np.mgrid[0:height, 0:width].astype(np.float32)
    x, y = (cols - width / 2) / 525.0, (rows - height / 2) / 525.0
    xyz = np.stack([x, y, np.ones_like(rows)], axis=-1)
    top, left = height // 3, 3 * width // 8
    u = np.linspace(-1, 1, 2 * height // 3 - top)[:, None]
    v = np.linspace(-1, 1, 5 * width // 8 - left)[None, :]
    xyz[top : 2 * height // 3, left : 5 * width // 8, 2] = 0.9 - 0.05 * (1 - u**2) * (1 - v**2)
    return xyz.astype(np.float32)


def organized_pcd(path: Path, xyz: np.ndarray | None = None) -> Path:
    """Write an organized PCD of ``xyz`` (default `scene_xyz`); return its path."""
    from rgbd_rbf.io import PointCloud, write_pcd

    return write_pcd(path, PointCloud(xyz=scene_xyz() if xyz is None else xyz))


def small_model(path: Path) -> Path:
    """A fitted model file (random 12-number signatures of two classes)."""
    from rgbd_rbf import RBFSetClassifier, save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    rng = np.random.default_rng(0)
    return save_model(
        RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10),
        path,
        settings=DEFAULT_SETTINGS,  # what the commands read a model with
    )
