"""Smoke run of every fuzz target: its real-file seeds plus seeded random mutations.

The long coverage-guided runs are ``python fuzz/run.py all --inputs 1000000`` (RELIABILITY.md);
this only checks, in a few seconds, that no seed or cheap mutation makes a reader raise anything
but the project's documented errors (warnings are errors here, as everywhere in the suite).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from fuzz import run, targets

FUZZ = Path(__file__).resolve().parents[2] / "fuzz"

MUTATIONS = 250


@pytest.mark.real
@pytest.mark.parametrize("name", sorted(targets.TARGETS))
def test_target_survives_seeds_and_mutations(name):
    stats = run.smoke(name, MUTATIONS, seed=20261212)
    assert stats["inputs"] > MUTATIONS


@pytest.mark.parametrize("name", sorted(targets.TARGETS))
def test_target_survives_trivial_inputs(name):
    target = targets.TARGETS[name]()
    for data in (b"", b"\x00", b"\xff" * 64, b"ply\n", b"VERSION 0.7\n", b"PK\x03\x04"):
        target.one_input(data)


def test_target_lets_undocumented_errors_escape(monkeypatch):
    """A crash must reach the fuzzer: the harness does not swallow foreign exceptions."""
    import rgbd_rbf.io

    def broken(*args, **kwargs):
        raise ZeroDivisionError("planted")

    monkeypatch.setattr(rgbd_rbf.io, "read_pcd", broken)
    target = targets.TARGETS["pcd"]()
    with pytest.raises(ZeroDivisionError, match="planted"):
        target.one_input(b"VERSION 0.7\n")


def test_smoke_reports_the_crashing_input(monkeypatch):
    import rgbd_rbf.io

    def broken(*args, **kwargs):
        raise KeyError("planted")

    monkeypatch.setattr(rgbd_rbf.io, "read_ply", broken)
    with pytest.raises(AssertionError, match=r"fuzz target 'ply' crashed on input 0 .*KeyError"):
        run.smoke("ply", 1)


CRASHERS = Path(__file__).resolve().parent / "crashers"
# inputs that still crash, in code this module does not own (reported; strict: fixed → XPASS)
# crasher -> reason, for a crash found but not yet fixed (none now: the last one, a damaged bag
# index handing back another topic's message, is refused by io._bagfile.Bag.messages)
_UNFIXED: dict[str, str] = {}


def _crasher_params():
    for path in sorted(CRASHERS.glob("*/*")):
        key = f"{path.parent.name}/{path.name}"
        marks = [pytest.mark.xfail(strict=True, reason=_UNFIXED[key])] if key in _UNFIXED else []
        yield pytest.param(path, id=key, marks=marks)


@pytest.mark.parametrize("path", list(_crasher_params()))
def test_saved_crashers_no_longer_crash(path):
    """Every input a fuzzer found crashing, replayed through its target (fuzz/crashes → here)."""
    target = targets.TARGETS[path.parent.name]()
    target.one_input(path.read_bytes())
