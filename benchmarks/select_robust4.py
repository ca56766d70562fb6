"""Choose the robust preset's exemplars and novelty bound by nested validation, after a score study.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. The test sides of the 6 rotations were already seen, by earlier runs of
``benchmarks/shift_protocol.py``: the selection does not read them. It reads only the inner
folds of each rotation's training side, with the folds, fits, figures and loss of
``benchmarks/select_robust3.py`` (`rgbd_rbf.evaluation.selection`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust4.py [--data ../shared/data]
        [--out benchmarks/select_robust4]

writes ``<out>.json`` (every candidate's validation figures, the choice, the frontier report)
and ``<out>.md``.

Why
---
``benchmarks/study_novelty.py`` (inner folds only) measured how well candidate novelty
scores separate a hidden class from known objects, with the best threshold: the nearest
exemplar of any class (today's test) rejects 0.80-0.88 of the hidden class per rotation at
95 % of the known objects kept; the nearest *sample* (every training sample kept as an
exemplar) 0.82-0.89, the second-nearest exemplar 0.82-0.90; a class's own spread as divisor,
a per-group maximum, and scikit-learn's LocalOutlierFactor, IsolationForest and OneClassSVM
on the same columns all separate worse (worst rotation 0.03-0.64). No score separates
clearly better, so no new score is built; what is left to choose among the existing options
is how many samples a class keeps (the nearest-sample score is ``exemplars="all"``) and the
bound of the threshold.

Data and folds
--------------
As ``select_robust3.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]`` (``shape_transform="log-var"``, membership by the nearest
exemplar, global threshold at 99 %, novelty ``"nearest-exemplar"`` at 99 %, no cascade, no
form cues), except the two entries below.

Candidates (7, in this order)
-----------------------------
``(exemplars, novelty_accept)``: (64, 0.25) = today's preset first; (64, 0.2); ("all",
0.25); ("all", 0.2); ("all", 0.15); (128, 0.25); (128, 0.2).

The rule
--------
``select_robust3.py``'s, unchanged: per rotation ``loss_B(r) = loss_A(r) + max(0,
accepted(r) - 0.15)``, ``loss_A(r)`` the summed shortfalls of the validation figures against
the targets (coverage below 0.97, worst class below 0.90, mean labels above 1.05, wrong
non-empty sets above 0.02), ``accepted(r)`` the unknown objects given a label,
leave-one-class-out on the rotation's first inner fold (mean over the classes). Score = the
largest ``loss_B`` over the 6 rotations. The smallest wins; a candidate within 0.005 of it
listed earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if it differs from
today's.

The frontier report (after the rule; test sides, report only)
-------------------------------------------------------------
Leave-one-class-out on each rotation's test side (:func:`rgbd_rbf.datasets.leave_one_class_out`),
with the chosen preset fitted without the hidden class: the same label sets (the chosen
preset with ``novelty=None``) are given, in turn, each novelty test at its best threshold —
ours (``novelty_score``), scikit-learn's ``OneClassSVM(nu=0.05, gamma="scale")`` and
``IsolationForest(random_state=0)`` fitted on every training row in the preset's model
space, and the nearest training sample — and the largest share of the hidden class rejected
with known coverage >= 0.95 is reported beside each one's AUROC. It chooses nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.ensemble import IsolationForest
from sklearn.svm import OneClassSVM

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import FeatureTable, Rotation, leave_one_class_out, shift_rotations
from rgbd_rbf.evaluation import (
    KNOWN_FLOOR,
    SELECTION_TIE,
    PooledRejection,
    benchmark_table,
    candidates_table,
    fit_like_train,
    nearest_sample_distance,
    run_candidates,
)

CHOICES: tuple[tuple[int | str, float], ...] = (
    (64, 0.25),
    (64, 0.2),
    ("all", 0.25),
    ("all", 0.2),
    ("all", 0.15),
    (128, 0.25),
    (128, 0.2),
)
NOVELTY_TESTS = ("rbf novelty_score", "OneClassSVM", "IsolationForest", "nearest-sample distance")


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 7 candidates, in the order of the rule."""
    out = []
    for exemplars, bound in CHOICES:
        params = {**PRESETS["robust"], "exemplars": exemplars, "novelty_accept": bound}
        out.append((f"exemplars {exemplars} / accept {bound}", params))
    return out


