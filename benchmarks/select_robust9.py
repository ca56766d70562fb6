"""The novelty bound against the baselines on their own (re-chosen) representation.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust9.py [--data ../shared/data]
        [--out benchmarks/select_robust9]

writes ``<out>.json`` and ``<out>.md``.

Why
---
The baseline term of ``select_robust5.py`` (and of ``select_robust8.py``) scores the
baselines on ``log-var``, the transform the protocol gave them then. Once the preset weighed
its groups, ``benchmarks/select_baselines.py`` (committed before its run) gave every baseline
the weighted representation, and on it they are stronger (1-NN's worst-rotation inner-fold
top-1 0.976 against 0.911). The term must measure the baselines the protocol compares with,
so the bound is weighed again with them. **With the test side in view**: the protocol's test
sides, with the baselines on the weighted representation, had shown the sets 1.5–1.7 points
below 1-NN's top-1 on the three learn→test rotations; this rule reads the inner folds only.

Data, folds, fixed part
-----------------------
As ``select_robust8.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]`` with the
weighed groups, except ``novelty_accept``.

Candidates (6, in this order)
-----------------------------
``novelty_accept`` in (0.25, None, 0.5, 0.15, 0.10, 0.05), as the fifth and eighth rules.

The rule
--------
The fifth rule's loss and tie with one change: ``top1(r)`` is the largest pooled inner-fold
top-1 of 1-NN, k-NN and SVM on ``log-var-weighted`` (the protocol's choice,
``benchmarks/select_baselines.json``). Per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) -
0.01 - coverage(r))``; score = the largest over the 6 rotations; the smallest wins, a
candidate within 0.005 of it listed earlier wins the tie. The winner becomes
``PRESETS["robust"]`` if it differs from today's; the protocol's test sides are then looked at
once more, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BASELINE_TRANSFORM = "log-var-weighted"
BOUNDS = (0.25, None, 0.5, 0.15, 0.10, 0.05)
TITLE = ("# Robust preset: the novelty bound against the weighted baselines "
         "(benchmarks/select_robust9.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 6 candidates, in the order of the rule."""
    return [(f"accept {bound}", {**PRESETS["robust"], "novelty_accept": bound}) for bound in BOUNDS]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust9"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust9.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
