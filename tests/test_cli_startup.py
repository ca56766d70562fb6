"""The command starts light: parsing arguments imports none of the heavy libraries.

Speed itself is measured in benchmarks/bench_startup.py, not here; this checks what the
subcommand-independent start imports, which decides `--help`, `--version` and usage errors,
and that `classify` reads its model without scikit-learn
(`rgbd_rbf.models.persistence.load_predictor`).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import rgbd_rbf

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


# what classifying one frame or object needs none of (scikit-learn and what it pulls in:
# joblib, SciPy's stats; the extras); SciPy itself is left out: numba imports it, and
# plyfile (under a millisecond) is the PLY reader's
NOT_TO_CLASSIFY = ("sklearn", "scipy.stats", "joblib", "dask", "matplotlib", "tqdm", "rosbags",
                   "lzf", "pandas")  # fmt: skip
_DATA = Path(__file__).parent / "data"
_DESK = Path(rgbd_rbf.__file__).parent / "datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"


@pytest.fixture(scope="module")
def model(tmp_path_factory) -> str:
    """The shipped format-3 robust model, saved again with its signature settings."""
    from rgbd_rbf import load_model, save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    path = tmp_path_factory.mktemp("model") / "robust.npz"
    save_model(load_model(_DATA / "models/robust_v3.npz"), path, settings=DEFAULT_SETTINGS)
    return str(path)


def _loaded_by(argv: list[str]) -> list[str]:
    code = (
        "import sys\nfrom rgbd_rbf.cli import main\n"
        f"assert main({argv!r}) == 0\n"
        f"print(' '.join(m for m in {NOT_TO_CLASSIFY!r} if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=600
    )
    return done.stdout.splitlines()[-1].split()


@pytest.mark.parametrize(
    "inputs",
    [
        [str(_DESK / "desk_1_25_depth.png"), "--color", str(_DESK / "desk_1_25.png"),
         "--intrinsics", "uw"],
        [str(_DATA / "pcd/cap_1_2_61.pcd")],  # ascii (milk_color.pcd's compression needs lzf)
    ],
    ids=["frame", "object"],
)  # fmt: skip
def test_classify_imports_no_scikit_learn(inputs, model):
    assert _loaded_by(["classify", model, *inputs, "--json"]) == []


def test_the_classify_probe_sees_scikit_learn(model):
    # evaluate needs the estimator: the probe must report what it loads
    manifest = Path(rgbd_rbf.__file__).parent / "datasets/sample/manifest.csv"
    argv = ["evaluate", model, str(manifest), "--no-cache", "-q"]
    assert "sklearn" in _loaded_by(argv)
