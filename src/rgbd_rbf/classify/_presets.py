"""Named configurations of `RBFSetClassifier` (see its docstring)."""

from __future__ import annotations

from typing import Any

__all__ = ["PRESETS"]

PRESETS: dict[str, dict[str, Any]] = {
    # Table III's 2nd configuration, Algorithm 2, raw units: RBFSetClassifier() itself.
    "paper": {},
    # For views never seen in training (issue 13): chosen by benchmarks/select_preset.py, a
    # rule committed before it was run (nested validation: the inner folds of the training
    # side of every rotation of rgbd_rbf.datasets.shift_rotations, worst rotation decides;
    # no test side read), among 33 candidates (the 8 with a novelty test added in a second
    # round, after the first round's test figures were seen: disclosed in its docstring);
    # its figures are in benchmarks/select_preset.md.
    # Every entry is a parameter whose default is the paper's.
    "robust": {
        "shape_transform": "log",
        "scaling": "standard",
        "sigma_rule": "max-nn",
        "combine": "sum-centre-distance",
        "coverage": 0.99,
        "calibration": "global",
        "group_weights": None,
        "relative_margin": 1.1,
        "novelty": "nearest-node",
        "novelty_coverage": 0.97,
    },
}
