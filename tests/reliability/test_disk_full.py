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
from collections.abc import Callable
from pathlib import Path

import pytest
from _cli import copy_sample, organized_pcd, small_model, snapshot

LIMIT_BYTES = 512  # every output below is larger: the sample's model, table, manifest, labels

pytestmark = pytest.mark.skipif(os.name != "posix", reason="RLIMIT_FSIZE is POSIX")


def _full_disk(limit: int) -> Callable[[], None]:
    def fill() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # inherited through exec: EFBIG, no kill
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return fill


def _cli(
    argv: list[object],
    cwd: Path,
    *,
    full: bool,
    env: dict[str, str] | None = None,
    limit: int = LIMIT_BYTES,
    timeout: float = 300,
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "rgbd_rbf", *map(str, argv), "-q"],
        cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env,
        preexec_fn=_full_disk(limit) if full else None,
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


@pytest.fixture
def frames(tmp_path) -> tuple[Path, Path]:
    """A folder of five organized frames and a model: what ``watch`` follows."""
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(5):
        organized_pcd(folder / f"frame_{k}.pcd")
    return folder, small_model(tmp_path / "m.npz")


def test_a_full_disk_while_recording_names_the_bag(tmp_path, frames):
    pytest.importorskip("rosbags")
    folder, model = frames
    inputs = snapshot(folder, model)
    bag = tmp_path / "detections"
    result = _cli(["watch", folder, "-m", model, "--record", bag], tmp_path, full=True)
    assert result.returncode == 1, result.stderr
    assert result.stderr.strip() == (
        f"rgbd-rbf: error: {bag}: cannot write the recording (File too large); the bag is "
        "incomplete"
    )
    assert snapshot(folder, model) == inputs


def test_a_full_disk_while_logging_to_rerun_names_the_file(tmp_path, frames):
    """The disk fills once the recording has begun. rerun's writer thread logs the failure
    too, in its own lines; ours names the file."""
    pytest.importorskip("rerun")
    from rgbd_rbf.viewer import PROBE_BYTES

    folder, model = frames
    inputs = snapshot(folder, model)
    rrd = tmp_path / "run.rrd"
    argv = ["watch", folder, "-m", model, "--rerun", rrd]
    result = _cli(argv, tmp_path, full=True, limit=2 * PROBE_BYTES)  # the whole run: ~70 kB
    assert result.returncode == 1, result.stderr
    assert "Traceback" not in result.stderr
    ours = [line for line in result.stderr.splitlines() if line.startswith("rgbd-rbf:")]
    assert ours == [f"rgbd-rbf: error: {rrd}: cannot write the Rerun recording (File-writer "
                    "thread shut down prematurely)"]  # fmt: skip
    assert snapshot(folder, model) == inputs


def test_an_already_full_disk_under_rerun_is_told_before_recording(tmp_path, frames):
    """rerun 0.47's ``save`` never returns when it fails within its first bytes; the folder's
    room is probed first, and an earlier recording there stays whole."""
    pytest.importorskip("rerun")
    folder, model = frames
    rrd = tmp_path / "run.rrd"
    rrd.write_bytes(b"an earlier recording")
    inputs = snapshot(folder, model)
    argv = ["watch", folder, "-m", model, "--rerun", rrd]
    result = _cli(argv, tmp_path, full=True, timeout=120)
    assert result.returncode == 1, result.stderr
    assert result.stderr.splitlines() == [
        f"rgbd-rbf: error: {rrd}: cannot write the Rerun recording (File too large)"
    ]
    assert rrd.read_bytes() == b"an earlier recording"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []
    assert snapshot(folder, model) == inputs
