"""The sigma sweep of Fig. 10: one trained classifier per sigma coefficient.

Section VI-C of the paper varies the coefficient that multiplies every network's estimated
sigma (eq. 5) from 0.2 to 8 with all other parameters of Table III fixed, and plots the false
negatives and the false positives (multi-labelled objects), and the mean number of labels per
object. The networks are trained once per coefficient.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.metrics import SetReport, set_metrics

__all__ = ["SWEEP_COLUMNS", "SweepResult", "default_coefficients", "sigma_sweep"]

SWEEP_COLUMNS = (
    "sigma_coef",
    "n",
    "correct",
    "multi_labelled",
    "empty",
    "coverage",
    "false_negative_rate",
    "multi_label_rate",
    "mean_labels",
)


def default_coefficients(start: float = 0.2, stop: float = 8.0, num: int = 25) -> np.ndarray:
    """Log-spaced sigma coefficients, ``start`` … ``stop`` inclusive (the paper's 0.2 … 8).

    Raises
    ------
    InputError
        If ``start`` or ``stop`` is not positive, ``stop < start``, or ``num < 1``.

    Examples
    --------
    >>> default_coefficients(0.5, 2.0, 3).tolist()
    [0.5, 1.0, 2.0]
    """
    if not (0 < start <= stop) or num < 1:
        raise InputError(
            f"sigma coefficients need 0 < start <= stop and num >= 1; "
            f"got start={start}, stop={stop}, num={num}"
        )
    return np.geomspace(start, stop, int(num))


@dataclass(frozen=True)
class SweepResult:
    """Set metrics on the test objects for each sigma coefficient.

    Attributes
    ----------
    coefficients : (m,) float64
        The sigma coefficients, in the order given.
    reports : list of SetReport
        One per coefficient.

    Examples
    --------
    >>> from rgbd_rbf.evaluation.metrics import set_metrics
    >>> rep = set_metrics(np.array([[True, True], [False, True]]), ["a", "a"], ["a", "b"])
    >>> res = SweepResult(np.array([1.0]), [rep])
    >>> res.false_negative_rate.tolist(), res.multi_label_rate.tolist()
    ([0.5], [0.5])
    """

    coefficients: np.ndarray
    reports: list[SetReport]

    def _overall(self, name: str) -> np.ndarray:
        return np.array([getattr(r.overall, name) for r in self.reports], dtype=float)

    @property
    def coverage(self) -> np.ndarray:
        """``(m,)`` correct / n: the paper's correct recognition rate."""
        return self._overall("coverage")

    @property
    def false_negative_rate(self) -> np.ndarray:
        """``(m,)`` false negatives / n."""
        rate: np.ndarray = self._overall("false_negatives") / self._overall("n")
        return rate

    @property
    def multi_label_rate(self) -> np.ndarray:
        """``(m,)`` multi-labelled / n: the paper's false positives, as a share of all objects."""
        rate: np.ndarray = self._overall("multi_labelled") / self._overall("n")
        return rate

    @property
    def mean_labels(self) -> np.ndarray:
        """``(m,)`` mean number of labels per object (Fig. 10, second plot)."""
        return self._overall("mean_labels")

    def nearest_coverage(self, target: float) -> float:
        """Return the coefficient whose coverage is nearest ``target`` (a fraction).

        Examples
        --------
        >>> c = ["a", "b"]
        >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
        >>> res = SweepResult(np.array([0.5, 2.1]), [lo, set_metrics(np.ones((2, 2), bool), c, c)])
        >>> res.nearest_coverage(0.6), res.nearest_coverage(0.9)
        (0.5, 2.1)
        """
        return float(self.coefficients[int(np.argmin(np.abs(self.coverage - target)))])

    def rows(self) -> list[dict[str, float | int | None]]:
        """One dict per coefficient with the keys of :data:`SWEEP_COLUMNS`.

        Examples
        --------
        >>> c = ["a", "b"]
        >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
        >>> res = SweepResult(np.array([0.5, 2.1]), [lo, set_metrics(np.ones((2, 2), bool), c, c)])
        >>> row = res.rows()[1]
        >>> row["sigma_coef"], row["coverage"], row["multi_label_rate"], row["mean_labels"]
        (2.1, 1.0, 1.0, 2.0)
        """
        out = []
        for coef, rep, fnr, mlr in zip(
            self.coefficients,
            self.reports,
            self.false_negative_rate,
            self.multi_label_rate,
            strict=True,
        ):
            o = rep.overall
            out.append(
                dict(
                    zip(
                        SWEEP_COLUMNS,
                        (
                            float(coef),
                            o.n,
                            o.correct,
                            o.multi_labelled,
                            o.empty,
                            o.coverage,
                            float(fnr),
                            float(mlr),
                            o.mean_labels,
                        ),
                        strict=True,
                    )
                )
            )
        return out

    def to_csv(self) -> str:
        """Return the sweep as CSV text, header :data:`SWEEP_COLUMNS`.

        Examples
        --------
        >>> c = ["a", "b"]
        >>> lo = set_metrics(np.array([[True, False], [False, False]]), c, c)
        >>> res = SweepResult(np.array([0.5, 2.1]), [lo, set_metrics(np.ones((2, 2), bool), c, c)])
        >>> print(res.to_csv().splitlines()[1])
        0.5,2,1,0,1,0.5,0.5,0.0,0.5
        """
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=SWEEP_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.rows())
        return buf.getvalue()


