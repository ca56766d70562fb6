"""Every subcommand, driven with generated bad arguments and files (hypothesis).

For any command line the grammar below produces — real files, the same files truncated, bit-
flipped, emptied or replaced by random bytes, folders, named pipes, missing paths, an output
pointed at an input, numbers out of range, text with newlines — ``rgbd-rbf`` must end with
exit code 0, 1, 2 or 130, no traceback, within the alarm, every file that existed before
byte-identical afterwards; a failure says so in exactly one stderr line besides notes
(``rgbd-rbf: note: …``), a success prints no error line (stderr may hold its own report:
``stream``'s stage times, skipped manifest rows).

The suite runs ``RGBD_RBF_PROPERTY_EXAMPLES`` examples of each subcommand (default 3,
derandomized: the same ones each run); a longer search on demand::

    RGBD_RBF_PROPERTY_EXAMPLES=100 RGBD_RBF_PROPERTY_RANDOM=1 RGBD_RBF_PROPERTY_LOG=run.tsv \\
        .venv/bin/python -m pytest tests/reliability/test_cli_properties.py -q
"""

from __future__ import annotations

import csv
import os
import shutil
import signal
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from _cli import SAMPLE, organized_pcd, scene_xyz, small_model
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rgbd_rbf.cli import main

EXAMPLES = int(os.environ.get("RGBD_RBF_PROPERTY_EXAMPLES", "3"))  # per subcommand
SEARCH = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=not os.environ.get("RGBD_RBF_PROPERTY_RANDOM"),
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
ALARM_S = 300
LOG = os.environ.get("RGBD_RBF_PROPERTY_LOG")  # one line per example: exit code, command
EXIT_CODES = {0, 1, 2, 130}

# ------------------------------------------------------------------------------ real inputs

H, W = 48, 64


