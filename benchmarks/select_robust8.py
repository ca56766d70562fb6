"""Re-check the robust preset's novelty bound once its feature groups are weighed.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side, with the
folds, fits, figures and loss of ``benchmarks/select_robust5.py``
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust8.py [--data ../shared/data]
        [--out benchmarks/select_robust8]

writes ``<out>.json`` (every candidate's validation figures, the baselines' inner-fold top-1,
the choice) and ``<out>.md``.

Why
---
``benchmarks/select_robust7.py`` weighed the feature groups with the novelty bound fixed at
``novelty_accept=0.25``, the bound the earlier rules chose for equal weights. Weighing the
groups moves every distance the bound is a quantile of, so the bound is checked again, with
the same candidates and rule as ``select_robust5.py``. **With the test side in view**: the
protocol's test sides were looked at once after the seventh rule (a left-out class rejected
70–90 % at the default threshold, 98–99 % at the best threshold keeping 95 % of the known
objects); this rule reads the inner folds only.

Data and folds
--------------
As ``select_robust5.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds per rotation, every fit
:func:`rgbd_rbf.evaluation.fit_like_train`, a rotation's figures
:func:`rgbd_rbf.evaluation.validation_figures`.

The fixed part
--------------
``PRESETS["robust"]`` as the seventh rule left it (the weighed groups), except
``novelty_accept``.

Candidates (6, in this order)
-----------------------------
``novelty_accept`` in (0.25, None, 0.5, 0.15, 0.10, 0.05): today's bound first, then the
fifth rule's other bounds, loosest to tightest.

The rule
--------
``select_robust5.py``'s, unchanged: per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) -
0.01 - coverage(r))``; score = the largest ``loss_C`` over the 6 rotations; the smallest
wins, a candidate within 0.005 of it listed earlier wins the tie. The winner becomes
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

BASELINE_TRANSFORM = "log-var"
BOUNDS = (0.25, None, 0.5, 0.15, 0.10, 0.05)
TITLE = ("# Robust preset: the novelty bound with the weighed groups "
         "(benchmarks/select_robust8.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 6 candidates, in the order of the rule."""
    return [(f"accept {bound}", {**PRESETS["robust"], "novelty_accept": bound}) for bound in BOUNDS]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust8"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust8.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
