"""The command starts light: parsing arguments imports none of the heavy libraries (issue 15).

Speed itself is measured in benchmarks/bench_startup.py, not here; this checks what the
subcommand-independent start imports, which decides `--help`, `--version` and usage errors.
"""

from __future__ import annotations

import subprocess
import sys

HEAVY = ("numpy", "scipy", "sklearn", "numba", "PIL", "plyfile", "tqdm", "rosbags", "lzf")


def _imported_after(code: str) -> list[str]:
    probe = f"import sys\n{code}\nprint(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    return done.stdout.split()


def test_building_the_parser_imports_no_heavy_library():
    assert _imported_after("from rgbd_rbf.cli import build_parser; build_parser()") == []


def test_a_usage_error_imports_no_heavy_library():
    code = "from rgbd_rbf.cli import main; assert main(['classify']) == 2"
    assert _imported_after(code) == []


def test_the_probe_sees_a_heavy_import():
    assert _imported_after("import numpy") == ["numpy"]
