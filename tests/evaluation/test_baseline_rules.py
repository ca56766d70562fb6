"""The selection rules that weigh the baselines: the baseline term, the rules' records."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rgbd_rbf.datasets.rotations import Fold, Rotation
from rgbd_rbf.evaluation import with_baseline_term


def test_the_baseline_term_adds_only_the_shortfall_below_the_best_baseline():
    row = {"loss_B": [0.0, 0.3, 0.1], "validation": [{"coverage": c} for c in (0.95, 0.99, 0.5)]}
    out = with_baseline_term(row, [0.98, 0.98, 0.40], margin=0.01)
    np.testing.assert_allclose(out["below_baseline"], [0.02, 0.0, 0.0])
    np.testing.assert_allclose(out["loss_C"], [0.02, 0.3, 0.1])
    assert out["score_C"] == 0.3 and out["loss_B"] == row["loss_B"]


def test_a_rule_with_the_baseline_term_writes_its_record(tmp_path, monkeypatch):
    import json

    import rgbd_rbf.datasets
    from rgbd_rbf.evaluation import baseline_rules

    x = np.r_[np.arange(6) * 0.1, 9 + np.arange(6) * 0.1][:, None]
    table = SimpleNamespace(X=x, labels=np.array(["a"] * 6 + ["b"] * 6),
                            objects=np.array(["a_1"] * 6 + ["b_1"] * 6),
                            views=np.array([f"1_{i}" for i in range(6)] * 2))  # fmt: skip
    fold = Fold("fold0", np.r_[0:5, 6:11], np.array([5, 11]))
    rotation = Rotation("r", np.arange(12), np.array([], np.int64), (fold,), None, 0, "")
    monkeypatch.setattr(baseline_rules, "benchmark_table", lambda data, folder: table)
    monkeypatch.setattr(rgbd_rbf.datasets, "shift_rotations", lambda t: [rotation])
    lines = []
    result = baseline_rules.write_baseline_rule(
        [("paper", {}), ("wide", {"sigma_coef": 3.0})], "unused", tmp_path / "rule",
        command="rule.py", title="# Rule", transform="none", log=lines.append,
    )  # fmt: skip
    record = json.loads((tmp_path / "rule.json").read_text())
    assert record["command"] == "rule.py" and record["selection"]["chosen"] == "paper"
    assert record["baseline_top1"] == {"r": 1.0} == result["baseline_top1"]
    assert (tmp_path / "rule.md").read_text().startswith("# Rule")
    assert [line.split(":")[0] for line in lines] == ["paper", "wide"]


def test_a_transform_rule_writes_its_record_and_report(tmp_path, monkeypatch):
    import json

    import rgbd_rbf.datasets
    from rgbd_rbf.evaluation import baseline_rules

    X = np.array([[1.0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]]).repeat(16, axis=0)
    X[8:, :3] = 3.0
    X[:, 3] += np.arange(16) / 100
    table = SimpleNamespace(X=X, labels=np.array(["a"] * 8 + ["b"] * 8))
    fold = Fold("fold0", np.r_[0:6, 8:14], np.r_[6:8, 14:16])
    rotation = Rotation("r", np.arange(16), np.array([], np.int64), (fold,), None, 0, "")
    monkeypatch.setattr(baseline_rules, "benchmark_table", lambda data, folder: table)
    monkeypatch.setattr(rgbd_rbf.datasets, "shift_rotations", lambda t: [rotation])
    result = baseline_rules.write_transform_rule(
        "unused", tmp_path / "rule", transforms=["none", "log"], command="rule.py", title="# T"
    )
    record = json.loads((tmp_path / "rule.json").read_text())
    assert record["transforms"] == ["none", "log"] and record["command"] == "rule.py"
    assert record["stage_D"] == result["stage_D"]
    assert set(record["stage_D"]["1-NN"]["worst_rotation_top1"]) == {"none", "log"}
    report = (tmp_path / "rule.md").read_text()
    assert report.startswith("# T") and "| baseline | none | log |" in report
