"""The paper's experiment (section VI) on the real benchmark, as benchmarks/experiment.json.

Run from the repository root (the real captures in ../shared/data):

    nice .venv/bin/python benchmarks/experiment.py [--data ../shared/data] [--work DIR]

Runs ``benchmarks/run_experiment.sh`` (for the honest split and the paper's random split,
each with the project's signature and the paper-faithful one: ``manifest``, ``train --preset
paper --sigma-coef 2.1``, ``evaluate --json``, ``sweep``) into a work folder, then keeps the
small part of what it wrote: the sweep's figures for every sigma coefficient (Fig. 10), Table
IV per class, the baselines, the ``evaluate`` summary of the trained model. Each sweep's
figure is copied to docs/figures/. Nothing is chosen here: the coefficient with the most
exactly-right sets is read off each test curve and reported as such.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from rgbd_rbf.evaluation import PAPER_TABLE_IV

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "benchmarks" / "run_experiment.sh"
#: (split rule, signature) of each run, in the order run_experiment.sh runs them
RUNS = (("default", "default"), ("default", "paper"), ("random", "default"), ("random", "paper"))
#: how the coefficient shown as the sweep's best is read off a test curve
BEST_RULE = (
    "the coefficient with the most objects whose set is exactly the true label (the smallest "
    "on a tie), read off the test curve"
)


def run_name(split: str, features: str) -> str:
    """The folder run_experiment.sh writes one run into.

    Examples
    --------
    >>> run_name("random", "paper")
    'random-split-paper-features'
    """
    return f"{split}-split-{features}-features"


def with_singletons(row: dict[str, Any]) -> dict[str, Any]:
    """A sweep row with ``singleton_correct`` (sets exactly the true label) and its rate.

    A correct set either is the true label alone or holds more labels (``multi_labelled``),
    so the singletons are the difference.

    Examples
    --------
    >>> r = with_singletons({"n": 10, "correct": 8, "multi_labelled": 3})
    >>> r["singleton_correct"], r["singleton_correct_rate"]
    (5, 0.5)
    """
    singletons = row["correct"] - row["multi_labelled"]
    rate = singletons / row["n"] if row["n"] else None
    return {**row, "singleton_correct": singletons, "singleton_correct_rate": rate}


def best_row(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The sweep row with the most exactly-right sets (:data:`BEST_RULE`).

    Examples
    --------
    >>> rows = [{"sigma_coef": c, "singleton_correct": s} for c, s in [(1, 4), (2, 6), (3, 6)]]
    >>> best_row(rows)["sigma_coef"]
    2
    """
    return min(rows, key=lambda r: (-r["singleton_correct"], r["sigma_coef"]))


def finite(value: Any) -> Any:
    """``value`` with every NaN replaced by None (JSON has no NaN).

    Examples
    --------
    >>> finite({"a": [1.0, float("nan")]})
    {'a': [1.0, None]}
    """
    if isinstance(value, dict):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, list):
        return [finite(item) for item in value]
    return None if isinstance(value, float) and math.isnan(value) else value


def with_rates(metrics: dict[str, Any]) -> dict[str, Any]:
    """Set counts with their shares: of all objects, and multi-labelled of the correct ones.

    Examples
    --------
    >>> m = with_rates({"n": 4, "correct": 2, "multi_labelled": 1, "singleton_correct": 1,
    ...                 "empty": 1, "wrong": 1})
    >>> m["singleton_correct_rate"], m["empty_rate"], m["multi_label_share"]
    (0.25, 0.25, 0.5)
    """
    n, correct = metrics["n"], metrics["correct"]
    shares = {f"{key}_rate": metrics[key] / n if n else None
              for key in ("singleton_correct", "empty", "wrong")}  # fmt: skip
    return {**metrics, **shares, "multi_label_share": metrics["multi_labelled"] / correct
            if correct else None}  # fmt: skip


