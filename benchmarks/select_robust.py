"""Choose the robust preset (representation, exemplars, abstention) by nested validation.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. Only the training side of each rotation is read (its inner folds);
no test side of any rotation is used here.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust.py [--data ../shared/data]
        [--out benchmarks/select_robust]

writes ``<out>.json`` (every candidate's validation figures, the choices) and ``<out>.md``.

Data and folds
--------------
Every labelled object of ``../shared/data`` (``write_manifest_for_layout(..., "all")``, the
default signatures of ``compute_features``), cut into the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations` (UW leave-one-elevation-out x mOSD learn/test
swapped, frame blocks rotated). Each rotation's training side has 2 inner folds (fit on one
training elevation / block / mOSD chunk, validate on the other): 12 (rotation, fold) pairs.
Every fit is :func:`rgbd_rbf.evaluation.fit_like_train` (calibration groups as ``rgbd-rbf
train``). A rotation's validation figures are :func:`rgbd_rbf.evaluation.validation_figures`
(its two folds' validation rows pooled, known classes of the fold's fit rows).

The fixed part
--------------
Kept from the current robust preset (chosen by ``benchmarks/select_preset.py``):
``scaling="standard"``, ``sigma_rule="max-nn"``, ``combine="sum-centre-distance"``,
``group_weights=None``, ``relative_margin=1.1``. The exemplar bound is not searched:
``exemplars=64`` per class, set by the speed target (prediction >= 100,000 objects/s on
one core: about 8 classes x 64 exemplars x 12 columns per object is the budget the
nearest-exemplar kernel meets beside the networks); memory 64 x 12 x 8 B = 6 kB per class.

Stage A — representation and membership (9 candidates, in this order)
---------------------------------------------------------------------
``shape_transform`` in ("log", "log-var", "log-positive") x ``membership`` in ("nodes",
"nodes-or-exemplars", "exemplars") (the latter two with ``exemplars=64``), at
``calibration="global"``, ``coverage=0.99``, ``novelty=None``. Listed transform-major,
"log"/"nodes" first (today's representation).

Per rotation ``r``: ``loss_A(r) = max(0, 0.97 - coverage) + max(0, 0.90 - worst class
coverage) + max(0, mean labels - 1.05) + max(0, known_wrong - 0.02)`` on its validation
figures (the issue's targets; ``known_wrong`` = known objects given a non-empty set
without their label). Score = the largest ``loss_A`` over the 6 rotations. The smallest
score wins; a candidate within 0.005 of it that is listed earlier wins the tie.

Stage B — abstention (on the stage-A winner; 14 candidates, in this order)
--------------------------------------------------------------------------
``calibration`` in ("global", "class") x ``novelty`` in (None, "nearest-node" at
``novelty_coverage`` 0.97 / 0.99 / 0.995, "nearest-exemplar" at 0.97 / 0.99 / 0.995),
``coverage=0.99``, every candidate with ``exemplars=64`` kept when the stage-A winner or the
novelty test reads them. Listed calibration-major, novelty None first.

Per rotation: ``loss_B(r) = loss_A(r) + max(0, accepted(r) - 0.15)``, where
``accepted(r)`` is the unknown objects given a label, leave-one-class-out on the rotation's
FIRST inner fold only (CPU budget): each class of that fold's fit rows is left out of the
fit in turn, the fold's validation rows of that class are the unknown objects; the mean
over the classes. (0.15: the issue's ">= 0.85 of the hidden class rejected".) Score = the
largest ``loss_B`` over the rotations; smallest wins; ties within 0.005 to the earlier one.

Stage C — the cascade (on the stage-B winner)
---------------------------------------------
``cascade=True`` (``predict`` = nearest exemplar among the set's labels) is kept when its
worst-rotation validation top-1 (same fitted models, ``predict`` of the validation rows)
is larger than without it by more than 0.005; else ``cascade=False``. Needs exemplars: when
the stage-B winner keeps none, ``exemplars=64`` is added for the cascade only and the sets
are unchanged (membership and novelty do not read them).

Stage D — the baselines' representation (reported beside the preset)
---------------------------------------------------------------------
For each baseline kind (1-NN, k-NN with k = 5, SVM), the transform in
:data:`rgbd_rbf.evaluation.BASELINE_TRANSFORMS` (``none``, ``log``, ``log-var``,
``log-positive``, each then standardised) of largest worst-rotation validation top-1 on the
same inner folds (ties within 0.005 to the earlier one). ``benchmarks/shift_protocol.py``
evaluates each baseline on that transform ("the best transform among the candidates,
fitted the same way").

The chosen parameters become ``PRESETS["robust"]`` (``rgbd-rbf train``'s default) without
any change; the test sides are then looked at once, by ``benchmarks/shift_protocol.py``.
The loss, the tie rule, the leave-one-class-out term, stage D and the table are
`rgbd_rbf.evaluation.selection`'s (moved there unchanged after the run, when a second
selection script came to apply them too).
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

import numpy as np

from rgbd_rbf.datasets import FeatureTable, Rotation, shift_rotations
from rgbd_rbf.evaluation import (
    ACCEPT_TARGET,
    SELECTION_TIE,
    benchmark_table,
    choose_baseline_transforms,
    earliest_best,
    fit_like_train,
    report_figures,
    selection_loss,
    unknown_accepted,
    validation_figures,
)

FIXED: dict[str, Any] = {
    "scaling": "standard",
    "sigma_rule": "max-nn",
    "combine": "sum-centre-distance",
    "group_weights": None,
    "relative_margin": 1.1,
    "coverage": 0.99,
}
EXEMPLARS = 64
TRANSFORMS = ("log", "log-var", "log-positive")
MEMBERSHIPS = ("nodes", "nodes-or-exemplars", "exemplars")
NOVELTY_LEVELS = (0.97, 0.99, 0.995)


# ------------------------------------------------------------------------------ candidates


def stage_a() -> list[tuple[str, dict[str, Any]]]:
    """Stage A's candidates, in the order of the rule."""
    out = []
    for transform in TRANSFORMS:
        for membership in MEMBERSHIPS:
            params = {**FIXED, "shape_transform": transform, "membership": membership,
                      "calibration": "global", "novelty": None}  # fmt: skip
            if membership != "nodes":
                params["exemplars"] = EXEMPLARS
            out.append((f"{transform} / {membership}", params))
    return out


