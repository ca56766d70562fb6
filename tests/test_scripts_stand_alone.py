"""Benchmark scripts stand alone: each imports the package's public API, never a sibling.

A figure one script writes must not depend on another script's code (which its own rule
never stated); code two scripts share lives in the package, tested. Neither may a script
reach the package through ``sys.path`` instead of the installed distribution.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "benchmarks").glob("*.py"))


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module.split(".")[0])
    return found


def test_there_are_scripts_to_check():
    assert len(SCRIPTS) >= 20


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_a_benchmark_imports_no_sibling_script(script):
    siblings = {p.stem for p in SCRIPTS} - {script.stem}
    assert not _imported_modules(script) & siblings


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_a_benchmark_does_not_edit_sys_path(script):
    assert "sys.path.insert" not in script.read_text(encoding="utf-8")


def test_the_check_sees_a_sibling_import(tmp_path):
    script = tmp_path / "b.py"
    script.write_text("from select_robust import pick\nimport rgbd_rbf.datasets\n")
    assert _imported_modules(script) == {"select_robust", "rgbd_rbf"}
