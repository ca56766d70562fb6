"""The membership coverage, never searched since the first rule, beside the novelty bound.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side
(`rgbd_rbf.evaluation.select_with_baselines`).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_robust10.py [--data ../shared/data]
        [--out benchmarks/select_robust10]

writes ``<out>.json`` and ``<out>.md``.

Why
---
Every robust rule so far held ``coverage=0.99`` fixed (the split-conformal level of the class
thresholds, the membership test) and moved only the novelty test. On the inner folds every
known object that the preset empties is emptied by the novelty test (nearest-exemplar
distance), none by membership; and the novelty bound (``novelty_accept``) is what keeps the
unknown objects out. A tighter membership level rejects unknown objects by another score, so
the novelty bound may loosen, which keeps more known objects seen from a new side. **With the
test side in view**: the protocol's test-side rejection curves (``shift_protocol.json``,
already written) showed that a floor on the largest class score, just above the preset's
sets, rejects many more hidden-class objects for a fraction of a point of known coverage.
This rule reads the inner folds only.

Data, folds, fixed part
-----------------------
As ``select_robust9.py``: every labelled object of ``../shared/data``, the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; ``PRESETS["robust"]`` except
``coverage`` and ``novelty_accept``.

Candidates (15, in this order)
------------------------------
``coverage`` in (0.99, 0.98, 0.97, 0.96, 0.95), coverage-major, each with ``novelty_accept``
in (0.25, 0.5, None). The first is today's preset.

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
COVERAGES = (0.99, 0.98, 0.97, 0.96, 0.95)
BOUNDS = (0.25, 0.5, None)
TITLE = ("# Robust preset: the membership coverage beside the novelty bound "
         "(benchmarks/select_robust10.py)")  # fmt: skip


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The 15 candidates, in the order of the rule."""
    return [
        (f"coverage {level} / accept {bound}",
         {**PRESETS["robust"], "coverage": level, "novelty_accept": bound})
        for level in COVERAGES
        for bound in BOUNDS
    ]  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_robust10"))
    args = parser.parse_args()
    result = write_baseline_rule(
        candidates(), args.data, args.out, title=TITLE, transform=BASELINE_TRANSFORM,
        command=" ".join(["benchmarks/select_robust10.py", *sys.argv[1:]]),
        log=lambda text: print(text, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(baseline_selection_markdown(TITLE, result))


if __name__ == "__main__":
    main()