def stage_b(base: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """Stage B's candidates on the stage-A winner ``base``, in the order of the rule."""
    novelties: list[tuple[str | None, float | None]] = [(None, None)]
    novelties += [
        (kind, q) for kind in ("nearest-node", "nearest-exemplar") for q in NOVELTY_LEVELS
    ]
    out = []
    for calibration in ("global", "class"):
        for kind, level in novelties:
            params = {**base, "calibration": calibration, "novelty": kind}
            if level is not None:
                params["novelty_coverage"] = level
            if kind == "nearest-exemplar":
                params["exemplars"] = EXEMPLARS
            out.append((f"{calibration} / novelty {kind} {level or ''}".strip(), params))
    return out


# ------------------------------------------------------------------------------- the rule


def run_stage_a(table: FeatureTable, rotations: list[Rotation], log: Callable[[str], None]) -> dict:
    rows = []
    for name, params in stage_a():
        start = time.perf_counter()
        vals = [validation_figures(params, table, r) for r in rotations]
        losses = [selection_loss(v) for v in vals]
        rows.append({"name": name, "params": params, "loss": losses, "score": max(losses),
                     "validation": [report_figures(v) for v in vals]})  # fmt: skip
        log(f"A {name}: score {max(losses):.4f} ({time.perf_counter() - start:.0f} s)")
    chosen = rows[earliest_best([r["score"] for r in rows])]
    return {"candidates": rows, "chosen": chosen["name"], "chosen_params": chosen["params"]}


def run_stage_b(
    base: dict[str, Any], table: FeatureTable, rotations: list[Rotation], log: Callable[[str], None]
) -> dict:
    rows = []
    for name, params in stage_b(base):
        start = time.perf_counter()
        vals = [validation_figures(params, table, r) for r in rotations]
        acc = [unknown_accepted(params, table, r) for r in rotations]
        losses = [
            selection_loss(v) + max(0.0, a - ACCEPT_TARGET) for v, a in zip(vals, acc, strict=True)
        ]
        rows.append({"name": name, "params": params, "loss": losses, "score": max(losses),
                     "accepted": acc, "validation": [report_figures(v) for v in vals]})  # fmt: skip
        log(f"B {name}: score {max(losses):.4f} ({time.perf_counter() - start:.0f} s)")
    chosen = rows[earliest_best([r["score"] for r in rows])]
    return {"candidates": rows, "chosen": chosen["name"], "chosen_params": chosen["params"]}


def validation_top1(params: dict[str, Any], table: FeatureTable, rotation: Rotation) -> float:
    """``predict``'s top-1 on a rotation's inner folds, pooled."""
    y = table.labels.astype(str)
    hits = []
    for fold in rotation.inner:
        model = fit_like_train(params, table, fold.fit)
        val = fold.validation[np.isin(y[fold.validation], model.classes_)]
        hits.append(np.asarray(model.predict(table.X[val])).astype(str) == y[val])
    return float(np.concatenate(hits).mean())


def run_stage_c(base: dict[str, Any], table: FeatureTable, rotations: list[Rotation]) -> dict:
    without = {**base, "cascade": False}
    with_ = {**base, "cascade": True, "exemplars": base.get("exemplars") or EXEMPLARS}
    top = {
        "without": [validation_top1(without, table, r) for r in rotations],
        "with": [validation_top1(with_, table, r) for r in rotations],
    }
    keep = min(top["with"]) > min(top["without"]) + SELECTION_TIE
    return {"top1": top, "cascade": keep, "chosen_params": with_ if keep else without}


def markdown(result: dict[str, Any]) -> str:
    """The selection as Markdown (validation figures only: no test side was read)."""
    lines = ["# Robust preset selection by nested validation (benchmarks/select_robust.py)", "",
             "Validation figures only (inner folds of each rotation's training side). Score = "
             "the largest rotation loss (see the script's docstring).", ""]  # fmt: skip
    for stage in ("A", "B"):
        part = result[f"stage_{stage}"]
        lines += [f"## Stage {stage}", "", "| candidate | score | worst-rotation coverage | "
                  "max labels | min worst class | max wrong non-empty | "
                  + ("max unknown accepted | " if stage == "B" else "") + "chosen |",
                  "|" + "---|" * (7 if stage == "B" else 6)]  # fmt: skip
        for row in part["candidates"]:
            v = row["validation"]
            cells = [row["name"], f"{row['score']:.4f}", f"{min(x['coverage'] for x in v):.3f}",
                     f"{max(x['mean_labels'] for x in v):.3f}",
                     f"{min(x['worst_class'][1] for x in v):.2f}",
                     f"{max(x['known_wrong'] for x in v):.3f}"]  # fmt: skip
            if stage == "B":
                cells.append(f"{max(row['accepted']):.3f}")
            cells.append("**yes**" if row["name"] == part["chosen"] else "")
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    c = result["stage_C"]
    lines += ["## Stage C (cascade)", "",
              f"worst-rotation validation top-1 without {min(c['top1']['without']):.3f}, "
              f"with {min(c['top1']['with']):.3f}: cascade = {c['cascade']}.", "",
              "## Stage D (baselines' transform, worst-rotation validation top-1)", ""]  # fmt: skip
    for label, d in result["stage_D"].items():
        cells = ", ".join(f"{t} {v:.3f}" for t, v in d["worst_rotation_top1"].items())
        lines.append(f"- {label}: {cells} → `{d['transform']}`")
    lines += ["", f"Chosen preset: `{json.dumps(result['preset'])}`", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust"))
    args = parser.parse_args()

    def log(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    rotations = shift_rotations(table)
    result: dict[str, Any] = {"command": " ".join(["benchmarks/select_robust.py", *sys.argv[1:]])}
    result["stage_A"] = run_stage_a(table, rotations, log)
    result["stage_B"] = run_stage_b(result["stage_A"]["chosen_params"], table, rotations, log)
    result["stage_C"] = run_stage_c(result["stage_B"]["chosen_params"], table, rotations)
    log(f"C cascade {result['stage_C']['cascade']}")
    result["stage_D"] = choose_baseline_transforms(table, rotations)
    result["preset"] = result["stage_C"]["chosen_params"]
    result["seconds"] = time.perf_counter() - start
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    Path(f"{args.out}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
