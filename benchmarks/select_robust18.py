"""The novelty bound with the scene views calibrated by physical object: today's or tighter.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the training side of each rotation: its inner folds and
pseudo-instances of its mOSD classes hidden in turn, as ``select_robust14.py``.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust18.py [--data ../shared/data]
        [--out benchmarks/select_robust18]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust17.py`` made ``rgbd-rbf train`` group the scene views by pseudo-instance for
calibration. Its candidates offered the novelty bound (``novelty_accept``) only looser than
today's 0.25. **Written after the protocol's test sides were looked at** for that change, to
report: classes never trained got the empty set less often there (77.8 % mean against
83.0 %, worst rotation 71.2 % against 73.1 %), while coverage rose by a tenth of a point.
The inner folds had shown the same direction (most unknown accepted 0.358 against 0.332).
So the tighter bounds, which ``select_robust3.py`` had rejected under the old grouping, are
offered again under the new one. The test sides set no candidate's value: the bounds are
``select_robust3.py``'s grid below today's.

Data, folds, fixed part
-----------------------
As ``select_robust14.py``; ``PRESETS["robust"]`` and ``rgbd-rbf train``'s grouping
(pseudo-instances) except what a candidate changes.

Candidates (3, in this order)
-----------------------------
1. today's preset (``novelty_accept=0.25``);
2. ``novelty_accept=0.15``;
3. ``novelty_accept=0.10``.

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
    ("today (accept 0.25)", {}),
    ("accept 0.15", {"novelty_accept": 0.15}),
    ("accept 0.10", {"novelty_accept": 0.10}),
)
TITLE = ("# Robust preset: the novelty bound under the pseudo-instance groups "
         "(benchmarks/select_robust18.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 3 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust18"))
    args = parser.parse_args()
    result = write_instance_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust18.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(instance_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
