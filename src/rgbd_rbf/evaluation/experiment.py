"""The paper's experiment on one split: sigma sweep (Fig. 10), Table IV and the baselines.

Arrays in, results out; the CLI writes them to files.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.evaluation.baselines import BaselineRow, compare_baselines, format_baselines
from rgbd_rbf.evaluation.sweep import SweepResult, sigma_sweep
from rgbd_rbf.evaluation.tables import TableIV, table_iv

__all__ = ["ExperimentResult", "run_experiment"]

#: Correct recognition of the paper's 1st configuration, whose coefficient is lost (Table IV).
PAPER_FIRST_COVERAGE = 0.6057


@dataclass(frozen=True)
class ExperimentResult:
    """Everything the experiment measured on one train/test split.

    Attributes
    ----------
    sweep : SweepResult
        Set metrics for each sigma coefficient (Fig. 10).
    table : TableIV
        The two configurations of Table IV.
    baselines : list of BaselineRow
        k-NN and SVM figures on the same split.
    coverage_at_2_1, mean_labels_at_2_1 : float
        The RBF sets' coverage and mean set size at coefficient 2.1.
    n_train, n_test : int
        Objects on each side of the split.

    Examples
    --------
    >>> from rgbd_rbf.evaluation.metrics import set_metrics
    >>> c = ["a", "b"]
    >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
    >>> hi = set_metrics(np.ones((2, 2), dtype=bool), c, c)
    >>> res = ExperimentResult(
    ...     SweepResult(np.array([0.5, 2.1]), [lo, hi]), table_iv((0.5, 2.1), (lo, hi)),
    ...     [BaselineRow("knn", 0.95, None, None, None)], 1.0, 2.0, n_train=4, n_test=2)
    >>> res.table.to_csv().splitlines()[3]
    'TOTAL,2,1,0,2,2'
    """

    sweep: SweepResult
    table: TableIV
    baselines: list[BaselineRow]
    coverage_at_2_1: float
    mean_labels_at_2_1: float
    n_train: int
    n_test: int

    def baselines_text(self) -> str:
        """Markdown: the RBF sets at 2.1, then the baseline rows.

        Examples
        --------
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> c = ["a", "b"]
        >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
        >>> hi = set_metrics(np.ones((2, 2), dtype=bool), c, c)
        >>> res = ExperimentResult(
        ...     SweepResult(np.array([0.5, 2.1]), [lo, hi]), table_iv((0.5, 2.1), (lo, hi)),
        ...     [BaselineRow("knn", 0.95, None, None, None)], 1.0, 2.0, n_train=4, n_test=2)
        >>> print(res.baselines_text().splitlines()[0])
        RBF sets at coefficient 2.1: coverage 100.00 %, 2.00 labels per object
        """
        return (
            f"RBF sets at coefficient 2.1: coverage {100 * self.coverage_at_2_1:.2f} %, "
            f"{self.mean_labels_at_2_1:.2f} labels per object\n\n"
            + format_baselines(self.baselines)
        )

    def to_json(self) -> str:
        """Return the whole result as one JSON document.

        Examples
        --------
        >>> from rgbd_rbf.evaluation.metrics import set_metrics
        >>> c = ["a", "b"]
        >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
        >>> hi = set_metrics(np.ones((2, 2), dtype=bool), c, c)
        >>> res = ExperimentResult(
        ...     SweepResult(np.array([0.5, 2.1]), [lo, hi]), table_iv((0.5, 2.1), (lo, hi)),
        ...     [BaselineRow("knn", 0.95, None, None, None)], 1.0, 2.0, n_train=4, n_test=2)
        >>> import json
        >>> doc = json.loads(res.to_json())
        >>> sorted(doc), doc["table_iv"]["2.1"]["overall"]["correct"]
        (['baselines', 'n_test', 'n_train', 'sweep', 'table_iv'], 2)
        """
        reports = dict(zip(self.sweep.coefficients, self.sweep.reports, strict=True))
        coefs = [self.table.coefficients[0], 2.1]
        summary = {
            "n_train": self.n_train,
            "n_test": self.n_test,
            "table_iv": {f"{c:g}": reports[c].to_dict() for c in coefs},
            "sweep": self.sweep.rows(),
            "baselines": [r.to_dict() for r in self.baselines],
        }
        return json.dumps(summary, indent=1) + "\n"


def run_experiment(
    X_train: np.ndarray,
    y_train: np.ndarray,
    X_test: np.ndarray,
    y_test: np.ndarray,
    *,
    coefficients: np.ndarray,
    groups: np.ndarray | None = None,
    progress: bool = False,
    **classifier_params: Any,
) -> ExperimentResult:
    """Run the sweep, build Table IV for 2.1 and the coefficient nearest 60.57 %, and baselines.

    Parameters
    ----------
    X_train, X_test : (n, 12) float64
        Signatures.
    y_train, y_test : (n,) labels
    coefficients : (m,) float64
        Sigma coefficients of the sweep; 2.1 (Table III's 2nd configuration) is always added.
    groups : (n_train,) array or None
        Calibration groups of the conformal baselines (neighbouring frames together), e.g.
        `rgbd_rbf.datasets.calibration_groups` of the training rows.
    progress : bool
        Progress bar on stderr.
    **classifier_params
        Further `RBFSetClassifier` parameters for every coefficient.

    Returns
    -------
    ExperimentResult

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = np.r_[rng.normal(0, 1, (20, 2)), rng.normal(6, 1, (20, 2))]
    >>> y = np.repeat(["a", "b"], 20)
    >>> r = run_experiment(X[::2], y[::2], X[1::2], y[1::2], coefficients=np.array([1.0, 4.0]))
    >>> sorted(float(c) for c in r.sweep.coefficients)
    [1.0, 2.1, 4.0]
    """
    coefs = np.unique(np.r_[coefficients, 2.1])
    sweep = sigma_sweep(
        X_train, y_train, X_test, y_test, coefs, progress=progress, **classifier_params
    )
    first = sweep.nearest_coverage(PAPER_FIRST_COVERAGE)
    reports = {float(c): r for c, r in zip(sweep.coefficients, sweep.reports, strict=True)}
    table = table_iv((first, 2.1), (reports[first], reports[2.1]))
    coverage = reports[2.1].overall.coverage or 0.0
    rows = compare_baselines(
        X_train, y_train, X_test, y_test, target_coverage=(coverage, 0.9), groups=groups
    )
    return ExperimentResult(
        sweep=sweep,
        table=table,
        baselines=rows,
        coverage_at_2_1=coverage,
        mean_labels_at_2_1=reports[2.1].overall.mean_labels or 0.0,
        n_train=len(y_train),
        n_test=len(y_test),
    )
