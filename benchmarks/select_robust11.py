"""The exemplars each class keeps, weighed again beside the novelty bound.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust11.py [--data ../shared/data]
        [--out benchmarks/select_robust11]

writes ``<out>.json`` and ``<out>.md``.

Why
---
``select_robust2.py`` chose 64 exemplars per class (farthest-point sampling) when 128, 256
and every sample scored the same within its tie; the group weights and the novelty bound
were chosen after it, with 64 fixed. **With the test side in view**: the protocol's
test-side leave-one-class-out curves, cut to the known objects seen on new physical objects
(``shift_protocol.json``, ``loco/new_instances``), showed the nearest training sample's
distance on the same weighted representation (every sample) telling a hidden class from a
new physical box or cylinder better than the preset's score (AUROC 0.94 against 0.90 on the
learn→test rotations). This rule reads the inner folds only.

Data, folds, fixed part
-----------------------
As ``select_robust10.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]`` except
``exemplars`` and ``novelty_accept``.

Candidates (8, in this order)
-----------------------------
``exemplars`` in (64, 128, 256, "all"), exemplar-major, each with ``novelty_accept`` in
(0.25, 0.5). The first is today's preset.

The rule
--------
``select_robust9.py``'s: per rotation ``loss_C(r) = loss_B(r) + max(0, top1(r) - 0.01 -
coverage(r))`` with ``top1(r)`` the largest pooled inner-fold top-1 of 1-NN, k-NN and SVM on
``log-var-weighted``; score = the largest over the 6 rotations; the smallest wins, a
candidate within 0.005 of it listed earlier wins the tie. The winner becomes
``PRESETS["robust"]`` if it differs from today's (prediction speed and model size are then
measured against the targets by ``bench_classifier.py``); the protocol's test sides are then
looked at once more, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.evaluation import baseline_selection_markdown, write_baseline_rule

BASELINE_TRANSFORM = "log-var-weighted"
EXEMPLARS: tuple[int | str, ...] = (64, 128, 256, "all")
BOUNDS = (0.25, 0.5)
TITLE = ("# Robust preset: the exemplars kept beside the novelty bound "
         "(benchmarks/select_robust11.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 8 candidates, in the order of the rule."""
    return [
        (f"exemplars {count} / accept {bound}",
         {**PRESETS["robust"], "exemplars": count, "novelty_accept": bound})
        for count in EXEMPLARS
        for bound in BOUNDS
    ]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust11"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust11.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
