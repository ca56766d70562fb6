"""Every CLI command given a missing, empty, corrupt or wrong-kind file: exit 2, one line.

The line names the file and the problem; never a traceback, never a hang (each case runs under
a 60 s alarm). Commands run in-process through ``rgbd_rbf.cli.main``.
"""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest
from fuzz import targets

from rgbd_rbf import RBFSetClassifier, save_model
from rgbd_rbf.cli import main
from rgbd_rbf.datasets import DEFAULT_SETTINGS

TESTS = Path(__file__).resolve().parents[1]
FRAME = TESTS / "data/images/frame_20121214T142255.814212_depth.tiff"
PCD = TESTS / "data/pcd/milk_color.pcd"
MANIFEST = TESTS.parent / "src/rgbd_rbf/datasets/sample/manifest.csv"

# (file kind, argv with {f} for the bad file, {model}, {out} for the others)
COMMANDS = [
    ("frame", ["segment", "{f}", "-o", "{out}"]),
    ("frame", ["segment", str(FRAME), "-o", "{out}", "--color", "{f}"]),
    ("intrinsics", ["segment", str(FRAME), "-o", "{out}", "--intrinsics", "{f}"]),
    ("frame", ["classify", "{model}", "{f}"]),
    ("model", ["classify", "{f}", str(PCD)]),
    ("dir", ["manifest", "{f}", "--layout", "mosd", "-o", "{out}/m.csv"]),
    ("manifest", ["features", "{f}", "-o", "{out}/f.csv", "--no-cache"]),
    ("manifest", ["train", "{f}", "-o", "{out}/m.npz", "--no-cache"]),
    ("model", ["train", str(MANIFEST), "-o", "{out}/m.npz", "--add", "{f}", "--no-cache"]),
    ("model", ["evaluate", "{f}", str(MANIFEST), "--no-cache"]),
    ("manifest", ["evaluate", "{model}", "{f}", "--no-cache"]),
    ("manifest", ["sweep", "{f}", "-o", "{out}/sweep", "--no-cache"]),
    ("source", ["watch", "{f}", "-m", "{model}"]),
    ("model", ["watch", "{out}", "-m", "{f}"]),
]
PROBLEMS = ["missing", "empty", "corrupt", "wrong-kind"]
SUFFIX = {"frame": ".pcd", "model": ".npz", "manifest": ".csv", "intrinsics": ".json",
          "dir": "", "source": ".bag"}  # fmt: skip


@pytest.fixture(scope="module")
def model_path(tmp_path_factory):
    x, y = targets.real_signatures()
    path = tmp_path_factory.mktemp("m") / "model.npz"
    return save_model(RBFSetClassifier().fit(x, y), path, settings=DEFAULT_SETTINGS)


def _bad_file(folder: Path, kind: str, problem: str, model: Path) -> Path:
    if problem == "wrong-kind":
        return {"frame": model, "model": PCD, "manifest": FRAME, "intrinsics": MANIFEST,
                "dir": PCD, "source": model}[kind]  # fmt: skip
    path = folder / f"{problem}{SUFFIX[kind]}"
    if problem == "empty":
        path.write_bytes(b"")
    elif problem == "corrupt":
        path.write_bytes(np.random.default_rng(0).integers(0, 256, 3000, np.uint8).tobytes())
    return path


def _hang(*_args):
    raise TimeoutError("the command ran for more than 60 s")


@pytest.mark.real
@pytest.mark.parametrize("problem", PROBLEMS)
@pytest.mark.parametrize(
    ("kind", "argv"),
    COMMANDS,
    ids=[f"{argv[0]}-{i}-{kind}" for i, (kind, argv) in enumerate(COMMANDS)],
)
def test_bad_file_gives_one_line_and_exit_code_2(tmp_path, capsys, model_path, kind, argv, problem):
    bad = _bad_file(tmp_path, kind, problem, model_path)
    args = [a.format(f=bad, model=model_path, out=tmp_path / "out") for a in argv]
    (tmp_path / "out").mkdir()
    previous = signal.signal(signal.SIGALRM, _hang)
    signal.alarm(60)
    try:
        code = main(args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert bad.name in lines[0], lines[0]
