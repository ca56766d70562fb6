"""The compiled kernels, built for real: the same answers as numba's, without importing numba.

One module is built (by the CLI itself in the background after a first command, about 40 s)
into a temporary cache folder; every
command then runs twice in fresh processes, once with it and once just in time
(``RGBD_RBF_KERNELS=jit``), on real frames: their outputs must be byte-identical, and the
compiled run must not have imported numba. Needs a C compiler (skipped, saying so, without).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

import rgbd_rbf
from rgbd_rbf._runtime.autocompile import _can_build

pytestmark = [pytest.mark.slow, pytest.mark.real]

DATA = Path(__file__).parents[1] / "data"
SAMPLE = Path(rgbd_rbf.__file__).parent / "datasets/sample"
DESK = SAMPLE / "uw-scenes-v1/rgbd-dataset/desk/desk_1"

# run CLI commands in one process, then say whether numba was imported
_RUNNER = """
import json, sys
from rgbd_rbf.cli import main
codes = [main(argv) for argv in json.loads(sys.argv[1])]
print(json.dumps({"codes": codes, "numba": "numba" in sys.modules}))
"""


# every model kind the tests ship: robust (novelty, calibration), paper (plain networks),
# class-wise automatic σ; they reach different kernels
MODEL_KINDS = ("robust", "paper", "class_auto")


@pytest.fixture(scope="module")
def models(tmp_path_factory) -> dict[str, str]:
    """The shipped format-3 models, saved again with their signature settings (the default)."""
    from rgbd_rbf import load_model, save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS

    folder = tmp_path_factory.mktemp("models")
    paths = {}
    for name in MODEL_KINDS:
        path = folder / f"{name}.npz"
        save_model(load_model(DATA / f"models/{name}_v3.npz"), path, settings=DEFAULT_SETTINGS)
        paths[name] = str(path)
    return paths


@pytest.fixture(scope="module")
def cache(tmp_path_factory, models) -> Path:
    """A cache folder whose module the CLI built by itself, in the background."""
    if not _can_build():  # the CLI's own test: setuptools and the C compiler Python names
        pytest.skip("no C compiler or setuptools: `rgbd-rbf compile` cannot build here")
    folder = tmp_path_factory.mktemp("kernel-cache")
    argv = [["classify", models["robust"], str(DATA / "pcd/milk_color.pcd")]]
    first = _run(folder, "auto", argv)
    assert first["codes"] == [0] and first["numba"] is True
    assert "compiling the kernels in the background" in first["stderr"]
    deadline = time.monotonic() + 600
    while (folder / "kernels/.building").exists() and time.monotonic() < deadline:
        time.sleep(1)
    assert not (folder / "kernels/.building").exists(), "the background build did not end"
    assert not (folder / "kernels/last-build-error.txt").exists()
    again = _run(folder, "auto", argv)  # the second command runs the compiled kernels
    assert again["numba"] is False and "background" not in again["stderr"]
    assert again["stdout"] == first["stdout"]
    return folder


def _run(cache: Path, mode: str, commands: list[list[str]]) -> dict:
    env = {**os.environ, "RGBD_RBF_CACHE": str(cache), "RGBD_RBF_KERNELS": mode}
    done = subprocess.run(
        [sys.executable, "-c", _RUNNER, json.dumps(commands)],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.splitlines()[-1])
    result["stdout"] = "\n".join(done.stdout.splitlines()[:-1])
    result["stderr"] = done.stderr
    return result


def test_compile_check_and_a_second_compile_find_it_up_to_date(cache):
    result = _run(cache, "manual", [["compile", "--check"], ["compile", "-q"]])
    assert result["codes"] == [0, 0]
    assert result["stdout"].count("up to date") == 2


def _frames(shared: Path | None) -> list[str]:
    frames = [str(DATA / "pcd/milk_color.pcd")]
    if shared is not None:
        frames += [str(shared / "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd")]
        frames += [str(shared / f"osd-mosd-pcl/test/test{n}.pcd") for n in (1, 13, 35)]
        frames += [str(shared / f"osd-mosd-pcl/learn/learn{n}.pcd") for n in (20, 28)]
    return frames


@pytest.fixture(scope="module")
def shared(shared_data_if_present) -> Path | None:
    return shared_data_if_present


def _both(cache: Path, commands: list[list[str]]) -> tuple[dict, dict]:
    return _run(cache, "manual", commands), _run(cache, "jit", commands)


def test_classify_answers_the_same_without_numba(cache, shared, models):
    frame = [str(DESK / "desk_1_25_depth.png"), "--color", str(DESK / "desk_1_25.png")]
    commands = []
    for model in models.values():
        commands.append(["classify", model, *frame, "--intrinsics", "uw", "--json"])
        commands.append(["classify", model, *_frames(shared), "--json"])
    compiled, jit = _both(cache, commands)
    assert compiled["codes"] == jit["codes"] == [0] * len(commands)
    assert compiled["stdout"] == jit["stdout"] and compiled["stdout"].count("labels") > 20
    assert compiled["numba"] is False and jit["numba"] is True


def test_segment_and_watch_write_the_same_without_numba(cache, shared, tmp_path, models):
    frames = _frames(shared)[1:]  # the organized ones: segment refuses a cloud without rows
    if not frames:
        pytest.skip("needs the organized frames of the real captures in ../shared/data")
    folder = tmp_path / "frames"
    folder.mkdir()
    for i, frame in enumerate(frames):
        (folder / f"{i:03d}.pcd").symlink_to(frame)
    model = models["paper"]  # the paper's networks: what the soak's model is
    outputs = {}
    for mode in ("manual", "jit"):
        out = tmp_path / mode
        commands = [
            ["segment", *frames, "-o", str(out / "convexity"), "-q"],
            ["segment", *frames, "--mode", "depth-gap", "-o", str(out / "gap"), "-q"],
            ["watch", str(folder), "--model", model, "--json", "-q"],
        ]
        outputs[mode] = _run(cache, mode, commands)
        assert outputs[mode]["codes"] == [0, 0, 0]
        text = outputs[mode]["stdout"].replace(str(out), "OUT")
        # watch's summary times itself: the one part that may differ
        outputs[mode]["stdout"] = re.sub(r'"(seconds|fps|fps_after_first)": [0-9.]+', "", text)
    assert outputs["manual"]["numba"] is False and outputs["jit"]["numba"] is True
    assert outputs["manual"]["stdout"] == outputs["jit"]["stdout"]
    compiled = tmp_path / "manual"
    files = sorted(p.relative_to(compiled) for p in compiled.rglob("*.*"))
    assert len(files) >= 2 * len(frames)
    for rel in files:
        assert (compiled / rel).read_bytes() == (tmp_path / "jit" / rel).read_bytes(), rel


def test_training_gives_the_same_model(cache, tmp_path):
    import numpy as np

    manifest = str(SAMPLE / "manifest.csv")
    models = {}
    for mode in ("manual", "jit"):
        models[mode] = tmp_path / f"{mode}.npz"
        commands = [["train", manifest, "-o", str(models[mode]), "-q", "--no-cache"]]
        assert _run(cache, mode, commands)["codes"] == [0]
    with np.load(models["manual"]) as a, np.load(models["jit"]) as b:
        assert a.files == b.files and sum(k.startswith("centers_") for k in a.files) > 10
        for key in a.files:  # every array, the header's JSON bytes included
            assert np.array_equal(a[key], b[key]), key


_FALLBACK = """
import sys
import numpy as np
from rgbd_rbf._runtime.kernels import kernels_compiled
from rgbd_rbf.geometry.camera import _backproject_kernel
assert kernels_compiled() and "numba" not in sys.modules
depth = np.full((2, 3), 2.0)  # float64: not the declared float32, so numba runs it
out = np.zeros((2, 3, 3), np.float64)
_backproject_kernel(depth, np.arange(2.0), np.arange(3.0), out)  # rows, cols
print("numba" in sys.modules, not kernels_compiled(), out[1, 2].tolist())
"""


def test_a_call_with_other_types_runs_numba_as_without_the_module(cache):
    env = {**os.environ, "RGBD_RBF_CACHE": str(cache), "RGBD_RBF_KERNELS": "manual"}
    done = subprocess.run(
        [sys.executable, "-c", _FALLBACK], capture_output=True, text=True, env=env, check=True
    )
    started, switched, point = done.stdout.split(maxsplit=2)
    assert started == switched == "True"
    assert json.loads(point) == [4.0, 2.0, 2.0]


@pytest.mark.parametrize("damage", ["truncated", "no digest"])
def test_a_damaged_module_is_skipped_with_a_warning(cache, tmp_path, damage, models):
    damaged = tmp_path / "damaged"
    shutil.copytree(cache, damaged)
    built = next((damaged / "kernels").glob("_rgbd_rbf_kernels_*.so"))
    if damage == "truncated":  # loading it would be a crash (SIGBUS), not an ImportError
        built.write_bytes(built.read_bytes()[:4096])
    else:
        next((damaged / "kernels").glob("*.digest")).unlink()
    argv = [["classify", models["robust"], str(DATA / "pcd/milk_color.pcd")]]
    result = _run(damaged, "manual", [*argv, ["compile", "--check"]])
    assert result["codes"] == [0, 1] and result["numba"] is True
    assert "compiled kernels not loaded" in result["stderr"] and built.name in result["stderr"]
    assert result["stdout"].splitlines()[:-1] == _run(cache, "manual", argv)["stdout"].splitlines()
    if damage == "truncated":  # `compile` rebuilds a damaged module without --force
        rebuilt = _run(damaged, "manual", [["compile", "-q"], ["compile", "--check"]])
        assert rebuilt["codes"] == [0, 0] and "compiled in" in rebuilt["stdout"]
