"""Choose the robust preset's novelty bound by the unknown objects it accepts (nested validation).

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. The test sides of the 6 rotations were already seen, by earlier runs of
``benchmarks/shift_protocol.py``: this selection does not read them. It reads only the inner
folds of each rotation's training side, with the folds, fits, figures and loss of
``benchmarks/select_robust2.py`` (`rgbd_rbf.evaluation.selection`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust3.py [--data ../shared/data]
        [--out benchmarks/select_robust3]

writes ``<out>.json`` (every candidate's validation figures, the choice) and ``<out>.md``.

Why
---
The novelty test's threshold is the conformal 99 % quantile of the calibration objects'
novelty: how far *known* objects lie from their class. It says nothing of how near an
*unknown* object comes, and leave-one-class-out shows it: with today's preset 62-79 % of a
class never trained on keeps a label on the test sides, although the same runs' curves
show 82-95 % rejectable at known coverage >= 0.95. ``novelty_accept=q`` (new) bounds the
threshold by the other side: each training class plays the unknown in turn (its samples'
novelty against the other classes' exemplars or nodes, which never saw them), and the
threshold is at most the ``q`` quantile of those novelties, each class weighing the same.

Data and folds
--------------
As ``select_robust2.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]`` (``shape_transform="log-var"``, 64 exemplars, membership by
the nearest exemplar, global threshold at 99 %, novelty at 99 %, no cascade, no form cues),
except the two entries below.

Candidates (12, in this order)
------------------------------
``novelty`` in ("nearest-exemplar", "nearest-node") x ``novelty_accept`` in (None, 0.5,
0.25, 0.15, 0.10, 0.05), in that nesting: today's preset (nearest-exemplar, None) first,
then its bound from the loosest to the tightest, then the same with the node test.

The rule
--------
Per rotation ``loss_B(r) = loss_A(r) + max(0, accepted(r) - 0.15)`` (``select_robust2.py``'s
stage 2): ``loss_A(r)`` sums the shortfalls of the validation figures against the targets
(coverage below 0.97, worst class below 0.90, mean labels above 1.05, wrong non-empty sets
above 0.02) and ``accepted(r)`` is the unknown objects given a label, leave-one-class-out on
the rotation's first inner fold (the mean over the classes). Score = the largest ``loss_B``
over the 6 rotations. The smallest wins; a candidate within 0.005 of it listed earlier wins
the tie.

The winner becomes ``PRESETS["robust"]`` (if it differs from today's); the test sides are
then looked at once more, by ``benchmarks/shift_protocol.py`` and ``benchmarks/bench_scenes.py``,
to report.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import shift_rotations
from rgbd_rbf.evaluation import (
    SELECTION_TIE,
    benchmark_table,
    candidates_table,
    run_candidates,
)

NOVELTIES = ("nearest-exemplar", "nearest-node")
BOUNDS = (None, 0.5, 0.25, 0.15, 0.10, 0.05)


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 12 candidates, in the order of the rule."""
    out = []
    for novelty in NOVELTIES:
        for bound in BOUNDS:
            params = {**PRESETS["robust"], "novelty": novelty, "novelty_accept": bound}
            out.append((f"{novelty} / accept {bound}", params))
    return out


def markdown(result: dict[str, Any]) -> str:
    """The selection as Markdown (validation figures only: no test side was read)."""
    lines = ["# Robust preset: the novelty bound by nested validation "
             "(benchmarks/select_robust3.py)", "",
             "Validation figures only (inner folds of each rotation's training side; the "
             "test sides were seen by earlier protocol runs and are not read here). Scores = "
             "the largest rotation loss (see the script's docstring).", "",
             *candidates_table(result["selection"])]  # fmt: skip
    lines += ["", f"Chosen preset: `{json.dumps(result['preset'])}`", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust3"))
    args = parser.parse_args()

    def log(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    rotations = shift_rotations(table)
    result: dict[str, Any] = {"command": " ".join(["benchmarks/select_robust3.py", *sys.argv[1:]]),
                              "tie": SELECTION_TIE}  # fmt: skip
    result["selection"] = run_candidates(candidates(), table, rotations, log)
    result["preset"] = result["selection"]["chosen_params"]
    result["seconds"] = time.perf_counter() - start
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    Path(f"{args.out}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
