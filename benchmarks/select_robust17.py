"""Calibration groups of the scene views: each frame alone, or one physical object together.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the training side of each rotation: its inner folds and
pseudo-instances of its mOSD classes hidden in turn, as ``select_robust14.py``.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust17.py [--data ../shared/data]
        [--out benchmarks/select_robust17]

writes ``<out>.json`` and ``<out>.md``.

Why
---
The preset's thresholds are conformal quantiles of cross-fitted scores: each calibration
group is held out from the fit and scored against the rest. ``rgbd-rbf train`` groups a
turntable object by camera elevation and a sweep by frame blocks, but an mOSD view only by
its own frame (`rgbd_rbf.datasets.calibration_groups`): the mOSD captures name no object
across frames, and their scenes reuse the same boxes and cylinders. A held-out mOSD view
therefore always has the same physical box in the fit, its calibration scores are those of
a *seen* object, and the thresholds are set as if no new box would ever come. New physical
boxes and cylinders emptied are the preset's main defect on the learn>test rotations and on
the hidden pseudo-instances of ``select_robust14.py``. Grouping the scene views by
pseudo-instance (`rgbd_rbf.datasets.instance_calibration_groups`: k-means, k = 3, of each
class's scene views on the log of their box sides, the clusters of the instrument) makes
a held-out group an unseen object, so the thresholds are set on new objects. No figure was
looked at to choose these candidates.

Data, folds, fixed part
-----------------------
As ``select_robust14.py``; ``PRESETS["robust"]`` except what a candidate changes. The
grouping applies to every fit of a candidate (inner folds, pseudo-instance holdouts, the
left-out classes), through `rgbd_rbf.evaluation.fit_like_train`.

Candidates (3, in this order)
-----------------------------
1. today's preset (``grouping="views"``);
2. ``grouping="instances"``;
3. the same with the novelty bound at 0.5 (``novelty_accept=0.5``): with thresholds set on
   new objects, the bound by unknown classes may be what decides.

The rule
--------
``select_robust14.py``'s: per rotation ``loss_D = loss_C`` plus the new-object term; score =
the largest over the 6 rotations; the smallest wins, a candidate within 0.005 of it listed
earlier wins the tie. If the winner differs from today's, ``rgbd-rbf train`` takes its
grouping (`rgbd_rbf.models.fitting.DEFAULT_GROUPING`) and its parameters
(``PRESETS["robust"]``); the protocol's test sides are then looked at once more, to report,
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
    ("today (each scene view alone)", {"grouping": "views"}),
    ("instances", {"grouping": "instances"}),
    ("instances, accept 0.5", {"grouping": "instances", "novelty_accept": 0.5}),
)
TITLE = ("# Robust preset: calibration groups of the scene views "
         "(benchmarks/select_robust17.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 3 candidates, in the order of the rule."""
    return [(name, {**PRESETS["robust"], **change}) for name, change in CHANGES]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust17"))
    args = parser.parse_args()
    result = write_instance_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust17.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(instance_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