def table_iv_configurations(table: dict[str, Any], sweep: list[dict[str, Any]]) -> list[dict]:
    """Table IV's configurations in order, each with its exact coefficient and shares.

    experiment.json keys a configuration by its coefficient written with ``%g``; the sweep row
    written the same way gives the coefficient itself.

    Examples
    --------
    >>> m = {"n": 2, "correct": 2, "multi_labelled": 1, "singleton_correct": 1, "empty": 0,
    ...      "wrong": 0}
    >>> table = {"5.88281": {"overall": m, "per_class": {"a": m}, "unknown": {"n": 0}}}
    >>> configs = table_iv_configurations(table, [{"sigma_coef": 5.882812}])
    >>> configs[0]["sigma_coef"], configs[0]["per_class"]["a"]["multi_label_share"]
    (5.882812, 0.5)
    """
    exact = {f"{row['sigma_coef']:g}": row["sigma_coef"] for row in sweep}
    return [
        {
            "sigma_coef": exact[key],
            "overall": with_rates(part["overall"]),
            "per_class": {name: with_rates(m) for name, m in part["per_class"].items()},
            "unknown": part["unknown"],
        }
        for key, part in table.items()
    ]


def summarize_run(evaluation: dict[str, Any], experiment: dict[str, Any]) -> dict[str, Any]:
    """The record of one run from its ``evaluate --json`` and the sweep's experiment.json.

    Examples
    --------
    >>> overall = {"n": 2, "correct": 2, "multi_labelled": 1, "singleton_correct": 1,
    ...            "empty": 0, "wrong": 0}
    >>> evaluation = {"overall": overall, "unknown": {"n": 0},
    ...               "parameters": {"classes": ["a", "b"], "features": {}}}
    >>> sweep = [{"sigma_coef": 2.1, **overall}]
    >>> experiment = {"n_train": 4, "n_test": 2, "sweep": sweep, "table_iv": {}, "baselines": []}
    >>> record = summarize_run(evaluation, experiment)
    >>> record["best"]["sigma_coef"], record["best"]["singleton_correct"]
    (2.1, 1)
    """
    sweep = [with_singletons(row) for row in experiment["sweep"]]
    return finite(
        {
            "n_train": experiment["n_train"],
            "n_test": experiment["n_test"],
            "classes": evaluation["parameters"]["classes"],
            "signature": evaluation["parameters"]["features"],
            "evaluate": {
                "overall": with_rates(evaluation["overall"]),
                "unknown": evaluation["unknown"],
            },
            "best": best_row(sweep),
            "sweep": sweep,
            "table_iv": table_iv_configurations(experiment["table_iv"], sweep),
            "baselines": experiment["baselines"],
        }
    )


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    parser.add_argument("--work", type=Path, default=REPO / "benchmark-output")
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "experiment.json")
    parser.add_argument("--figures", type=Path, default=REPO / "docs" / "figures")
    return parser.parse_args(argv)


def rgbd_rbf_command() -> str:
    """The ``rgbd-rbf`` beside this Python (the same environment runs the experiment)."""
    beside = Path(sys.executable).parent / "rgbd-rbf"
    return str(beside) if beside.is_file() else shutil.which("rgbd-rbf") or "rgbd-rbf"


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    env = {**os.environ, "RGBD_RBF": os.environ.get("RGBD_RBF", rgbd_rbf_command())}
    subprocess.run(["bash", str(SCRIPT), str(args.data), str(args.work)], check=True, env=env)
    seconds = time.perf_counter() - start
    args.figures.mkdir(parents=True, exist_ok=True)
    runs = {}
    for split, features in RUNS:
        name = run_name(split, features)
        folder = args.work / name
        evaluation = json.loads((folder / "evaluate.json").read_text(encoding="utf-8"))
        experiment = json.loads((folder / "experiment.json").read_text(encoding="utf-8"))
        figure = args.figures / f"experiment_{name.replace('-', '_')}.png"
        shutil.copyfile(folder / "fig10_sigma_sweep.png", figure)
        runs[name] = {"split_rule": split, "features": features}
        runs[name] |= summarize_run(evaluation, experiment)
        runs[name]["figure"] = Path(os.path.relpath(figure.resolve(), REPO / "docs")).as_posix()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False, cwd=REPO).stdout.strip()  # fmt: skip
    record = {
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "command": " ".join(["benchmarks/experiment.py", *(argv or sys.argv[1:])]),
        "commit": commit,
        "classifier": {"preset": "paper", "sigma_coef": 2.1},
        # the paper's own Table IV (correct %, multi-labelled % of correct) to set beside ours
        "paper_table_iv": dict(PAPER_TABLE_IV),
        "best_rule": BEST_RULE,
        "seconds": seconds,
        "load_average": list(os.getloadavg()),
        "runs": runs,
    }
    args.out.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {args.out} ({seconds:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
