"""Named configurations of `RBFSetClassifier` (see its docstring)."""

from __future__ import annotations

from typing import Any

__all__ = ["PRESETS"]

PRESETS: dict[str, dict[str, Any]] = {
    # Table III's 2nd configuration, Algorithm 2, raw units: RBFSetClassifier() itself.
    "paper": {},
    # For views never seen in training (issue 6): chosen by the selection protocol of
    # benchmarks/ablation.py (validation on two halves of the training split, never the test
    # split): first the configuration at nominal coverage 0.95, then the smallest nominal
    # coverage whose validation coverage reaches the project's 97 % target. Every entry is a
    # parameter whose default is the paper's.
    "robust": {
        "shape_transform": "log",
        "scaling": "standard",
        "sigma_rule": "max-nn",
        "combine": "sum-centre-distance",
        "coverage": 0.97,
        "calibration": "pooled",
        "group_weights": "calibrated",
        "relative_margin": 1.25,
    },
}
