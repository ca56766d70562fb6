"""Calibration groups of the scene views, again: with the desk's scene honesty in the loss.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only training sides: the inner folds and pseudo-instances of
each rotation's training side, as ``select_robust14.py``, and desk blocks held out inside the
training side of each of ``benchmarks/bench_scenes.py``'s desk rotations
(`rgbd_rbf.evaluation.scene_rules`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust19.py [--data ../shared/data]
        [--out benchmarks/select_robust19]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust17.py`` chose to calibrate with the scene views grouped by pseudo-instance.
**Written after its outcome was looked at** on the protocol's test sides and on
``bench_scenes``'s report sides, to report: coverage rose by a tenth of a point, classes
never trained got the empty set less often (77.8 % mean against 83.0 %), and the desk frames
got about twice the false label sets (0.73 per frame against 0.40 with the hand-set marks;
found unchanged). Its loss had no term for what a robot at a desk states about regions of no
labelled object: a looser global threshold names more of them. This rule adds that term,
measured on training sides only, and weighs the same two groupings again.

The scene term
--------------
For each desk rotation of ``bench_scenes`` (its tested block out of every fit, with its gap
of 5 frame numbers), each *other* desk block is held out in turn (with the same gap): the
candidate is fitted as ``rgbd-rbf train`` does on every other labelled object of the ``all``
layout, and it classifies the held-out block's regions (default segmentation; regions
marked by the package's hand-set background tests, `rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`,
the same for both candidates). Per pair: ``max(0, false sets per frame − 0.5) + max(0, 0.90
− found)`` (the issue's desk targets; ``bench_scenes``'s scoring). ``score_E`` = ``score_D``
(``select_robust14.py``'s loss with the new-object term) + the largest pair's term.

Candidates (2, in this order)
-----------------------------
1. today's (``grouping="instances"``, ``select_robust17.py``'s choice);
2. each scene view alone (``grouping="views"``, the grouping before it).

The rule
--------
The smallest ``score_E`` wins; a candidate within 0.005 of it listed earlier wins the tie.
``rgbd-rbf train`` takes the winner's grouping (`rgbd_rbf.models.fitting.DEFAULT_GROUPING`);
if it changes, the protocol's test sides are looked at once more, to report, and the
benchmarks that train the preset are rerun.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import scene_selection_markdown, write_scene_rule

BASELINE_TRANSFORM = "log-var-weighted"
CHANGES: tuple[tuple[str, dict[str, Any]], ...] = (
    ("today (by pseudo-instance)", {"grouping": "instances"}),
    ("each scene view alone", {"grouping": "views"}),
)
TITLE = ("# Robust preset: calibration groups with the desk in the loss "
         "(benchmarks/select_robust19.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 2 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust19"))
    args = parser.parse_args()
    result = write_scene_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust19.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(scene_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