def _default_factory(**params: Any) -> Callable[[float], Any]:
    from rgbd_rbf.classify import RBFSetClassifier

    return lambda coef: RBFSetClassifier(sigma_coef=coef, **params)


def sigma_sweep(
    X_train: np.ndarray,
    y_train: Sequence[Any] | np.ndarray,
    X_test: np.ndarray,
    y_test: Sequence[Any] | np.ndarray,
    coefficients: Sequence[float] | np.ndarray | None = None,
    *,
    make_model: Callable[[float], Any] | None = None,
    progress: bool = False,
    **model_params: Any,
) -> SweepResult:
    """Train one classifier per sigma coefficient and measure its label sets on the test objects.

    Parameters
    ----------
    X_train : (n_train, d) float64
        Training signatures (paper units or SI, as the model expects).
    y_train : (n_train,) labels
    X_test : (n_test, d) float64
    y_test : (n_test,) labels
        Labels unknown to the model are counted apart (``SetReport.unknown``).
    coefficients : (m,) float, optional
        Sigma coefficients; default :func:`default_coefficients` (25 points, 0.2 … 8).
    make_model : callable, optional
        ``coef -> unfitted estimator`` with ``fit``, ``predict_set`` and ``classes_``;
        default ``RBFSetClassifier(sigma_coef=coef, **model_params)``.
    progress : bool
        Show a tqdm progress bar on stderr.
    **model_params
        Passed to ``RBFSetClassifier`` when ``make_model`` is not given.

    Returns
    -------
    SweepResult

    Examples
    --------
    >>> from sklearn.neighbors import RadiusNeighborsClassifier
    >>> class Sets(RadiusNeighborsClassifier):
    ...     def predict_set(self, X):  # every class with a training point within the radius
    ...         return np.asarray(self.predict_proba(X)) > 0
    >>> X = np.array([[0.0], [1.0], [2.0], [3.0]])
    >>> y = ["a", "a", "b", "b"]
    >>> res = sigma_sweep(X, y, X, y, [0.5, 1.5],
    ...                   make_model=lambda c: Sets(radius=c, outlier_label="most_frequent"))
    >>> res.mean_labels.tolist()
    [1.0, 1.5]
    """
    coefs = default_coefficients() if coefficients is None else np.asarray(coefficients, float)
    if coefs.ndim != 1 or coefs.size == 0 or np.any(~np.isfinite(coefs)) or np.any(coefs <= 0):
        raise InputError(f"sigma coefficients must be positive finite numbers; got {coefs!r}")
    factory = make_model or _default_factory(**model_params)
    from tqdm.auto import tqdm

    reports = []
    for coef in tqdm(coefs, desc="sigma sweep", unit="coef", disable=not progress):
        model = factory(float(coef)).fit(X_train, y_train)
        reports.append(set_metrics(model.predict_set(X_test), y_test, model.classes_))
    return SweepResult(coefs, reports)
