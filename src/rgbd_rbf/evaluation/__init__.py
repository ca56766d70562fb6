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

from rgbd_rbf.evaluation.baseline_rules import (
    BASELINE_KINDS,
    BASELINE_MARGIN,
    baseline_selection_markdown,
    baseline_top1,
    choose_baseline_transforms,
    run_rule,
    select_with_baselines,
    transform_rule_markdown,
    with_baseline_term,
    write_baseline_rule,
    write_transform_rule,
)
from rgbd_rbf.evaluation.baselines import (
    BaselineRow,
    compare_baselines,
    format_baselines,
    log_shape_1nn,
    make_baselines,
    nearest_sample_distance,
    transformed_baseline,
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
from rgbd_rbf.evaluation.instance_rules import (
    INSTANCE_CLUSTERS,
    WRONG_SINGLETON_TARGET,
    instance_holdout_figures,
    instance_selection_markdown,
    mosd_rows,
    pseudo_instances,
    select_with_instances,
    with_instance_term,
    write_instance_rule,
)
from rgbd_rbf.evaluation.metrics import (
    SetMetrics,
    SetReport,
    UnknownMetrics,
    set_metrics,
    top1_accuracy,
)
from rgbd_rbf.evaluation.model_evaluation import Evaluation, evaluate, report_text
from rgbd_rbf.evaluation.protocol import (
    KNOWN_FLOOR,
    PooledRejection,
    choose_candidate,
    fit_like_train,
    model_figures,
    relative_folds,
    set_errors,
    set_figures,
    shortfall,
    singleton_sets,
    summarize_rotations,
    thin_curve,
    validation_figures,
)
from rgbd_rbf.evaluation.protocol_report import protocol_markdown
from rgbd_rbf.evaluation.rejection import (
    RejectionCurve,
    RejectionStudy,
    add_class_check,
    leave_one_class_out,
    rejection_at_threshold,
    rejection_curve,
    rejection_table,
)
from rgbd_rbf.evaluation.representations import (
    BASELINE_TRANSFORMS,
    ColumnLog,
    FormCues,
    GroupWeights,
)
from rgbd_rbf.evaluation.segmentation import (
    PlaneAgreement,
    SegmentationQuality,
    plane_agreement,
    segmentation_quality,
    summarize_quality,
)
from rgbd_rbf.evaluation.selection import (
    ACCEPT_TARGET,
    SELECTION_TARGETS,
    SELECTION_TIE,
    benchmark_table,
    candidates_table,
    earliest_best,
    report_figures,
    run_candidates,
    score_candidate,
    selection_loss,
    unknown_accepted,
)
from rgbd_rbf.evaluation.sweep import SWEEP_COLUMNS, SweepResult, default_coefficients, sigma_sweep
from rgbd_rbf.evaluation.tables import PAPER_TABLE_IV, TableIV, table_iv

__all__ = [
    "ACCEPT_TARGET",
    "BASELINE_KINDS",
    "BASELINE_MARGIN",
    "BASELINE_TRANSFORMS",
    "FUSION_COLUMNS",
    "INSTANCE_CLUSTERS",
    "KNOWN_FLOOR",
    "PAPER_TABLE_IV",
    "SELECTION_TARGETS",
    "SELECTION_TIE",
    "SWEEP_COLUMNS",
    "WRONG_SINGLETON_TARGET",
    "BaselineRow",
    "ColumnLog",
    "Evaluation",
    "ExperimentResult",
    "FoldConformalClassifier",
    "FormCues",
    "GroupWeights",
    "PlaneAgreement",
    "PooledRejection",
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
    "baseline_selection_markdown",
    "baseline_top1",
    "benchmark_table",
    "calibration_split",
    "candidates_table",
    "choose_baseline_transforms",
    "choose_candidate",
    "compare_baselines",
    "conformal_quantile",
    "default_coefficients",
    "draw_view_groups",
    "earliest_best",
    "evaluate",
    "evaluate_fused",
    "fit_like_train",
    "format_baselines",
    "fuse_view_groups",
    "fusion_curve",
    "fusion_table",
    "instance_holdout_figures",
    "instance_selection_markdown",
    "leave_one_class_out",
    "log_shape_1nn",
    "make_baselines",
    "model_figures",
    "mosd_rows",
    "nearest_sample_distance",
    "plane_agreement",
    "protocol_markdown",
    "pseudo_instances",
    "rejection_at_threshold",
    "rejection_curve",
    "rejection_table",
    "relative_folds",
    "report_figures",
    "report_text",
    "run_candidates",
    "run_experiment",
    "run_rule",
    "score_candidate",
    "segmentation_quality",
    "select_with_baselines",
    "select_with_instances",
    "selection_loss",
    "set_errors",
    "set_figures",
    "set_metrics",
    "shortfall",
    "sigma_sweep",
    "singleton_sets",
    "summarize_quality",
    "summarize_rotations",
    "table_iv",
    "thin_curve",
    "top1_accuracy",
    "transform_rule_markdown",
    "transformed_baseline",
    "unknown_accepted",
    "validation_figures",
    "with_baseline_term",
    "with_instance_term",
    "write_baseline_rule",
    "write_instance_rule",
    "write_transform_rule",
]
