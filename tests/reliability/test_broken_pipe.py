"""``rgbd-rbf ... | head``: a reader that leaves early ends the command quietly."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from rgbd_rbf.datasets import sample_path


def test_a_closed_output_pipe_ends_quietly(tmp_path: Path) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader is gone before the first line: every write fails
    try:
        done = subprocess.run(
            [sys.executable, "-m", "rgbd_rbf", "manifest", str(sample_path()),
             "--layout", "uw-objects", "-o", str(tmp_path / "m.csv"), "-q"],
            stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=120,
            env={**os.environ, "RGBD_RBF_KERNELS": "manual"},
        )  # fmt: skip
    finally:
        os.close(write_end)
    assert done.returncode == 1
    assert done.stderr == ""  # no error line, no traceback, no "Exception ignored"
    assert (tmp_path / "m.csv").is_file()  # the work was done; only its report went unread
