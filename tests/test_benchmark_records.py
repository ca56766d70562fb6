"""The records of the paper's experiment and of the multi-view study: what they keep.

``benchmarks/experiment.py`` and ``benchmarks/fusion_rejection.py`` write the JSON that
docs/results.md is rendered from; their small functions shape it and are checked here on
hand-made inputs whose answer is known.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from benchmarks import experiment, fusion_rejection


def _metrics(n: int, correct: int, multi: int, empty: int = 0) -> dict[str, int]:
    return {"n": n, "correct": correct, "multi_labelled": multi, "empty": empty,
            "wrong": n - correct - empty, "singleton_correct": correct - multi}  # fmt: skip


def test_singletons_are_the_correct_sets_without_extra_labels():
    row = experiment.with_singletons({"sigma_coef": 1.0, **_metrics(8, 6, 2)})
    assert (row["singleton_correct"], row["singleton_correct_rate"]) == (4, 0.5)
    assert experiment.with_singletons(_metrics(0, 0, 0))["singleton_correct_rate"] is None


def test_the_best_coefficient_has_the_most_exact_sets_and_the_smallest_wins_a_tie():
    rows = [{"sigma_coef": c, "singleton_correct": s} for c, s in [(3.0, 5), (0.5, 2), (1.0, 5)]]
    assert experiment.best_row(rows)["sigma_coef"] == 1.0


def test_rates_are_shares_of_all_objects_and_multi_labels_of_the_correct_ones():
    rates = experiment.with_rates(_metrics(10, 4, 1, empty=2))
    assert rates["singleton_correct_rate"] == 0.3
    assert (rates["empty_rate"], rates["wrong_rate"]) == (0.2, 0.4)
    assert rates["multi_label_share"] == 0.25
    none = experiment.with_rates(_metrics(0, 0, 0))
    assert none["multi_label_share"] is None and none["empty_rate"] is None


def test_table_iv_configurations_keep_their_order_and_exact_coefficient():
    m = _metrics(4, 2, 1)
    table = {"5.88281": {"overall": m, "per_class": {"a": m}, "unknown": {"n": 0}},
             "2.1": {"overall": m, "per_class": {"a": m}, "unknown": {"n": 0}}}  # fmt: skip
    sweep = [{"sigma_coef": 2.1}, {"sigma_coef": 5.882812500001}]
    configs = experiment.table_iv_configurations(table, sweep)
    assert [c["sigma_coef"] for c in configs] == [5.882812500001, 2.1]
    assert configs[0]["per_class"]["a"]["multi_label_share"] == 0.5


def test_a_run_keeps_summaries_not_per_object_figures():
    m = _metrics(2, 2, 1)
    evaluation = {"overall": m, "unknown": {"n": 1, "empty": 0, "mean_labels": float("nan")},
                  "per_class": {"a": m}, "parameters": {"classes": ["a"], "features": {},
                  "model": "/somewhere/model.npz"}}  # fmt: skip
    sweep = [{"sigma_coef": 2.1, **m}]
    table = {"2.1": {"overall": m, "per_class": {"a": m}, "unknown": {"n": 0}}}
    run = experiment.summarize_run(
        evaluation,
        {"n_train": 5, "n_test": 3, "sweep": sweep, "table_iv": table, "baselines": []},
    )
    assert set(run) == {"n_train", "n_test", "classes", "signature", "evaluate", "best",
                        "sweep", "table_iv", "baselines"}  # fmt: skip
    assert run["evaluate"]["unknown"]["mean_labels"] is None  # NaN is not JSON
    assert "model" not in json.dumps(run)


def test_nan_becomes_null_at_any_depth():
    cleaned = fusion_rejection.finite({"a": (np.float64("nan"), np.int64(3)), 4: [math.nan]})
    assert cleaned == {"a": [None, 3], "4": [None]}
    assert json.dumps(cleaned, allow_nan=False)


def test_the_fusion_record_drops_the_roc_points_and_this_machines_paths():
    args = argparse.Namespace(data=Path("/data"), out=Path("o.json"), figures=Path("f"),
                              cache=None, preset="paper", seed=0)  # fmt: skip
    results = {"rejection": {"pooled": {"auc": 0.5}, "roc": {"fpr": [0.0], "tpr": [1.0]}}}
    doc = fusion_rejection.record(results, args, 2.0)
    assert "roc" not in doc["rejection"] and doc["rejection"]["pooled"] == {"auc": 0.5}
    assert doc["parameters"] == {"preset": "paper", "seed": 0}
    assert {"date", "command", "commit", "seconds", "load_average"} <= set(doc)


def test_the_watch_soak_keeps_every_block_and_the_slope_of_its_cpu_time():
    from benchmarks import soak_watch

    # 10 frames of warm-up, then blocks of 100: a frame costs 30 ms of CPU, plus 1 ms more
    # every 100 frames after the warm-up; 2 ms of wall time each; the load climbs by block
    args = argparse.Namespace(warmup=10, window=100)
    n = 10 + 3 * 100 + 1  # the last block's last frame time ends at the line after it
    extra = np.maximum(np.arange(n) - 10, 0) // 100 * 1e-3
    cpu = np.cumsum(0.030 + extra)
    loads = [(10 + 1 + k * 100, 1.0 + k) for k in range(4)]
    run = {"arrivals": np.arange(n) * 0.002, "cpu": cpu, "loads": loads}
    trend = soak_watch.trend(run, args)
    assert trend["block_first_frames"] == [11, 111, 211]
    assert trend["block_p50_ms"] == [2.0, 2.0, 2.0]
    assert trend["block_load_avg_1min"] == [2.0, 3.0, 4.0]  # when each block ends
    assert trend["block_cpu_ms_per_frame"] == [30.0, 31.0, 32.0]
    assert trend["cpu_slope_ms_per_10k_frames"] == 100.0  # 1 ms per 100 frames
    assert trend["p50_slope_ms_per_10k_frames"] == 0.0
