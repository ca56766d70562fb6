"""Named configurations of `RBFSetClassifier` (see its docstring)."""

from __future__ import annotations

from typing import Any

__all__ = ["PRESETS"]

PRESETS: dict[str, dict[str, Any]] = {
    # Table III's 2nd configuration, Algorithm 2, raw units: RBFSetClassifier() itself.
    "paper": {},
    # For views never seen in training: chosen by benchmarks/select_robust.py (commit
    # 31d6df4: membership by the nearest kept sample, the global threshold, the
    # nearest-exemplar novelty test, no separate cascade), then re-chosen by
    # benchmarks/select_robust2.py (commit 6a86106, written before it was run; nested
    # validation on the inner folds of the training side of every rotation of
    # rgbd_rbf.datasets.shift_rotations, the worst rotation decides, no test side read)
    # among 24 candidates: the log of the size, variance-of-mass and colour-variance
    # columns ("log-var") over "log-positive" and "log-skew", 64 exemplars per class (128,
    # 256 and every sample scored the same within the tie), no form cues (they scored
    # worse), the novelty test at 99 % (99.5 % scored worse). Figures:
    # benchmarks/select_robust.md and benchmarks/select_robust2.md. Every entry is a
    # parameter whose default is the paper's. Then benchmarks/select_robust3.py (commit
    # b7d9d8d, written before it was run; the same folds, loss and tie rule) bounded the
    # novelty threshold by the unknown objects it accepts, each training class left out in
    # turn: novelty_accept 0.5 among None, 0.5, 0.25, 0.15, 0.10, 0.05, with the exemplar
    # test (the node test scored worse at every bound). Rerun, unchanged, once the desk
    # boxes' training views stopped running into the desk (benchmarks/select_box_crops.py):
    # novelty_accept 0.25. Then benchmarks/select_robust7.py (commit 8631ffe, written before
    # it was run; the same folds, the loss with the baseline term of select_robust5.py, the
    # tie rule) weighed the feature groups over 65 weight vectors: size 0.5, variance of mass
    # 2, mean colour 2, colour variance 1 (worst-rotation loss 0.382, today's equal weights
    # 0.516). benchmarks/select_robust6.py (commit 78f413b) kept one novelty distance for
    # every class (novelty_scale None). benchmarks/select_robust12.py (commit 5c07bdd, written
    # before it was run; the same folds, loss and tie) took the scale-free form cues as a
    # fifth group at half weight (worst-rotation loss 0.307 against 0.382 without them);
    # select_robust10.py and select_robust11.py had kept coverage 0.99 and 64 exemplars;
    # select_robust13.py (commit a0b118c, written before it was run) moved the
    # form group's weight to a quarter (0.266; 0.35 scored 0.294, 0.7 0.473).
    # benchmarks/select_robust14.py, 15 and 16 (training sides with new physical objects
    # hidden: pseudo-instances of the mOSD classes) kept it: exemplars, class-scaled
    # novelty, colour and size weights, and the Euclidean novelty distance scored worse.
    # benchmarks/select_robust17.py (commit 8890c73, the same loss) grouped the scene views
    # by pseudo-instance for calibration (a training choice, not a parameter:
    # rgbd_rbf.models.fitting.DEFAULT_GROUPING); select_robust18.py kept the bound under it;
    # select_robust19.py (commit 6b9fd7a, with the desk's scene honesty in the loss) kept
    # each scene view alone.
    "robust": {
        "shape_transform": "log-var",
        "scaling": "standard",
        "form_cues": True,
        "group_scale": {"size": 0.5, "mass": 2.0, "colour_mean": 2.0, "form": 0.25},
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
        "novelty_accept": 0.25,
        "cascade": False,
    },
}
# The robust preset with the five surface cues of the region's points
# (rgbd_rbf.features.surface_cues: how its normals gather into faces or spread) as a
# sixth group, "surface", at half weight: the choice of the second rule of
# benchmarks/study_surface_cues.py (commit 90dddc7, written before it was run; inner
# folds and hidden pseudo-instances of every rotation's training side). Its signatures
# have 17 columns (rgbd_rbf.datasets.FeatureSettings(surface=True)): rgbd-rbf train
# computes the cues for it, and the recognizer for every region it classifies.
PRESETS["robust-surface"] = {
    **PRESETS["robust"],
    "groups": {"size": [0, 1, 2], "mass": [3, 4, 5], "colour_mean": [6, 7, 8],
               "colour_var": [9, 10, 11], "surface": [12, 13, 14, 15, 16]},
    "group_scale": {**PRESETS["robust"]["group_scale"], "surface": 0.5},
}  # fmt: skip
