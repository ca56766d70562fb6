"""The robust preset weighed on new physical objects hidden inside each training side.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the training side of each rotation: its inner folds (the
earlier rules' loss) and pseudo-instances of its mOSD classes hidden in turn
(`rgbd_rbf.evaluation.instance_holdout_figures`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust14.py [--data ../shared/data]
        [--out benchmarks/select_robust14]

writes ``<out>.json`` and ``<out>.md``.

Why
---
Every earlier rule chose on inner folds that never hold out a physical object of the mOSD
classes: mOSD names every object-in-frame on its own, and the learn scenes reuse their boxes,
so a fold's validation boxes are boxes its fit rows have seen. The protocol's test sides show
what that hides. **With the test side in view**: on the three learn>test rotations the preset
gives the empty set to 25 % of the test scenes' boxes (other physical boxes than the learn
scenes'), where 1-NN's top-1 names 97 % of them; that is most of the preset's gap to 1-NN's
top-1 there (1.2–1.7 points). And, held at the preset's own coverage of those new objects,
the 1-NN distance rejects more hidden classes than the preset's score. This rule reads the
training sides only.

A physical box's PCA-aligned sides hardly change with its pose, so its views lie together in
the size columns: per class with mOSD rows on a training side, k-means (k = 3, fixed seed)
on the log of the three sides gives three pseudo-instances. Each is hidden from the training
side in turn; the rest fits the candidate and the baselines, which are asked about the hidden
views. The clusters are a proxy (a box seen cut by occlusion may fall in another cluster, two
boxes of one size share one), and they are the same for every candidate.

Data, folds, fixed part
-----------------------
As ``select_robust13.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]`` (form
cues at a quarter weight, 64 exemplars, the bound 0.25) except what a candidate changes.

Candidates (6, in this order)
-----------------------------
1. today's preset;
2. every training sample kept as an exemplar (``exemplars="all"``: the nearest *sample*,
   as 1-NN, instead of 64 farthest-point ones);
3. the novelty distance in each class's own spread (``novelty_scale="class"``: a class of
   many physical objects reaches further than a compact one);
4. both;
5. the novelty bound at 0.5 (``novelty_accept=0.5``: a looser threshold);
6. membership by the nearer of nodes and exemplars (``membership="nodes-or-exemplars"``).

The rule
--------
``select_robust13.py``'s ``loss_C`` per rotation (the fifth rule's loss, the unknown classes
accepted, and how far the inner-fold coverage falls below the best baseline's top-1 on
``log-var-weighted`` − 0.01), plus the new-instance term
(`rgbd_rbf.evaluation.with_instance_term`): on the hidden pseudo-instances pooled over the
rotation's classes and clusters, ``max(0, top1 − 0.01 − coverage) + max(0, wrong singletons
− 0.10)``, ``top1`` the best of 1-NN, k-NN and SVM (on ``log-var-weighted``) fitted on the
same rows. Score = the largest ``loss_D`` over the 6 rotations; the smallest wins, a candidate
within 0.005 of it listed earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if
it differs from today's; the protocol's test sides are then looked at once more, to report,
and the benchmarks that train the preset are rerun.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import instance_selection_markdown, write_instance_rule

BASELINE_TRANSFORM = "log-var-weighted"
CHANGES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("today", {}),
    ("exemplars all", {"exemplars": "all"}),
    ("novelty scale class", {"novelty_scale": "class"}),
    ("exemplars all, scale class", {"exemplars": "all", "novelty_scale": "class"}),
    ("accept 0.5", {"novelty_accept": 0.5}),
    ("nodes or exemplars", {"membership": "nodes-or-exemplars"}),
)
TITLE = ("# Robust preset: new physical objects hidden inside each training side "
         "(benchmarks/select_robust14.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 6 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust14"))
    args = parser.parse_args()
    result = write_instance_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust14.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(instance_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
