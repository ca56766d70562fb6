"""The suite's own rules: a missing ``../shared/data`` fails on CI and skips elsewhere."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

NEEDS_SHARED = """
def test_needs(shared_data):
    assert shared_data.is_dir()

def test_runs_without(shared_data_if_present):
    assert shared_data_if_present is None
"""


def _run(tmp_path: Path, ci: str | None) -> str:
    project = tmp_path / "project"  # no ../shared/data beside it
    (project / "tests").mkdir(parents=True)
    shutil.copy(TESTS / "conftest.py", project / "tests" / "conftest.py")
    (project / "tests" / "test_x.py").write_text(NEEDS_SHARED)
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci is not None:
        env["CI"] = ci
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", "tests"],
        cwd=project,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    return result.stdout


@pytest.mark.slow
def test_missing_shared_data_skips_away_from_ci_and_fails_on_ci(tmp_path):
    away = _run(tmp_path / "away", None)
    assert "1 passed, 1 skipped" in away and "real captures not found" in away
    on_ci = _run(tmp_path / "ci", "1")
    assert "2 errors" in on_ci  # a failing fixture: both tests error, none passes
    assert "on CI the folder must exist" in on_ci
    assert "1 passed, 1 skipped" in _run(tmp_path / "ci-off", "false")
