"""Re-choose the robust preset's exemplar bound, representation and form cues by nested validation.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. The test sides of the 6 rotations were already seen, by earlier runs of
``benchmarks/shift_protocol.py`` (the report of today's preset): this selection does not
read them. It reads only the inner folds of each rotation's training side, the same folds,
fits and figures as ``benchmarks/select_robust.py`` (the functions both apply are
`rgbd_rbf.evaluation.selection`'s).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust2.py [--data ../shared/data]
        [--out benchmarks/select_robust2]

writes ``<out>.json`` (every candidate's validation figures, the choices) and ``<out>.md``.

Why again
---------
``select_robust.py`` fixed the exemplar bound at 64 per class by the speed target; the
prediction kernel now runs several times faster than that target, so the bound is searched.
Its stage A compared only fixed group-wise log choices and "every positive column"; here a
per-column choice fitted on the training rows is a candidate too, and scale-free form cues
(``form_cues=True``: box side ratios, eigenvalue ratios, fill ratios, one more RBF feature
group, `rgbd_rbf.classify.FORM_CUE_NAMES`) are on or off.

Data and folds
--------------
As ``select_robust.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]``: ``scaling="standard"``, ``sigma_rule="max-nn"``,
``combine="sum-centre-distance"``, ``coverage=0.99``, ``calibration="global"``,
``group_weights=None``, ``relative_margin=1.1``, ``membership="exemplars"``,
``novelty="nearest-exemplar"``, ``cascade=False``; ``novelty_coverage=0.99`` until stage 3.

Candidates (24, in this order)
------------------------------
``form_cues`` in (False, True) x ``shape_transform`` in ("log-positive", "log-var",
"log-skew") x ``exemplars`` in (64, 128, 256, "all"), listed in that nesting (cues off
first, today's transform first, the smallest bound first: today's preset is the first
candidate). ``"log-skew"`` (new): the log of every column positive on the fit's rows whose
log is less skewed than the column there (fitted on the training rows only, stored in the
model's ``log_columns_``). ``"all"`` keeps every training sample; memory per class is
``n_k x F x 8`` bytes with ``F = 12`` columns (19 with the form cues): the whole benchmark
(2,174 objects) is 2,174 x 19 x 8 B = 0.33 MB of exemplars at most, within the 5 MB model
target; the bounds 64 / 128 / 256 are at most 9.7 / 19.5 / 38.9 kB per class.

The rule
--------
Stage 2 (every candidate; stage B's loss of ``select_robust.py``): per rotation
``loss_B(r) = loss_A(r) + max(0, accepted(r) - 0.15)``, where ``loss_A(r)`` sums the
shortfalls of the validation figures against the targets (coverage below 0.97, worst class
below 0.90, mean labels above 1.05, wrong non-empty sets above 0.02) and ``accepted(r)`` is
the unknown objects given a label, leave-one-class-out on the rotation's first inner fold
(the mean over the classes). Score = the largest ``loss_B`` over the 6 rotations. The
smallest wins; a candidate within 0.005 of it listed earlier (the order above) wins the tie.
(``score_A``, the largest ``loss_A``, is reported beside it.)

Stage 3: on the stage-2 winner, ``novelty_coverage`` in (0.99, 0.995), scored by loss_B as
in stage 2 (0.99 reuses stage 2's figures); the smaller score wins, 0.99 (listed first)
within 0.005.

Stage D (reported beside the preset, as in ``select_robust.py``): for each baseline (1-NN,
k-NN with k = 5, SVM) the transform of :data:`rgbd_rbf.evaluation.BASELINE_TRANSFORMS`
(now with ``"log-skew"`` too) of largest worst-rotation validation top-1 (ties within 0.005
to the earlier one); ``benchmarks/shift_protocol.py --selection <out>.json`` evaluates each
baseline on it.

The winner becomes ``PRESETS["robust"]`` unchanged (if it differs from today's); the test
sides are then looked at once more, by ``benchmarks/shift_protocol.py``, to report.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import FeatureTable, Rotation, shift_rotations
from rgbd_rbf.evaluation import (
    ACCEPT_TARGET,
    SELECTION_TIE,
    benchmark_table,
    choose_baseline_transforms,
    earliest_best,
    report_figures,
    selection_loss,
    unknown_accepted,
    validation_figures,
)

BASE: dict[str, Any] = {**PRESETS["robust"], "novelty_coverage": 0.99}
CUES = (False, True)
TRANSFORMS = ("log-positive", "log-var", "log-skew")
BOUNDS: tuple[int | str, ...] = (64, 128, 256, "all")
NOVELTY_LEVELS = (0.99, 0.995)


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 24 candidates, in the order of the rule."""
    out = []
    for cues in CUES:
        for transform in TRANSFORMS:
            for bound in BOUNDS:
                params = {**BASE, "form_cues": cues, "shape_transform": transform,
                          "exemplars": bound}  # fmt: skip
                out.append((f"{transform} / exemplars {bound} / cues {'on' if cues else 'off'}",
                            params))  # fmt: skip
    return out


