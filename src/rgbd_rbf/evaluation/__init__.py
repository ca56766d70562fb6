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

import importlib
from typing import Any

from rgbd_rbf.evaluation.baselines import (
    BaselineRow,
    compare_baselines,
    format_baselines,
    make_baselines,
)
from rgbd_rbf.evaluation.conformal import (
    SplitConformalClassifier,
    calibration_split,
    conformal_quantile,
)
from rgbd_rbf.evaluation.metrics import (
    SetMetrics,
    SetReport,
    UnknownMetrics,
    set_metrics,
    top1_accuracy,
)
from rgbd_rbf.evaluation.sweep import SWEEP_COLUMNS, SweepResult, default_coefficients, sigma_sweep
from rgbd_rbf.evaluation.tables import PAPER_TABLE_IV, TableIV, table_iv

__all__ = [
    "PAPER_TABLE_IV",
    "SWEEP_COLUMNS",
    "BaselineRow",
    "SetMetrics",
    "SetReport",
    "SplitConformalClassifier",
    "SweepResult",
    "TableIV",
    "UnknownMetrics",
    "calibration_split",
    "compare_baselines",
    "conformal_quantile",
    "default_coefficients",
    "format_baselines",
    "make_baselines",
    "set_metrics",
    "sigma_sweep",
    "table_iv",
    "top1_accuracy",
]

# Modules written alongside this package (segmentation quality, multi-view fusion curves,
# rejection studies): their public names are served lazily, so importing this package stays
# cheap and does not depend on them.
_LAZY_MODULES = (
    "rgbd_rbf.evaluation.segmentation",
    "rgbd_rbf.evaluation.fusion",
    "rgbd_rbf.evaluation.rejection",
)


def __getattr__(name: str) -> Any:
    for module_name in _LAZY_MODULES:
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as err:
            if err.name != module_name:
                raise
            continue
        if name in getattr(module, "__all__", ()):
            return getattr(module, name)
    raise AttributeError(f"module 'rgbd_rbf.evaluation' has no attribute {name!r}")


def __dir__() -> list[str]:
    names = list(__all__)
    for module_name in _LAZY_MODULES:
        try:
            names += getattr(importlib.import_module(module_name), "__all__", [])
        except ModuleNotFoundError:
            continue
    return sorted(names)
