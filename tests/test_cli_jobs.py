"""The command line is a thin layer over one library call per job.

``rgbd-rbf train``'s path through the code is measured as in the issue that asked for it: a
profile hook (`sys.setprofile`) records, while ``main(["train", …])`` runs, every call made
*from* the command's function (``cli.models.cmd_train``) or *from* the library's job function
(``rgbd_rbf.models.training.train``), and collects the project modules of the called functions,
plus the modules of those two functions themselves. Calls into the standard library and other
packages are not counted; calls deeper down (what ``compute_features`` or ``fit`` call) belong
to the functions called and are not counted either. At most five modules: the command, the
job, and the few things the job is made of (signatures of a split, a fit, the trained model).

Every ``cmd_*`` of the CLI parses, calls one library function and prints: at most 15 lines
(its body, docstring aside).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

import rgbd_rbf
from rgbd_rbf.cli import main
from rgbd_rbf.datasets import sample_path

CLI = Path(rgbd_rbf.__file__).parent / "cli"
MAX_CMD_LINES = 15
JOBS = {("rgbd_rbf.cli.models", "cmd_train"), ("rgbd_rbf.models.training", "train")}


def _modules_entered(argv: list[str]) -> set[str]:
    entered: set[str] = set()

    def hook(frame, event, arg):
        if event != "call" or frame.f_back is None:
            return
        caller = frame.f_back
        key = (caller.f_globals.get("__name__", ""), caller.f_code.co_name)
        if key not in JOBS:
            return
        entered.add(key[0])
        module = frame.f_globals.get("__name__", "")
        if module.split(".")[0] == "rgbd_rbf":
            entered.add(module)

    sys.setprofile(hook)
    try:
        code = main(argv)
    finally:
        sys.setprofile(None)
    assert code == 0
    return entered


@pytest.mark.real
def test_train_enters_at_most_five_modules(tmp_path, monkeypatch):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path / "cache"))
    manifest = str(sample_path() / "manifest.csv")
    entered = _modules_entered(["train", manifest, "-o", str(tmp_path / "m.npz"), "-q"])
    assert {"rgbd_rbf.cli.models", "rgbd_rbf.models.training"} <= entered
    assert len(entered) <= 5, sorted(entered)
    # the CLI's shared helpers are not part of the path: no return to cli/_common or cli/scale
    assert not {m for m in entered if m.startswith("rgbd_rbf.cli.") and m != "rgbd_rbf.cli.models"}


def test_the_trace_sees_a_module_it_should(tmp_path, monkeypatch):
    # the hook is not blind: the same trace of a failing train names the job's module
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path / "cache"))
    manifest = tmp_path / "m.csv"
    manifest.write_text("path,label,split\n")
    entered: set[str] = set()

    def hook(frame, event, arg):
        caller = frame.f_back
        if event == "call" and caller is not None and caller.f_code.co_name == "cmd_train":
            entered.add(frame.f_globals.get("__name__", ""))

    sys.setprofile(hook)
    try:
        main(["train", str(manifest), "-o", str(tmp_path / "x.npz"), "-q"])
    finally:
        sys.setprofile(None)
    assert "rgbd_rbf.models.training" in entered


def _commands() -> list[tuple[str, str, int]]:
    """``(module file, function, body lines)`` of every ``cmd_*`` of the CLI."""
    found = []
    for path in sorted(CLI.glob("*.py")):
        for node in ast.parse(path.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.FunctionDef) and node.name.startswith("cmd_"):
                body = node.body[1:] if ast.get_docstring(node) else node.body
                found.append((path.name, node.name, body[-1].end_lineno - body[0].lineno + 1))
    return found


def test_every_cmd_is_at_most_15_lines():
    commands = _commands()
    assert len(commands) >= 10  # the parser's subcommands: the scan finds them
    too_long = {f"{f}:{name}": n for f, name, n in commands if n > MAX_CMD_LINES}
    assert too_long == {}
