"""A full disk while an output is written: exit 1, one line naming the output, nothing lost.

The disk is filled for a child process running ``rgbd-rbf`` as a user would: its file size
limit (``RLIMIT_FSIZE``, with ``SIGXFSZ`` ignored so that a write past it fails with
``EFBIG`` as a write to a full disk fails with ``ENOSPC``). Each command first runs without the
limit (the previous output, and numba's cache of the kernels warm), then again under it onto
the same output: the old output is still whole, no temporary file is left, the inputs are
byte-identical.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from _cli import copy_sample, organized_pcd, snapshot

LIMIT_BYTES = 512  # every output below is larger: the sample's model, table, manifest, labels

pytestmark = pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")


def _full_disk() -> None:
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # inherited through exec: EFBIG, not a kill
    resource.setrlimit(resource.RLIMIT_FSIZE, (LIMIT_BYTES, LIMIT_BYTES))


def _cli(
    argv: list[object], cwd: Path, *, full: bool, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rgbd_rbf", *map(str, argv), "-q"],
        cwd=cwd, capture_output=True, text=True, timeout=300, env=env,
        preexec_fn=_full_disk if full else None,
    )  # fmt: skip


@pytest.fixture(scope="module")
def sample(tmp_path_factory) -> Path:
    return copy_sample(tmp_path_factory.mktemp("sample") / "sample")


@pytest.mark.parametrize(
    ("argv", "output"),
    [
        (["train", "{m}", "--preset", "paper", "--no-cache", "-o", "{out}/m.npz"], "m.npz"),
        (["features", "{m}", "--no-cache", "-o", "{out}/f.csv"], "f.csv"),
        (["manifest", "{d}", "--layout", "uw-objects", "-o", "{out}/rows.csv"], "rows.csv"),
        (["segment", "{pcd}", "-o", "{out}"], "frame.labels.png"),
    ],
    ids=["train", "features", "manifest", "segment"],
)
def test_a_full_disk_names_the_output_and_keeps_the_previous_one(tmp_path, sample, argv, output):
    out = tmp_path / "out"
    out.mkdir()
    pcd = organized_pcd(tmp_path / "frame.pcd")
    args = [a.format(m=sample, d=sample.parent, out=out, pcd=pcd) for a in argv]
    first = _cli(args, tmp_path, full=False)
    assert first.returncode == 0, first.stderr
    previous = snapshot(out)
    assert len(previous[out / output]) > LIMIT_BYTES
    inputs = snapshot(sample.parent, pcd)
    result = _cli(args, tmp_path, full=True)
    lines = [line for line in result.stderr.splitlines() if not line.startswith("rgbd-rbf: ")
             or line.startswith("rgbd-rbf: error: ")]  # fmt: skip
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr and len(lines) == 1, result.stderr
    assert lines[0].startswith(f"rgbd-rbf: error: {out}/"), lines[0]
    assert "not written (File too large); any previous file is unchanged" in lines[0]
    assert snapshot(out) == previous  # the old outputs whole, no temporary file beside them
    assert snapshot(sample.parent, pcd) == inputs


def test_a_full_disk_while_numba_compiles_fails_no_row(tmp_path, sample):
    """A cold numba cache cannot be saved either: the kernels still run, and no row is lost."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "RGBD_RBF_CACHE": str(tmp_path / "cache")}  # fmt: skip
    out = tmp_path / "f.csv"
    result = _cli(["features", sample, "--strict", "-o", out], tmp_path, full=True, env=env)
    assert result.returncode == 1, result.stderr
    assert result.stderr.strip() == (
        f"rgbd-rbf: error: {out}: not written (File too large); any previous file is unchanged"
    )
    assert not out.exists() and list(tmp_path.glob(".f.csv*")) == []
