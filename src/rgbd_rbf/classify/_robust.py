"""Per-class state beyond the paper: input transforms, per-class frames, calibrated thresholds.

Kept apart from `_estimator.py` so that the paper-faithful path stays short to read. Every
array here has one row per class in the order of ``classes_`` (``K`` classes, ``F`` columns,
``G`` groups).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ._calibrate import class_scale, conformal_threshold
from ._scores import DISTANCE_COMBINES

__all__ = ["LEARNED_ARRAYS", "ClassState", "merge_states"]

# Learned per-class arrays of a fitted RBFSetClassifier (saved by rgbd_rbf.persistence).
LEARNED_ARRAYS = (
    "class_shift_",
    "class_scale_",
    "group_weights_",
    "thresholds_",
    "calibration_scale_",
    "coverage_exact_",
    "n_calibration_",
)
# A lone unit-weight Gaussian answers 0.5 at sigma * sqrt(2 ln 2) from its centre: the
# uncalibrated distance threshold per group, the analogue of Algorithm 2's 0.5.
HALF_OUTPUT_DISTANCE = math.sqrt(2.0 * math.log(2.0))


@dataclass
class ClassState:
    """What one class adds besides its networks (one row of each `LEARNED_ARRAYS`)."""

    shift: np.ndarray  # (F,) class frame origin (zeros unless scaling="class")
    scale: np.ndarray  # (F,) class frame per-column spread (ones unless scaling="class")
    weights: np.ndarray  # (G,) group weights of the distance sum
    scores: np.ndarray | None  # (n_cal,) cross-fitted nonconformity, None if uncalibrated
    sigma: np.ndarray  # (G,) widths of the final networks
    index: np.ndarray | None = None  # (n_cal,) rows of fit's X behind ``scores``, in order


def group_weights(components: np.ndarray, mode: str | None) -> np.ndarray:
    """Per-group weights ``(G,)``: ones, or 1 / the 90th percentile of each group's distances."""
    if mode is None:
        return np.ones(components.shape[1])
    q = np.quantile(components, 0.9, axis=0)
    return 1.0 / np.where((q > 0) & np.isfinite(q), q, 1.0)


def default_threshold(state: ClassState, combine: str) -> float:
    """Uncalibrated nonconformity threshold: the analogue of 'every output ≥ 0.5'."""
    if combine in DISTANCE_COMBINES:
        return float(HALF_OUTPUT_DISTANCE * (state.weights * state.sigma).sum())
    return math.log(2.0)


def merge_states(model: object, states: list[ClassState], order: np.ndarray, first: bool) -> None:
    """Append the new classes' rows to the learned arrays (and calibrate them), then reorder.

    ``states`` follow the new classes as appended after the known ones; ``order`` sorts the
    concatenation like ``classes_``. The pooled threshold is set at the first fit only and
    then frozen, so adding a class later never moves the known classes' thresholds.
    """
    m: object = model
    coverage = m.coverage  # type: ignore[attr-defined]
    if first:
        m.pooled_threshold_, m.pooled_exact_ = _pooled(states, coverage)  # type: ignore[attr-defined]
    if not states:
        return  # only known classes trained further: their rows stay as they are
    rows = [_row(m, s) for s in states]
    for k, name in enumerate(LEARNED_ARRAYS):
        new = np.array([r[k] for r in rows])
        both = new if first else np.concatenate([getattr(m, name), new])
        setattr(m, name, both[order])


def _pooled(states: list[ClassState], coverage: float | None) -> tuple[float, bool]:
    """Threshold on the pooled normalised scores of the first fit's classes, and exactness."""
    if coverage is None:
        return math.nan, False
    pooled = np.concatenate(
        [s.scores / class_scale(s.scores) for s in states if s.scores is not None]
    )
    return conformal_threshold(pooled, coverage)


def _row(m: object, s: ClassState) -> tuple:
    """One class's row of every learned array."""
    coverage = m.coverage  # type: ignore[attr-defined]
    combine = m.combine  # type: ignore[attr-defined]
    if coverage is None or s.scores is None:
        thr, scale, exact, n_cal = default_threshold(s, combine), 1.0, False, 0
    else:
        pooled, pooled_exact = m.pooled_threshold_, m.pooled_exact_  # type: ignore[attr-defined]
        scale, n_cal = class_scale(s.scores), len(s.scores)
        thr, exact = pooled * scale, pooled_exact
        if m.calibration == "class":  # type: ignore[attr-defined]
            own, exact = conformal_threshold(s.scores, coverage)
            # too few scores for the finite-sample rank: borrow the pooled threshold
            thr = own if exact else thr
    return (s.shift, s.scale, s.weights, thr, scale, exact, n_cal)


def check_calibration_options(m: object) -> None:
    """Raise for option combinations that have no meaning."""
    if m.relative_margin == "auto" and m.coverage is None:  # type: ignore[attr-defined]
        raise InputError(
            "relative_margin='auto' calibrates the margin on the coverage calibration "
            "scores: it needs coverage=<float>; got coverage=None (or pass a float margin)"
        )
    weighted = m.group_weights is not None  # type: ignore[attr-defined]
    if weighted and (m.coverage is None or m.combine not in DISTANCE_COMBINES):  # type: ignore[attr-defined]
        raise InputError(
            "group_weights='calibrated' weighs the group distances by their calibration "
            "spread: it needs coverage=<float> and combine='sum-distance' or "
            f"'sum-centre-distance'; got coverage={m.coverage!r}, "  # type: ignore[attr-defined]
            f"combine={m.combine!r}"  # type: ignore[attr-defined]
        )
