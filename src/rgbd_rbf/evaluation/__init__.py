"""Evaluation: set metrics, Table IV, the sigma sweep (Fig. 10) and the baselines.

Everything here takes and returns arrays (and text); files are written by the CLI.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.evaluation import set_metrics
>>> set_metrics(np.array([[True, True]]), ["cup"], ["cup", "box"]).overall.multi_labelled
1
"""

from __future__ import annotations

from rgbd_rbf.evaluation.baselines import (
    BaselineRow,
    compare_baselines,
    format_baselines,
    log_shape_1nn,
    make_baselines,
    nearest_sample_distance,
)
from rgbd_rbf.evaluation.conformal import (
    FoldConformalClassifier,
    SplitConformalClassifier,
    calibration_split,
    conformal_quantile,
)
from rgbd_rbf.evaluation.experiment import ExperimentResult, run_experiment
from rgbd_rbf.evaluation.fusion import (
    FUSION_COLUMNS,
    association_report,
    draw_view_groups,
    evaluate_fused,
    fuse_view_groups,
    fusion_curve,
    fusion_table,
)
from rgbd_rbf.evaluation.metrics import (
    SetMetrics,
    SetReport,
    UnknownMetrics,
    set_metrics,
    top1_accuracy,
)
from rgbd_rbf.evaluation.rejection import (
    RejectionCurve,
    RejectionStudy,
    add_class_check,
    leave_one_class_out,
    rejection_at_threshold,
    rejection_curve,
    rejection_table,
)
from rgbd_rbf.evaluation.segmentation import (
    PlaneAgreement,
    SegmentationQuality,
    plane_agreement,
    segmentation_quality,
    summarize_quality,
)
from rgbd_rbf.evaluation.sweep import SWEEP_COLUMNS, SweepResult, default_coefficients, sigma_sweep
from rgbd_rbf.evaluation.tables import PAPER_TABLE_IV, TableIV, table_iv

__all__ = [
    "FUSION_COLUMNS",
    "PAPER_TABLE_IV",
    "SWEEP_COLUMNS",
    "BaselineRow",
    "ExperimentResult",
    "FoldConformalClassifier",
    "PlaneAgreement",
    "RejectionCurve",
    "RejectionStudy",
    "SegmentationQuality",
    "SetMetrics",
    "SetReport",
    "SplitConformalClassifier",
    "SweepResult",
    "TableIV",
    "UnknownMetrics",
    "add_class_check",
    "association_report",
    "calibration_split",
    "compare_baselines",
    "conformal_quantile",
    "default_coefficients",
    "draw_view_groups",
    "evaluate_fused",
    "format_baselines",
    "fuse_view_groups",
    "fusion_curve",
    "fusion_table",
    "leave_one_class_out",
    "log_shape_1nn",
    "make_baselines",
    "nearest_sample_distance",
    "plane_agreement",
    "rejection_at_threshold",
    "rejection_curve",
    "rejection_table",
    "run_experiment",
    "segmentation_quality",
    "set_metrics",
    "sigma_sweep",
    "summarize_quality",
    "table_iv",
    "top1_accuracy",
]
