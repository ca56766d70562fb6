"""The colour and size weights of the robust preset, weighed with new physical objects.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the training side of each rotation: its inner folds and
pseudo-instances of its mOSD classes hidden in turn, as ``select_robust14.py``.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust15.py [--data ../shared/data]
        [--out benchmarks/select_robust15]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust14.py`` gave the rules a view of new physical objects inside the training
sides, and there the preset covers 18–45 % of the hidden boxes' and cylinders' views against
1-NN's top-1 of 46–65 %; none of its candidates (exemplars, the class-scaled novelty, a
looser bound, membership by nodes too) closed that. **With its figures in view** (training
sides only) and the protocol's test sides seen before it: another physical box differs from
the trained ones in its size and its colours, while its form stays a box's. The preset
weighs the mean colour twice (``select_robust7.py``, chosen on inner folds that never hid a
physical box) and the size half. This rule weighs both colour groups and the size group
again, now with the new-object term in the loss.

Data, folds, fixed part
-----------------------
As ``select_robust14.py``; ``PRESETS["robust"]`` except the group weights named below.

Candidates (6, in this order)
-----------------------------
The colour groups' weights (``colour_mean``, ``colour_var``) multiplied by a factor in
(1, 0.5, 0.25), crossed with the size group's weight in (0.5, 0.25); the variance of mass
(2) and the form cues (0.25) as today. The first, factor 1 with size 0.5, is today's preset.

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
COLOUR_FACTORS = (1.0, 0.5, 0.25)
SIZE_WEIGHTS = (0.5, 0.25)
TITLE = ("# Robust preset: colour and size weights with new physical objects "
         "(benchmarks/select_robust15.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 6 candidates, in the order of the rule (colour factor outer, size inner)."""
    base = PRESETS["robust"]["group_scale"]
    out = []
    for factor in COLOUR_FACTORS:
        for size in SIZE_WEIGHTS:
            scale = {**base, "size": size}
            if factor != 1.0:  # a group the preset does not name weighs 1
                scale["colour_mean"] = base["colour_mean"] * factor
                scale["colour_var"] = base.get("colour_var", 1.0) * factor
            name = f"colour x{factor}, size {size}"
            out.append((name, {**PRESETS["robust"], "group_scale": scale}))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust15"))
    args = parser.parse_args()
    result = write_instance_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust15.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(instance_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