def novelty_tests(model: Any, X_train: np.ndarray, X: np.ndarray) -> dict[str, np.ndarray]:
    """Each novelty test's score of rows ``X`` (larger = more novel)."""
    space = model.state_.model_space
    train, rows = space(np.asarray(X_train, float)), space(np.asarray(X, float))
    return {
        NOVELTY_TESTS[0]: np.asarray(model.novelty_score(X)),
        NOVELTY_TESTS[1]: -OneClassSVM(nu=0.05, gamma="scale").fit(train).score_samples(rows),
        NOVELTY_TESTS[2]: -IsolationForest(random_state=0).fit(train).score_samples(rows),
        NOVELTY_TESTS[3]: nearest_sample_distance(X_train, X),
    }


def frontier_rotation(table: FeatureTable, rotation: Rotation, params: dict[str, Any]) -> Any:
    """Leave-one-class-out on one rotation's test side: every novelty test on the same sets."""
    y = table.labels.astype(str)
    known_labels = list(set(y[rotation.train]))
    pooled = {name: PooledRejection() for name in NOVELTY_TESTS}
    for derived in leave_one_class_out(table, rotation):
        te = derived.test[np.isin(y[derived.test], known_labels)]
        unknown = y[te] == derived.unknown_labels[0]
        sets_model = fit_like_train({**params, "novelty": None}, table, derived.train)
        sets = np.asarray(sets_model.predict_set(table.X[te]))
        classes = np.asarray(sets_model.classes_).astype(str)
        hit = ~unknown & (sets & (classes[None, :] == y[te][:, None])).any(axis=1)
        model = fit_like_train(params, table, derived.train)
        for name, s in novelty_tests(model, table.X[derived.train], table.X[te]).items():
            pooled[name].add(-s, unknown, hit, ~sets.any(axis=1))
    out = {}
    for name, p in pooled.items():
        c = p.curve()
        best = c.best_rejection(KNOWN_FLOOR)
        out[name] = {"auroc": c.auroc, f"best_at_known_{KNOWN_FLOOR}": best}
    return out


def markdown(result: dict[str, Any]) -> str:
    """The selection (validation figures) and the frontier report (test sides)."""
    lines = ["# Robust preset: exemplars and novelty bound by nested validation "
             "(benchmarks/select_robust4.py)", "",
             "Validation figures only (inner folds of each rotation's training side; the "
             "test sides were seen by earlier protocol runs and are not read by the rule). "
             "Scores = the largest rotation loss (see the script's docstring).", "",
             *candidates_table(result["selection"])]  # fmt: skip
    lines += ["", f"Chosen preset: `{json.dumps(result['preset'])}`", ""]
    if "frontier" in result:
        lines += frontier_markdown(result["frontier"])
    return "\n".join(lines)


def frontier_markdown(frontier: dict[str, Any]) -> list[str]:
    """The frontier report: each novelty test's best rejection at known coverage >= 0.95."""
    lines = ["## Frontier (test sides, leave-one-class-out, report only)", "",
             f"Largest share of the hidden class rejected with known coverage >= {KNOWN_FLOOR} "
             "(best threshold) / AUROC; the same label sets for every novelty test.", "",
             "| novelty test | " + " | ".join(frontier) + " |",
             "|" + "---|" * (len(frontier) + 1)]  # fmt: skip
    for name in NOVELTY_TESTS:
        cells = []
        for rot in frontier.values():
            best = rot[name][f"best_at_known_{KNOWN_FLOOR}"]
            rejected = "–" if best is None else f"{best['unknown_rejected']:.3f}"
            auroc = "–" if rot[name]["auroc"] is None else f"{rot[name]['auroc']:.3f}"
            cells.append(f"{rejected} / {auroc}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust4"))
    args = parser.parse_args()

    def log(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    rotations = shift_rotations(table)
    result: dict[str, Any] = {"command": " ".join(["benchmarks/select_robust4.py", *sys.argv[1:]]),
                              "tie": SELECTION_TIE}  # fmt: skip
    result["selection"] = run_candidates(candidates(), table, rotations, log)
    result["preset"] = result["selection"]["chosen_params"]
    result["frontier"] = {}
    for r in rotations:  # after the rule: the test sides, to report
        result["frontier"][r.name] = frontier_rotation(table, r, result["preset"])
        log(f"frontier {r.name} ({time.perf_counter() - start:.0f} s)")
    result["seconds"] = time.perf_counter() - start
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    Path(f"{args.out}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