def screened(
    name: str, params: dict[str, Any], table: FeatureTable, rotations: list[Rotation]
) -> dict[str, Any]:
    """One candidate's row: validation figures and loss_A per rotation."""
    vals = [validation_figures(params, table, r) for r in rotations]
    losses = [selection_loss(v) for v in vals]
    return {"name": name, "params": params, "loss_A": losses, "score_A": max(losses),
            "validation": [report_figures(v) for v in vals]}  # fmt: skip


def with_rejection(row: dict[str, Any], table: FeatureTable, rotations: list[Rotation]) -> None:
    """Add leave-one-class-out acceptance and loss_B to a candidate row (in place)."""
    acc = [unknown_accepted(row["params"], table, r) for r in rotations]
    row["accepted"] = acc
    pairs = zip(row["loss_A"], acc, strict=True)
    row["loss_B"] = [a + max(0.0, u - ACCEPT_TARGET) for a, u in pairs]
    row["score_B"] = max(row["loss_B"])


def run_stages(
    table: FeatureTable, rotations: list[Rotation], log: Callable[[str], None]
) -> dict[str, Any]:
    rows = []
    for name, params in candidates():
        start = time.perf_counter()
        rows.append(screened(name, params, table, rotations))
        with_rejection(rows[-1], table, rotations)
        log(f"2 {name}: {rows[-1]['score_B']:.4f} ({time.perf_counter() - start:.0f} s)")
    winner = rows[earliest_best([r["score_B"] for r in rows])]
    levels = [winner]
    for level in NOVELTY_LEVELS[1:]:
        params = {**winner["params"], "novelty_coverage": level}
        row = screened(f"{winner['name']} / novelty {level}", params, table, rotations)
        with_rejection(row, table, rotations)
        log(f"3 {row['name']}: {row['score_B']:.4f}")
        levels.append(row)
    chosen = levels[earliest_best([r["score_B"] for r in levels])]
    return {"candidates": rows, "stage_2_winner": winner["name"], "novelty": levels[1:],
            "chosen": chosen["name"], "chosen_params": chosen["params"]}  # fmt: skip


def markdown(result: dict[str, Any]) -> str:
    """The selection as Markdown (validation figures only: no test side was read)."""
    lines = ["# Robust preset re-selection by nested validation (benchmarks/select_robust2.py)",
             "", "Validation figures only (inner folds of each rotation's training side; the "
             "test sides were seen by earlier protocol runs and are not read here). Scores = "
             "the largest rotation loss (see the script's docstring).", "",
             "| candidate | score_A | score (loss_B) | worst-rotation coverage | "
             "max labels | min worst class | max wrong non-empty | max unknown accepted | "
             "chosen |", "|" + "---|" * 9]  # fmt: skip
    part = result["selection"]
    for row in [*part["candidates"], *part["novelty"]]:
        v = row["validation"]
        cells = [row["name"], f"{row['score_A']:.4f}",
                 f"{row['score_B']:.4f}",
                 f"{min(x['coverage'] for x in v):.3f}",
                 f"{max(x['mean_labels'] for x in v):.3f}",
                 f"{min(x['worst_class'][1] for x in v):.2f}",
                 f"{max(x['known_wrong'] for x in v):.3f}",
                 f"{max(row['accepted']):.3f}",
                 "**yes**" if row["name"] == part["chosen"] else ""]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## Stage D (baselines' transform, worst-rotation validation top-1)", ""]
    for label, d in result["stage_D"].items():
        cells = ", ".join(f"{t} {v:.3f}" for t, v in d["worst_rotation_top1"].items())
        lines.append(f"- {label}: {cells} → `{d['transform']}`")
    lines += ["", f"Chosen preset: `{json.dumps(result['preset'])}`", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust2"))
    args = parser.parse_args()

    def log(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    rotations = shift_rotations(table)
    result: dict[str, Any] = {"command": " ".join(["benchmarks/select_robust2.py", *sys.argv[1:]]),
                              "tie": SELECTION_TIE}  # fmt: skip
    result["selection"] = run_stages(table, rotations, log)
    result["stage_D"] = choose_baseline_transforms(table, rotations)
    result["preset"] = result["selection"]["chosen_params"]
    result["seconds"] = time.perf_counter() - start
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    Path(f"{args.out}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
