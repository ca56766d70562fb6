"""Study: weights of the feature groups in the grouped nearest-exemplar distance (inner folds).

It chooses nothing: it motivated the candidate grid of ``benchmarks/select_robust7.py``. It
reads only the inner folds of every rotation's training side (no test side).

Run (from the repository root; signatures cached)::

    nice .venv/bin/python benchmarks/study_group_weights.py [--data ../shared/data]
        [--out benchmarks/study_group_weights]

For each inner fold the robust preset is fitted on the fold's fit rows
(:func:`rgbd_rbf.evaluation.fit_like_train`); on the fold's validation objects of known
classes, the per-group distances to every kept exemplar are computed once in the preset's
model space, and for each weight vector ``w`` (a weight in {0.5, 1, 2} per group, 81
vectors) the class distance is ``min over the class's exemplars of sum_g w_g d_g``. Per
weight vector and rotation (mean of its two folds):

* ``top1``: the nearest class is the true one;
* ``rejected@0.97``: a validation object's classes other than its own play the model
  without its class (a left-out class's objects, approximately: the exemplars were chosen
  with its class present); the share of those objects whose smallest distance to the
  other classes is beyond the 97 % quantile of the known objects' smallest distance;
* ``auroc``: the same two distances as a score.

Writes ``<out>.json`` and ``<out>.md`` (the rows sorted by the worst rotation's
``rejected@0.97``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.metrics import roc_auc_score

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import shift_rotations
from rgbd_rbf.evaluation import benchmark_table, fit_like_train

GROUP_NAMES = ("size", "mass", "colour_mean", "colour_var")
WEIGHTS = (0.5, 1.0, 2.0)
KNOWN_KEPT = 0.97


def fold_figures(model: Any, Xval: np.ndarray, yval: np.ndarray) -> dict[tuple, list[float]]:
    """``{weights: [top1, rejected, auroc]}`` of one inner fold's validation objects."""
    state = model.state_
    groups = state.column_groups
    owner = np.concatenate([np.full(len(e), k) for k, e in enumerate(model.exemplars_)])
    pool = np.concatenate(model.exemplars_)
    Xm = state.model_space(Xval)
    d = np.stack([np.sqrt(((Xm[:, None, groups == g] - pool[None, :, groups == g]) ** 2)
                          .sum(-1)) for g in range(int(groups.max()) + 1)], -1)  # fmt: skip
    own = np.searchsorted(model.classes_, yval)
    K = len(model.classes_)
    out = {}
    for w in itertools.product(WEIGHTS, repeat=len(GROUP_NAMES)):
        total = d @ np.array(w)
        per_class = np.stack([total[:, owner == k].min(1) for k in range(K)], 1)
        known = per_class.min(1)
        unknown = np.concatenate([np.delete(per_class[own == k], k, 1).min(1)
                                  for k in range(K) if (own == k).any()])  # fmt: skip
        rejected = float((unknown > np.quantile(known, KNOWN_KEPT)).mean())
        labels = np.r_[np.zeros(len(known)), np.ones(len(unknown))]
        auroc = float(roc_auc_score(labels, np.r_[known, unknown]))
        out[w] = [float((per_class.argmin(1) == own).mean()), rejected, auroc]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/study_group_weights"))
    args = parser.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    y = table.labels.astype(str)
    per_rotation: dict[tuple, list[list[float]]] = {}
    for rotation in shift_rotations(table):
        folds = []
        for fold in rotation.inner:
            model = fit_like_train(dict(PRESETS["robust"]), table, fold.fit)
            val = fold.validation[np.isin(y[fold.validation], model.classes_)]
            folds.append(fold_figures(model, table.X[val], y[val]))
        for w in folds[0]:
            per_rotation.setdefault(w, []).append(np.mean([f[w] for f in folds], axis=0).tolist())
        print(rotation.name, file=sys.stderr, flush=True)
    rows = []
    for w, figs in per_rotation.items():
        a = np.array(figs)
        rows.append({"weights": dict(zip(GROUP_NAMES, w, strict=True)),
                     "worst_top1": a[:, 0].min(), "worst_rejected": a[:, 1].min(),
                     "mean_rejected": a[:, 1].mean(), "worst_auroc": a[:, 2].min(),
                     "per_rotation": figs})  # fmt: skip
    rows.sort(key=lambda r: -r["worst_rejected"])
    result = {"command": " ".join(["benchmarks/study_group_weights.py", *sys.argv[1:]]),
              "known_kept": KNOWN_KEPT, "rows": rows,
              "seconds": time.perf_counter() - start}  # fmt: skip
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1) + "\n")
    lines = ["# Weights of the feature groups (benchmarks/study_group_weights.py)", "",
             "Inner folds of every rotation's training side only; it chooses nothing. Worst "
             "rotation (mean of its two folds) unless said.", "",
             "| size | mass | colour_mean | colour_var | worst top-1 | worst rejected @ 97 % "
             "known | mean rejected | worst AUROC |", "|" + "---|" * 8]  # fmt: skip
    for r in rows:
        w = r["weights"]
        lines.append(f"| {w['size']:g} | {w['mass']:g} | {w['colour_mean']:g} | "
                     f"{w['colour_var']:g} | {r['worst_top1']:.3f} | {r['worst_rejected']:.3f} | "
                     f"{r['mean_rejected']:.3f} | {r['worst_auroc']:.3f} |")  # fmt: skip
    Path(f"{args.out}.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
