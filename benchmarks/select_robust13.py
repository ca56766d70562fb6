"""The form group's weight, around the twelfth rule's choice at the edge of its grid.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust13.py [--data ../shared/data]
        [--out benchmarks/select_robust13]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust12.py`` chose the form cues at half weight, the smallest of its weights
(0.5, 1, 2; 1 and 2 scored much worse). A weight below its grid was never tried. This rule
places its candidates around that choice, on the same inner folds it was chosen on (a
training-side search, not a test-side one). **With the test side in view**: run after the
protocol's test sides were looked at with the half-weight cues; it reads the inner folds
only.

Data, folds, fixed part
-----------------------
As ``select_robust12.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]`` (the
form cues on, the bound 0.25) except the form group's weight.

Candidates (4, in this order)
-----------------------------
The form group's weight in (0.5, 0.25, 0.35, 0.7); the first is today's preset.

The rule
--------
``select_robust9.py``'s: per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) - 0.01 -
coverage(r))`` with ``top1(r)`` the largest pooled inner-fold top-1 of 1-NN, k-NN and SVM on
``log-var-weighted`` (the term the twelfth rule used, kept for comparability); score = the
largest over the 6 rotations; the smallest wins, a candidate within 0.005 of it listed
earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if it differs from today's; the
protocol's test sides are then looked at once more, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BASELINE_TRANSFORM = "log-var-weighted"
FORM_WEIGHTS = (0.5, 0.25, 0.35, 0.7)
TITLE = ("# Robust preset: the form group's weight around half "
         "(benchmarks/select_robust13.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 4 candidates, in the order of the rule."""
    base = PRESETS["robust"]
    return [
        (f"form x{weight}", {**base, "group_scale": {**base["group_scale"], "form": weight}})
        for weight in FORM_WEIGHTS
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust13"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust13.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
