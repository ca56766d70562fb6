"""Calibration by pseudo-instance with a threshold per class: new boxes looser, the rest not.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only training sides, as ``select_robust19.py`` (inner folds,
pseudo-instances, desk blocks held out inside the desk rotations' training sides).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust20.py [--data ../shared/data]
        [--out benchmarks/select_robust20]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust19.py`` kept each scene view alone for calibration: grouping the scene views by
pseudo-instance raised the *one* global threshold (``calibration="global"``, the conformal
quantile of every class's pooled scores), so every class accepted farther, and the held-out
desk blocks got about twice the false label sets. The scores that grew were those of the
classes with scene views (boxes, cylinders): their new physical objects are farther from the
fit. With a threshold per class, or the pooled threshold scaled by each class's own spread,
only those classes would reach farther. Written after ``select_robust17.py``'s outcome was
looked at on the protocol's test sides and ``bench_scenes``'s report sides, as
``select_robust19.py`` states; the candidates come from how the thresholds are made, no
figure of this rule's was looked at.

Candidates (3, in this order)
-----------------------------
1. today's (``grouping="views"``, ``calibration="global"``);
2. ``grouping="instances"``, ``calibration="class"`` (each class's own conformal quantile;
   a class with too few calibration groups borrows the pooled one);
3. ``grouping="instances"``, ``calibration="pooled"`` (one threshold on the scores divided by
   each class's 90th percentile, times the class's scale).

The rule
--------
``select_robust19.py``'s: ``score_E`` (``select_robust14.py``'s loss with the new-object
term, plus the desk's scene term); the smallest wins, a candidate within 0.005 of it listed
earlier wins the tie. The winner's grouping becomes ``rgbd-rbf train``'s
(`rgbd_rbf.models.fitting.DEFAULT_GROUPING`) and its calibration ``PRESETS["robust"]``'s; if
either changes, the protocol's test sides are looked at once more, to report, and the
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
    ("today (each scene view alone, one threshold)", {"grouping": "views"}),
    ("by pseudo-instance, per class", {"grouping": "instances", "calibration": "class"}),
    ("by pseudo-instance, pooled", {"grouping": "instances", "calibration": "pooled"}),
)
TITLE = ("# Robust preset: per-class thresholds under the pseudo-instance groups "
         "(benchmarks/select_robust20.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 3 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust20"))
    args = parser.parse_args()
    result = write_scene_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust20.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(scene_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
