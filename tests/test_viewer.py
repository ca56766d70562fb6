"""Rerun logging of ``watch``: write an .rrd file and read it back."""

from __future__ import annotations

import json

import pytest

from rgbd_rbf.cli import main


def _json_lines(out: str) -> list[dict]:
    return [json.loads(line) for line in out.splitlines() if line.strip()]


@pytest.mark.shared
@pytest.mark.real
def test_watch_rerun_file_reads_back(sample_model_path, desk_folder, tmp_path, capsys):
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    out = tmp_path / "run.rrd"
    # every region classified, so that each frame logs objects whatever the background score
    # marks
    args = ["watch", str(desk_folder), "--model", str(sample_model_path), "--intrinsics", "uw",
            "--background", "keep"]  # fmt: skip
    assert main([*args, "--rerun", str(out), "--limit", "2", "--json", "-q"]) == 0
    frames = _json_lines(capsys.readouterr().out)[:-1]
    chunks = RrdReader(out).stream().to_chunks()
    entities = {ch.entity_path for ch in chunks}
    assert {"/camera/rgb", "/camera/depth", "/camera/regions", "/camera/objects"} <= entities
    labels = []
    for ch in chunks:
        if ch.entity_path == "/world/objects":
            batch = ch.to_record_batch()
            labels += batch.column("Points3D:labels").to_pylist()
    assert len(labels) == 2
    for texts, frame in zip(labels, frames, strict=True):
        assert [t.split(" ")[0] for t in texts] == [f"#{o['track']}" for o in frame["objects"]]


def test_missing_rerun_names_the_extra(monkeypatch, tmp_path):
    import sys

    from rgbd_rbf.viewer import RerunLogger

    monkeypatch.setitem(sys.modules, "rerun", None)
    with pytest.raises(ImportError, match=r"rgbd-rbf\[viewer\]"):
        RerunLogger(tmp_path / "x.rrd")
