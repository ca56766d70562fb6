"""Named configurations of `RBFSetClassifier` (see its docstring)."""

from __future__ import annotations

from typing import Any

__all__ = ["PRESETS"]

PRESETS: dict[str, dict[str, Any]] = {
    # Table III's 2nd configuration, Algorithm 2, raw units: RBFSetClassifier() itself.
    "paper": {},
    # For views never seen in training: chosen by benchmarks/select_robust.py (commit
    # 31d6df4, written before it was run; nested validation on the inner folds of the
    # training side of every rotation of rgbd_rbf.datasets.shift_rotations, the worst
    # rotation decides, no test side read): stage A picked the log of every positive column
    # and membership by the nearest of 64 kept samples per class, stage B the global
    # threshold with a nearest-exemplar novelty test at 99 %, stage C no separate cascade
    # (with one global threshold predict already answers the nearest exemplar's class).
    # Figures: benchmarks/select_robust.md. Every entry is a parameter whose default is the
    # paper's.
    "robust": {
        "shape_transform": "log-positive",
        "scaling": "standard",
        "sigma_rule": "max-nn",
        "combine": "sum-centre-distance",
        "coverage": 0.99,
        "calibration": "global",
        "group_weights": None,
        "relative_margin": 1.1,
        "exemplars": 64,
        "membership": "exemplars",
        "novelty": "nearest-exemplar",
        "novelty_coverage": 0.99,
        "cascade": False,
    },
}
