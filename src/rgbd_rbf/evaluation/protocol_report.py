"""The shift protocol's report: its result dict (``benchmarks/shift_protocol.py``) as Markdown.

`protocol_markdown` renders the tables a person reads from the JSON the benchmark writes;
`rgbd_rbf.plots.plot_rejection_curves` draws its leave-one-class-out curves.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from rgbd_rbf.evaluation.protocol import KNOWN_FLOOR, summarize_rotations

__all__ = ["protocol_markdown", "summarize_rotations"]


def _mean(values: list[float | None]) -> float | None:
    kept = [v for v in values if v is not None]
    return float(np.mean(kept)) if kept else None


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def _num(v: float | None) -> str:
    return "–" if v is None else f"{v:.2f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(r) + " |" for r in rows]


def protocol_markdown(result: dict[str, Any]) -> str:
    """Render the shift protocol's result (its JSON, as a dict) as the Markdown a person reads."""
    preset = result["preset"]
    lines = [
        f"# Shift protocol — preset `{preset}`",
        "",
        f"Command: `{result['command']}` ({result['seconds']:.0f} s). Protocol and selection "
        "rule: the docstring of `benchmarks/shift_protocol.py`, committed before this file was "
        "first made. Every figure is a TEST figure (test sides of the rotations) unless marked "
        "validation. Percentages.",
        "",
        "## All methods, every rotation (test objects of known classes)",
        "",
    ]
    rows = []
    for m, s in result["summary"].items():
        mean, wr, wc = s["mean"], s["worst_rotation"], s["worst_class"]
        rows.append([
            m, _pct(mean["coverage"]), _num(mean["mean_labels"]), _pct(mean["singleton_correct"]),
            _pct(mean["empty"]), _pct(mean["top1"]), f"{wr[0]} ({_pct(wr[1])})",
            f"{wc[0]} @ {wc[1]} ({_pct(wc[2])})",
        ])  # fmt: skip
    head = ["method", "mean coverage", "mean labels", "mean singleton-correct", "mean empty",
            "mean top-1", "worst rotation (coverage)", "worst class (coverage)"]  # fmt: skip
    lines += _table(head, rows)
    lines += _rotation_lines(result, preset)
    for method in (f"rbf {preset}", "rbf paper"):
        lines += _per_class_lines(result, method)
    lines += _rejection_lines(result, preset) + _instance_lines(result) + _other_lines(result)
    if "selection" in result:
        lines += ["", "## Selection rule on the candidates (validation only; nested test figures)",
                  "", "```", json.dumps(result["selection"], indent=1), "```"]  # fmt: skip
    return "\n".join(lines) + "\n"


def _rotation_lines(result: dict[str, Any], preset: str) -> list[str]:
    lines = ["", f"## Per rotation: `rbf {preset}` (val. = inner folds of the training side)", ""]
    rows = []
    for name, rot in result["rotations"].items():
        f, v = rot["methods"][f"rbf {preset}"], rot["validation"]
        rows.append([
            name, str(rot["n_train"]), str(rot["n_test"]), _pct(f["coverage"]),
            _num(f["mean_labels"]), _pct(f["singleton_correct"]), _pct(f["empty"]),
            _pct(f["top1"]), _pct(rot["methods"]["k-NN top-1"]["top1"]),
            _pct(rot["methods"].get("1-NN log top-1", {}).get("top1")),
            f"{f['worst_class'][0]} {_pct(f['worst_class'][1])}", _pct(v["coverage"]),
            _num(v["mean_labels"]), f"{v['worst_class'][0]} {_pct(v['worst_class'][1])}",
        ])  # fmt: skip
    head = ["rotation", "n train", "n test", "coverage", "mean labels", "singleton-correct",
            "empty", "top-1", "k-NN top-1", "1-NN log top-1", "worst class", "val. coverage",
            "val. labels", "val. worst class"]  # fmt: skip
    return lines + _table(head, rows)


def _per_class_lines(result: dict[str, Any], method: str) -> list[str]:
    names = list(result["rotations"])
    per = {r: result["rotations"][r]["methods"][method]["per_class"] for r in names}
    classes = sorted({c for p in per.values() for c in p})
    rows = [[c, *(_pct(per[r].get(c, {}).get("coverage")) for r in names)] for c in classes]
    return ["", f"## Coverage per class: `{method}`", "", *_table(["class", *names], rows)]


def _rejection_lines(result: dict[str, Any], preset: str) -> list[str]:
    key = f"best_at_known_{KNOWN_FLOOR}"
    lines = [
        "",
        "## Leave-one-class-out rejection (pooled over the hidden classes of each rotation)",
        "",
        f"*best at known ≥ {KNOWN_FLOOR}*: the most unknown objects rejected on the TEST curve "
        f"while known coverage (for the distance: known objects kept) stays ≥ {KNOWN_FLOOR}, "
        "with its threshold — read off the test side: a frontier, not a default.",
        "",
    ]
    rows = []
    methods = (f"rbf {preset}", "rbf paper", "nearest-sample distance")
    for name, rot in result["rotations"].items():
        for method in methods:
            r = rot["loco"][method]
            best = r[key]
            b = (
                "unreachable"
                if best is None
                else (f"{_pct(best['unknown_rejected'])} ({best['threshold']:.3g})")
            )
            rows.append([name, method, _pct(r["unknown_empty"]), _pct(r["known_coverage"]),
                         _num(r["auroc"]), b])  # fmt: skip
    head = ["rotation", "method", "unknown → empty set", "known coverage", "AUROC",
            f"best at known ≥ {KNOWN_FLOOR}: unknown rejected (threshold)"]  # fmt: skip
    lines += _table(head, rows)
    names = list(result["rotations"])
    per = {r: result["rotations"][r]["loco"]["per_class_unknown_empty"] for r in names}
    classes = sorted({c for p in per.values() for c in p})
    rows = [[c, *(_pct(per[r].get(c, {}).get(f"rbf {preset}")) for r in names)] for c in classes]
    lines += ["", f"Empty-set rate of each hidden class, `rbf {preset}`:", ""]
    return lines + _table(["hidden class", *names], rows)


def _instance_lines(result: dict[str, Any]) -> list[str]:
    rows = [
        [name, r["object"], str(r["n"]), _pct(r["coverage"]), _num(r["mean_labels"]),
         _pct(r["singleton_correct"]), _pct(r["empty"])]
        for name, rot in result["rotations"].items() for r in rot["loio"]
    ]  # fmt: skip
    head = ["rotation", "hidden object", "n", "coverage", "mean labels", "singleton-correct",
            "empty"]  # fmt: skip
    title = "## Leave-one-instance-out (every row of the hidden object; coverage of its class)"
    return ["", title, "", *_table(head, rows)]


def _other_lines(result: dict[str, Any]) -> list[str]:
    rows = []
    for name, rot in result["rotations"].items():
        o = rot["other"]
        s, c, u = o["stacked boxes (box)"], o["occluded (no class given)"], o["unknown categories"]
        rows.append([
            name, f"{s['n']}, {_pct(s['coverage'])}, {_num(s['mean_labels'])}",
            f"{c['n']}, {_pct(c['empty'])}, {_num(c['mean_labels'])}",
            f"{u['n']} ({', '.join(u['objects'])}), {_pct(u['empty'])}",
        ])  # fmt: skip
    head = ["rotation", "stacked boxes: n, coverage, labels",
            "occluded (no class): n, empty, labels", "unknown categories: n, empty"]  # fmt: skip
    return ["", "## Objects from other captures (each rotation's preset model)", "",
            *_table(head, rows)]  # fmt: skip
