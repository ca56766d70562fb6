"""Choose the weights of the robust preset's feature groups (nested validation).

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side, with the
folds, fits, figures and loss of ``benchmarks/select_robust5.py``
(`rgbd_rbf.evaluation.selection`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust7.py [--data ../shared/data]
        [--out benchmarks/select_robust7]

writes ``<out>.json`` (every candidate's validation figures, the baselines' inner-fold top-1,
the choice) and ``<out>.md``.

Why
---
The robust preset sums the four groups' distances (size, variance of mass, mean colour,
colour variance) with the weight the global standardisation happens to give each group:
one per group, whatever the group's width (3 columns each) and use. The issue asks for the
representation to be searched by the nested rule rather than fixed by hand.
``group_scale`` multiplies each group's standardised columns by a weight (folded into the
frozen scaling, so nodes, widths, exemplars, membership and novelty all see it). A study on
the inner folds of every rotation's training side (no test side read; it chose nothing)
measured the grouped nearest-exemplar distance with weights in {0.5, 1, 2} per group:
weighing the mean colour up moved the worst rotation's nearest-exemplar top-1 and the share
of a left-out class rejected at 97 % known kept above today's equal weights. That study
looked at the same inner folds this rule reads, so the whole grid it explored is the
candidate list (``benchmarks/study_group_weights.md``), not the points it found best.
**With the test side in view**: earlier runs of the protocol read its test sides; this rule
reads the inner folds only.

Data and folds
--------------
As ``select_robust5.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]`` except ``group_scale``.

Candidates (65, in this order)
------------------------------
Every weight vector of the study's grid (a weight in (0.5, 1, 2) for each of the size,
variance-of-mass, mean-colour and colour-variance groups, 81 vectors), less the repeats: two
vectors that differ by a common factor (``(1, 1, 1, 1)`` and ``(2, 2, 2, 2)``) only rescale
every distance, so each such family is one candidate, the member whose size weight is 1 when
it has one (else the first in the grid's order). 65 candidates: first every weight 1,
today's preset (``group_scale=None``), then the others in ``itertools.product`` order of
(size, mass, colour_mean, colour_var) over (0.5, 1, 2).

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
import itertools
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BASELINE_TRANSFORM = "log-var"
WEIGHTS = (0.5, 1.0, 2.0)
GROUPS = ("size", "mass", "colour_mean", "colour_var")
TITLE = ("# Robust preset: the weights of the feature groups "
         "(benchmarks/select_robust7.py)")  # fmt: skip


def weight_vectors() -> list[tuple[float, ...]]:
    """The grid's vectors less the common-factor repeats, in the order of the rule."""
    families: dict[tuple[float, ...], tuple[float, ...]] = {}
    for w in itertools.product(WEIGHTS, repeat=len(GROUPS)):
        key = tuple(x / w[0] for x in w)
        if key not in families or (w[0] == 1.0 and families[key][0] != 1.0):
            families[key] = w
    chosen = set(families.values())
    ordered = [w for w in itertools.product(WEIGHTS, repeat=len(GROUPS)) if w in chosen]
    today = (1.0,) * len(GROUPS)
    return [today] + [w for w in ordered if w != today]


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 65 candidates, in the order of the rule."""
    out = []
    for w in weight_vectors():
        scale = {name: x for name, x in zip(GROUPS, w, strict=True) if x != 1.0} or None
        name = "weights " + " / ".join(f"{x:g}" for x in w)
        out.append((name, {**PRESETS["robust"], "group_scale": scale}))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust7"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust7.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