def _crop_manifest(path: Path, n: int) -> Path:
    """A manifest of ``n`` real UW crops of the shipped sample (absolute paths)."""
    with (SAMPLE / "manifest.csv").open(newline="") as handle:
        rows = [r for r in csv.DictReader(handle) if r["path"].endswith("_crop.png")]
    picked = rows[:: max(1, len(rows) // n)][:n]
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({**r, "path": str(SAMPLE / r["path"])} for r in picked)
    return path


@pytest.fixture(scope="module")
def originals(tmp_path_factory) -> dict[str, Path]:
    """One valid file of every kind the subcommands read (small, so that runs stay short)."""
    from PIL import Image

    folder = tmp_path_factory.mktemp("originals")
    depth = (scene_xyz(H, W)[..., 2] * 1000).astype(np.uint16)
    Image.fromarray(depth).save(folder / "depth.png")
    Image.fromarray(np.full((H, W, 3), 120, np.uint8)).save(folder / "colour.png")
    files = {
        "model": small_model(folder / "model.npz"),
        "frame": organized_pcd(folder / "frame.pcd", scene_xyz(H, W)),
        "blank": organized_pcd(folder / "blank.pcd", np.full((H, W, 3), np.nan, np.float32)),
        "depth": folder / "depth.png",
        "colour": folder / "colour.png",
        "manifest": _crop_manifest(folder / "manifest.csv", 12),
        "intrinsics": folder / "cam.json",
    }
    files["intrinsics"].write_text('{"fx": 52.5, "fy": 52.5, "cx": 31.5, "cy": 23.5}')
    try:
        from _bag_writer import RawFrame, write_bag

        frames = [RawFrame(0, depth, np.full((H, W, 3), 120, np.uint8))]
        files["bag"] = write_bag(folder / "rec.bag", frames, camera_k=(52.5, 52.5, 31.5, 23.5))
    except ImportError:  # rosbags missing: bags are then random bytes only
        pass
    return files


# ------------------------------------------------------------------------------ the grammar
#
# A slot's kind says what a user would put there; the strategy draws a value of that kind,
# good or bad. File values are recipes, made in the example's own folder by `_Files.make`.

SUFFIX = {"model": ".npz", "frame": ".pcd", "blank": ".pcd", "depth": ".png", "colour": ".png",
          "manifest": ".csv", "intrinsics": ".json", "bag": ".bag"}  # fmt: skip
DAMAGES = ["intact", "intact", "truncated", "flipped", "empty", "random", "missing",
           "folder", "fifo", "other-kind", "same-as-other"]  # fmt: skip


def file_slot(kind: str) -> st.SearchStrategy[tuple[str, ...]]:
    return st.tuples(
        st.just("file"), st.just(kind), st.sampled_from(DAMAGES), st.integers(0, 2**16)
    )


def out_slot(kind: str) -> st.SearchStrategy[tuple[str, ...]]:
    """An output: a new path (mostly), an input's path, an existing folder or file."""
    where = st.sampled_from(["new", "new", "new", "input", "folder", "file", "fifo", "nested"])
    return st.tuples(st.just("out"), st.just(kind), where, st.integers(0, 2**16))


NUMBERS = st.one_of(
    st.sampled_from(["0", "-1", "1", "2", "0.02", "1e300", "-1e300", "inf", "nan", "1e-308"]),
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.text(max_size=6),
)
TEXT = st.one_of(
    st.sampled_from(["", "mm", "m", "16UC1", "train", "test", "a\nb", "\u202e", "-1"]),
    st.text(max_size=8),
)


def choice(*values: str) -> st.SearchStrategy[str]:
    return st.one_of(st.sampled_from(values), TEXT)


FRAME_OPTIONS = {
    "--color": file_slot("colour"),
    "--intrinsics": st.one_of(file_slot("intrinsics"), choice("kinect_v1", "uw")),
    "--depth-encoding": choice("mm", "m", "tum"),
    "--max-gap": NUMBERS,
    "--min-size": NUMBERS,
    "--keep-plane": st.just(None),
    "--mode": choice("convexity", "depth-gap"),
}
REGION_OPTIONS = {k: FRAME_OPTIONS[k] for k in ("--max-gap", "--min-size", "--mode")}
FEATURE_OPTIONS = {"--paper-features": st.just(None), "--no-cache": st.just(None),
                   "--strict": st.just(None)}  # fmt: skip
SCALE_OPTIONS = {"--workers": st.one_of(st.sampled_from(["1", "2", "-1", "100000"]), NUMBERS)}
FRAMES = st.sampled_from(["frame", "blank", "depth", "model", "manifest"])
ANY_FRAME = FRAMES.flatmap(file_slot)

# subcommand → (positional slots, option slots); a positional list is nargs="+"
GRAMMAR: dict[str, tuple[list[object], dict[str, st.SearchStrategy[object]]]] = {
    "segment": (
        [st.lists(ANY_FRAME, min_size=1, max_size=3)],
        {"-o": out_slot("dir"), **FRAME_OPTIONS},
    ),
    "classify": (
        [file_slot("model"), st.lists(ANY_FRAME, min_size=1, max_size=3)],
        {"--json": st.just(None), **FRAME_OPTIONS},
    ),
    "manifest": (
        [st.sampled_from(["manifest", "frame", "model"]).flatmap(file_slot)],
        {
            "--layout": choice("mosd", "uw-objects", "uw-pcd", "uw-scenes-v1", "all"),
            "-o": out_slot("file"),
            "--split-rule": choice("default", "extrapolate", "random"),
            "--seed": NUMBERS,
        },
    ),
    "features": (
        [file_slot("manifest")],
        {"-o": out_slot("file"), **FEATURE_OPTIONS, **SCALE_OPTIONS},
    ),
    "train": (
        [file_slot("manifest")],
        {
            "-o": out_slot("file"),
            "--split": choice("train", "test"),
            "--preset": choice("robust", "paper"),
            "--coverage": st.one_of(NUMBERS, st.just("none")),
            "--sigma-coef": NUMBERS,
            "--add": file_slot("model"),
            **FEATURE_OPTIONS,
            **SCALE_OPTIONS,
        },
    ),
    "evaluate": (
        [file_slot("model"), file_slot("manifest")],
        {
            "--split": choice("train", "test"),
            "--json": st.just(None),
            "--fuse-views": NUMBERS,
            "--fusion-rule": choice("intersection", "product", "mean"),
            "--fallback": choice("union", "majority", "best-score", "empty"),
            **FEATURE_OPTIONS,
        },
    ),
    "sweep": (
        [file_slot("manifest")],
        {
            "-o": out_slot("dir"),
            "--coef-num": st.sampled_from(["0", "-3", "x", "1e9", "2"]),
            "--no-cache": st.just(None),
        },
    ),
    "demo": ([], {"--output": out_slot("taken")}),  # only outputs it cannot write: no long runs
    "stream": (
        [file_slot("model"), st.lists(ANY_FRAME, min_size=1, max_size=3)],
        {"--json": st.just(None), **REGION_OPTIONS},
    ),
    "watch": (
        [
            st.lists(
                st.one_of(st.just(("folder-of-frames",)), file_slot("bag")), min_size=1, max_size=2
            )
        ],
        {
            "-m": file_slot("model"),
            "--json": st.just(None),
            "--tolerance": NUMBERS,
            "--gate": NUMBERS,
            "--max-missed": NUMBERS,
            "--limit": NUMBERS,
            "--fusion-rule": choice("intersection", "mean"),
            "--record": out_slot("new"),
            "--rerun": out_slot("file"),
            **REGION_OPTIONS,
        },
    ),
    "compile": ([], {"--check": st.just(None)}),
}
REQUIRED = {
    "segment": ["-o"],
    "manifest": ["--layout", "-o"],
    "features": ["-o"],
    "train": ["-o"],
    "sweep": ["-o", "--coef-num"],
    "watch": ["-m"],
    "compile": ["--check"],
}  # fmt: skip  (a build takes minutes)


# ------------------------------------------------------------------------------ making files


class _Files:
    """The example's folder: its inputs (made from recipes) and where outputs may go."""

    def __init__(self, root: Path, originals: dict[str, Path]) -> None:
        self.inputs, self.outputs = root / "inputs", root / "outputs"
        self.inputs.mkdir()
        self.outputs.mkdir()
        self.originals = originals
        self.made: list[Path] = []
        self.count = 0

    def _fresh(self, suffix: str, folder: Path | None = None) -> Path:
        self.count += 1
        return (folder or self.inputs) / f"in{self.count}{suffix}"

    def make(self, recipe: tuple[object, ...]) -> str:
        if recipe[0] == "folder-of-frames":
            return str(self._frame_folder())
        if recipe[0] == "out":
            return str(self._output(*recipe[1:]))  # type: ignore[arg-type]
        _, kind, damage, seed = recipe
        return str(self._input(str(kind), str(damage), int(seed)))  # type: ignore[call-overload]

    def _input(self, kind: str, damage: str, seed: int) -> Path:
        rng = np.random.default_rng(seed)
        original = self.originals.get(kind)
        if damage == "same-as-other" and self.made:
            return self.made[seed % len(self.made)]
        path = self._fresh(SUFFIX.get(kind, ""))
        if damage == "missing":
            return path
        if damage == "folder":
            path.mkdir()
        elif damage == "fifo":
            os.mkfifo(path)
        elif original is None or damage == "random":
            path.write_bytes(rng.integers(0, 256, int(rng.integers(1, 4000)), np.uint8).tobytes())
        elif damage == "other-kind":
            others = [p for k, p in self.originals.items() if k != kind and p.is_file()]
            shutil.copyfile(others[seed % len(others)], path)
        else:
            data = bytearray(original.read_bytes())
            if damage == "truncated":
                data = data[: int(rng.integers(0, max(1, len(data))))]
            elif damage == "flipped":
                for i in rng.integers(0, len(data), size=int(rng.integers(1, 8))):
                    data[i] ^= 1 << int(rng.integers(0, 8))
            elif damage == "empty":
                data = bytearray()
            path.write_bytes(bytes(data))
        self.made.append(path)
        return path

    def _frame_folder(self) -> Path:
        folder = self._fresh("")
        folder.mkdir()
        shutil.copy(self.originals["frame"], folder / "a_0.pcd")
        shutil.copy(self.originals["blank"], folder / "a_1.pcd")
        return folder

    def _output(self, kind: str, where: str, seed: int) -> Path:
        if where == "input" and self.made:
            return self.made[seed % len(self.made)]
        path = self._fresh({"file": ".npz", "dir": "", "new": "", "taken": ""}[kind], self.outputs)
        if kind == "taken":  # demo: an output it cannot write (a file, a pipe), never a run
            os.mkfifo(path) if seed % 2 else path.write_text("an existing file")
        elif where == "folder":
            path.mkdir()
            (path / "keep.txt").write_text("an existing file in an existing folder")
        elif where == "file":
            path.write_text("an existing file")
        elif where == "fifo":
            os.mkfifo(path)
        elif where == "nested":
            return path / "deeper" / "out"
        return path


def _argv(draw: Callable[..., object], command: str) -> list[object]:
    """Draw one command line of ``command``: its positionals, then some of its options."""
    positionals, options = GRAMMAR[command]
    argv: list[object] = [command]
    for slot in positionals:
        value = draw(slot)
        argv.extend(value if isinstance(value, list) else [value])
    names = sorted(options)
    chosen = set(REQUIRED.get(command, [])) | set(draw(st.sets(st.sampled_from(names or [""]))))
    for name in sorted(chosen & set(names)):
        value = draw(options[name])
        argv.extend([name] if value is None else [name, value])
    return [*argv, "-q"]


# ------------------------------------------------------------------------------ the property


class _TooLong(BaseException):
    """A command ran past the alarm (a BaseException: no handler of the CLI may catch it)."""


def _too_long(*_args: object) -> None:
    raise _TooLong(f"ran for more than {ALARM_S} s")


def _snapshot(folder: Path) -> dict[Path, bytes]:
    files = [p for p in folder.rglob("*") if p.is_file() and not p.is_symlink()]
    return {p: p.read_bytes() for p in files}


@pytest.mark.parametrize("command", sorted(GRAMMAR))
@SEARCH
@given(data=st.data())
def test_every_command_line_ends_cleanly(originals, capsys, monkeypatch, data, command):
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        monkeypatch.setenv("RGBD_RBF_CACHE", str(root / "cache"))
        files = _Files(root, originals)
        argv = [files.make(a) if isinstance(a, tuple) else a for a in _argv(data.draw, command)]
        before = _snapshot(files.inputs)
        code, err = _run([str(a) for a in argv], capsys)
        after = {p: (p.read_bytes() if p.is_file() else b"<gone>") for p in before}
    if LOG:
        with open(LOG, "a", encoding="utf-8") as log:
            log.write(f"{code}\t{command}\t{err.strip()[:200]!r}\n")
    lines = [line for line in err.splitlines() if line.strip()]
    told = [line for line in lines if not line.startswith("rgbd-rbf: note: ")]
    shown = f"argv={argv!r}\nexit={code}\nstderr={err}"
    assert code in EXIT_CODES, shown
    assert "Traceback" not in err and "Exception ignored" not in err, shown
    if code == 0 or command == "compile":  # compile --check: exit 1 = "not compiled", stdout
        assert not any(line.startswith("rgbd-rbf: error") for line in lines), shown
    else:  # one line: what went wrong, naming the file or option
        assert len(told) == 1 and told[0].startswith("rgbd-rbf: "), shown
    assert after == before, shown  # no input touched


def _run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    capsys.readouterr()
    previous = signal.signal(signal.SIGALRM, _too_long)
    signal.alarm(ALARM_S)
    try:
        code = main(argv)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return code, capsys.readouterr().err
