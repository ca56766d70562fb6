"""Choose the robust preset's novelty bound with the baselines in the loss (nested validation).

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side, with the
folds, fits and figures of ``benchmarks/select_robust3.py`` (`rgbd_rbf.evaluation.selection`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust5.py [--data ../shared/data]
        [--out benchmarks/select_robust5]

writes ``<out>.json`` (every candidate's validation figures, the baselines' inner-fold top-1,
the choice) and ``<out>.md``.

Why
---
The issue's targets include "never below the best baseline in the same table, minus 0.01":
the RBF set's coverage at its mean label count against the 1-NN, k-NN and SVM top-1 on the
same features. The loss of the earlier rules (``select_robust2.py``'s stage B, reused by
``select_robust3.py`` and ``select_robust4.py``) measures the other targets and the unknown
objects accepted, but not this one. **With the test side in view**: the term is added after
the protocol's test sides, once the desk boxes were mended and the third rule's rerun had set
``novelty_accept=0.25``, showed the robust sets 1.1–1.35 points of coverage below 1-NN's
top-1 on three of the six rotations (they were within 0.75 points before). The rule below
reads the inner folds only.

Data and folds
--------------
As ``select_robust3.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
Today's ``PRESETS["robust"]`` (``shape_transform="log-var"``, 64 exemplars, membership and
novelty by the nearest exemplar, global threshold at 99 %, novelty at 99 %, no cascade, no
form cues), except ``novelty_accept``.

Candidates (6, in this order)
-----------------------------
``novelty_accept`` in (0.25, None, 0.5, 0.15, 0.10, 0.05): today's preset first, then the
other bounds ``select_robust3.py`` weighed with the same test, loosest to tightest.

The rule
--------
Per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) - 0.01 - coverage(r))``:
``loss_B(r)`` is ``select_robust3.py``'s (the summed shortfalls from the coverage, worst
class, labels and wrong-set targets, plus the unknown objects accepted beyond 0.15,
leave-one-class-out on the rotation's first inner fold); ``coverage(r)`` is the candidate's
pooled inner-fold coverage; ``top1(r)`` the largest pooled inner-fold top-1 of the three
baselines (1-NN, k-NN, SVM; :func:`rgbd_rbf.evaluation.baseline_top1`), each on the
transform the protocol gives it (``benchmarks/shift_protocol.json``'s
``baseline_transforms``: ``log-var`` for all three), fitted on the same fit rows. Score =
the largest ``loss_C`` over the 6 rotations. The smallest wins; a candidate within 0.005 of
it listed earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if it differs from
today's; the protocol's test sides are then looked at once more, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BOUNDS = (0.25, None, 0.5, 0.15, 0.10, 0.05)
BASELINE_TRANSFORM = "log-var"


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 6 candidates, in the order of the rule."""
    return [(f"accept {bound}", {**PRESETS["robust"], "novelty_accept": bound}) for bound in BOUNDS]


TITLE = (
    "# Robust preset: the novelty bound with the baselines in the loss "
    "(benchmarks/select_robust5.py)"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust5"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust5.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
