"""Choose whether the robust preset's novelty test measures "far" in each class's own spread.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side, with the
folds, fits, figures and loss of ``benchmarks/select_robust5.py``
(`rgbd_rbf.evaluation.selection`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust6.py [--data ../shared/data]
        [--out benchmarks/select_robust6]

writes ``<out>.json`` (every candidate's validation figures, the baselines' inner-fold top-1,
the choice) and ``<out>.md``.

Why
---
On the inner folds every known object the robust preset gives the empty set is emptied by
the novelty test, none by the class thresholds (a diagnosis on the training sides' inner
folds: no test side read). The novelty test is one distance for every class: the
nearest-exemplar distance of any class against one threshold. Classes whose training views
vary much — several physical boxes and cylinders of the mOSD scenes, a cap or an apple seen
from a new elevation — need a longer reach than compact ones (a ball, a banana) whose
neighbourhood is where unknown objects land. ``novelty_scale="class"`` divides each class's
distance by its own calibration scale (the 90th percentile of its cross-fitted distances)
before the smallest is taken; the conformal threshold and the ``novelty_accept`` bound are
then taken on those scaled distances. **With the test side in view**: the protocol's test
sides were read by earlier runs (they showed the sets 1.1–1.35 points of coverage below
1-NN's top-1 on three of the six rotations, mostly mOSD boxes and cylinders of the test
scenes given the empty set); the rule below reads the inner folds only.

Data and folds
--------------
As ``select_robust5.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]`` except ``novelty_scale``, ``novelty_accept`` and (candidates
6–7) ``calibration``.

Candidates (7, in this order)
-----------------------------
1. today's preset (``novelty_scale=None``, ``novelty_accept=0.25``);
2. ``novelty_scale="class"``, ``novelty_accept=0.25``;
3. ``novelty_scale="class"``, ``novelty_accept=0.5``;
4. ``novelty_scale="class"``, ``novelty_accept=None``;
5. ``novelty_scale="class"``, ``novelty_accept=0.15``;
6. ``novelty_scale="class"``, ``novelty_accept=0.25``, ``calibration="pooled"`` (the class
   thresholds in each class's own units too);
7. ``novelty_scale="class"``, ``novelty_accept=0.5``, ``calibration="pooled"``.

The rule
--------
``select_robust5.py``'s, unchanged: per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) -
0.01 - coverage(r))`` (:func:`rgbd_rbf.evaluation.with_baseline_term`; ``loss_B`` the summed
shortfalls from the coverage, worst class, labels and wrong-set targets plus the unknown
objects accepted beyond 0.15 leave-one-class-out on the first inner fold; ``top1(r)`` the
largest pooled inner-fold top-1 of 1-NN, k-NN and SVM on ``log-var``). Score = the largest
``loss_C`` over the 6 rotations. The smallest wins; a candidate within 0.005 of it listed
earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if it differs from today's;
the protocol's test sides are then looked at once more, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BASELINE_TRANSFORM = "log-var"
VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("today (unscaled, accept 0.25)", {}),
    ("scaled, accept 0.25", {"novelty_scale": "class", "novelty_accept": 0.25}),
    ("scaled, accept 0.5", {"novelty_scale": "class", "novelty_accept": 0.5}),
    ("scaled, accept None", {"novelty_scale": "class", "novelty_accept": None}),
    ("scaled, accept 0.15", {"novelty_scale": "class", "novelty_accept": 0.15}),
    ("scaled, accept 0.25, pooled",
     {"novelty_scale": "class", "novelty_accept": 0.25, "calibration": "pooled"}),
    ("scaled, accept 0.5, pooled",
     {"novelty_scale": "class", "novelty_accept": 0.5, "calibration": "pooled"}),
)  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 7 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in VARIANTS]


TITLE = (
    "# Robust preset: the novelty test in each class's own spread (benchmarks/select_robust6.py)"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust6"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust6.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
