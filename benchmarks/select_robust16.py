"""The novelty test's distance: the sum of the groups' norms, or one Euclidean norm.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the training side of each rotation: its inner folds and
pseudo-instances of its mOSD classes hidden in turn, as ``select_robust14.py``.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust16.py [--data ../shared/data]
        [--out benchmarks/select_robust16]

writes ``<out>.json`` and ``<out>.md``.

Why
---
The protocol's test sides showed the 1-NN distance telling classes never trained from known
classes seen on new physical objects better than the preset's novelty score (AUROC
0.94–0.98 against 0.89–0.97). **With that in view, and with a look at the training sides
only**: on each rotation's training side, new physical objects (``select_robust14.py``'s
pseudo-instances) against classes never trained (each class of the first inner fold left
out in turn), the AUROC of the preset's novelty score rose from 0.74–0.97 to 0.82–0.97 when
its exemplar distance was measured as one Euclidean norm over every model-space column
instead of the sum of the groups' norms; 64 exemplars or every sample made no difference,
nor did leaving the form cues out of the norm. That look chose the candidates below; it set
no threshold. The option is ``novelty_metric="euclidean"`` (membership keeps the sum).

Data, folds, fixed part
-----------------------
As ``select_robust14.py``; ``PRESETS["robust"]`` except what a candidate changes.

Candidates (4, in this order)
-----------------------------
1. today's preset (``novelty_metric="sum"``);
2. ``novelty_metric="euclidean"``;
3. the same with the novelty bound at 0.5 (``novelty_accept=0.5``);
4. the same with the bound at 0.15.

The rule
--------
``select_robust14.py``'s: per rotation ``loss_D = loss_C`` plus the new-object term; score =
the largest over the 6 rotations; the smallest wins, a candidate within 0.005 of it listed
earlier wins the tie. The winner becomes ``PRESETS["robust"]`` if it differs from today's;
the protocol's test sides are then looked at once more, to report, and the benchmarks that
train the preset are rerun.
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
    ("today (sum)", {}),
    ("euclidean", {"novelty_metric": "euclidean"}),
    ("euclidean, accept 0.5", {"novelty_metric": "euclidean", "novelty_accept": 0.5}),
    ("euclidean, accept 0.15", {"novelty_metric": "euclidean", "novelty_accept": 0.15}),
)
TITLE = ("# Robust preset: the novelty test's distance "
         "(benchmarks/select_robust16.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 4 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust16"))
    args = parser.parse_args()
    result = write_instance_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust16.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(instance_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
