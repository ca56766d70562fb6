"""Choose each baseline's representation again, the preset's form cues among the candidates.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. It reads only the inner folds of each rotation's training side.

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/select_baselines2.py [--data ../shared/data]
        [--out benchmarks/select_baselines2]

writes ``<out>.json`` (its ``stage_D`` entry is what ``benchmarks/shift_protocol.py
--selection`` reads) and ``<out>.md``.

Why
---
Since ``benchmarks/select_robust12.py`` the robust preset appends the seven scale-free form
cues as a fifth group at half weight. The baselines must be offered those columns too, or the
comparison flatters the preset: ``"log-var-weighted-form"`` appends the cues
(`rgbd_rbf.evaluation.FormCues`), logs and standardises as ``"log-var"``, and weighs every
group as the preset does (tested equal to the preset's model space).

Rule
----
``benchmarks/select_baselines.py``'s, unchanged but for the candidates
(:func:`rgbd_rbf.evaluation.choose_baseline_transforms`): the 6 rotations of
:func:`rgbd_rbf.datasets.shift_rotations`, 2 inner folds each; for each baseline (1-NN, k-NN
with k = 5, SVM) every transform of ``BASELINE_TRANSFORMS`` (``none``, ``log``, ``log-var``,
``log-positive``, ``log-skew``, ``log-var-weighted``, ``log-var-weighted-form``) is fitted on
each fold's fit rows and scored by its top-1 on the fold's validation rows of known classes
(pooled per rotation); the transform of largest worst-rotation top-1 wins, ties within 0.005
to the one listed earlier. The protocol then evaluates each baseline on its winner, test
sides looked at once, to report.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from rgbd_rbf.evaluation import BASELINE_TRANSFORMS, transform_rule_markdown, write_transform_rule

TITLE = "# Baselines' representations (benchmarks/select_baselines2.py)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_baselines2"))
    args = parser.parse_args()
    result = write_transform_rule(
        args.data, args.out, transforms=BASELINE_TRANSFORMS, title=TITLE,
        command=" ".join(["benchmarks/select_baselines2.py", *sys.argv[1:]]),
    )  # fmt: skip
    print(transform_rule_markdown(TITLE, result))


if __name__ == "__main__":
    main()
