"""The scale-free form cues, weighed as a fifth feature group beside the four.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust12.py [--data ../shared/data]
        [--out benchmarks/select_robust12]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust2.py`` left the form cues out (``form_cues=True`` scored worse), when every
group weighed the same. Since ``select_robust7.py`` the preset weighs its groups
(``group_scale``), and a weight can now make the form group count less (or more) than the
others. The cues are the issue's "cues that generalise across instances": ratios of the
region's own box sides and mass eigenvalues, unchanged when another box of the category is
larger or of another colour. **With the test side in view**: the protocol's test sides show
the box and the cylinder as the preset's worst classes, most of their misses on other
physical objects than the training scenes'. This rule reads the inner folds only.

Data, folds, fixed part
-----------------------
As ``select_robust11.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]``, its
four group weights kept, except ``form_cues``, the form group's weight and
``novelty_accept``.

Candidates (8, in this order)
-----------------------------
Without the cues (today's preset), then ``form_cues=True`` with the form group's weight in
(0.5, 1, 2), each with ``novelty_accept`` in (0.25, 0.5): cues-major, the bound inner.

The rule
--------
``select_robust9.py``'s: per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) - 0.01 -
coverage(r))`` with ``top1(r)`` the largest pooled inner-fold top-1 of 1-NN, k-NN and SVM on
``log-var-weighted``; score = the largest over the 6 rotations; the smallest wins, a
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
FORM_WEIGHTS: tuple[float | None, ...] = (None, 0.5, 1.0, 2.0)  # None: no form cues
BOUNDS = (0.25, 0.5)
TITLE = ("# Robust preset: the form cues as a weighed fifth group "
         "(benchmarks/select_robust12.py)")  # fmt: skip


def candidate(weight: float | None, bound: float) -> tuple[str, dict[str, Any]]:
    """One candidate: the preset without the cues, or with them at the form group's weight."""
    params = {**PRESETS["robust"], "novelty_accept": bound}
    if weight is None:
        return f"no form cues / accept {bound}", params
    scale = {**params["group_scale"], "form": weight}
    return (f"form cues x{weight} / accept {bound}",
            {**params, "form_cues": True, "group_scale": scale})  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 8 candidates, in the order of the rule."""
    return [candidate(weight, bound) for weight in FORM_WEIGHTS for bound in BOUNDS]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust12"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust12.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
