"""Baselines in the same harness and split: k-NN and SVM, top-1 and split-conformal sets.

Both see the same 12-number signatures, standardised inside a scikit-learn ``Pipeline`` (the
signature mixes centimetres, squared centimetres and degrees). Their conformal sets are
calibrated to the coverage the RBF sets reach, so the mean set sizes compare like with like.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import FunctionTransformer, StandardScaler
from sklearn.svm import SVC

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.conformal import SplitConformalClassifier
from rgbd_rbf.evaluation.metrics import set_metrics, top1_accuracy
from rgbd_rbf.evaluation.representations import (
    BASELINE_TRANSFORMS,
    LOG_FLOOR,
    ColumnLog,
    FormCues,
    GroupWeights,
    preset_group_weights,
)
from rgbd_rbf.features import FEATURE_GROUPS

__all__ = [
    "BASELINE_TRANSFORMS",
    "BaselineRow",
    "ColumnLog",
    "PlattSVC",
    "compare_baselines",
    "format_baselines",
    "log_shape_1nn",
    "make_baselines",
    "nearest_sample_distance",
    "transformed_baseline",
]


def make_baselines(random_state: int = 0, n_neighbors: int = 5) -> dict[str, tuple[object, object]]:
    """Return the unfitted baselines by name: ``(point model, probabilistic model)``.

    ``knn``: k = 5, both roles. ``svm``: RBF kernel, C = 10; its probabilities come from
    Platt scaling on internal 5-fold cross-validation (``CalibratedClassifierCV``).

    Examples
    --------
    >>> sorted(make_baselines())
    ['knn', 'svm']
    """
    knn = make_pipeline(StandardScaler(), KNeighborsClassifier(n_neighbors=n_neighbors))
    svm = make_pipeline(StandardScaler(), SVC(C=10.0, random_state=random_state))
    svm_proba = make_pipeline(StandardScaler(), PlattSVC(C=10.0, random_state=random_state))
    return {"knn": (knn, knn), "svm": (svm, svm_proba)}


# Below any real size (m) or variance of mass (m²): a flat object's variance of exactly 0
# would otherwise give -inf.


def _log_shape_columns(X: np.ndarray) -> np.ndarray:
    """Return a copy of the 12-column signatures with the log of the size and mass columns."""
    out = np.array(X, dtype=np.float64, copy=True)
    columns = [*FEATURE_GROUPS["size"], *FEATURE_GROUPS["mass"]]
    out[:, columns] = np.log(np.maximum(out[:, columns], LOG_FLOOR))
    return out


def log_shape_1nn() -> Pipeline:
    """Return plain 1-NN on standardised signatures whose size and mass are taken in log.

    The strongest simple baseline on a shift of viewpoint: the same transform as
    ``RBFSetClassifier(shape_transform="log", scaling="standard")``, then one nearest
    neighbour. It needs the 12-column signature of :data:`rgbd_rbf.features.SIGNATURE_NAMES`.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = np.abs(rng.normal(1.0, 0.1, (20, 12)))
    >>> X[10:, :3] *= 3.0
    >>> y = np.array(["cup"] * 10 + ["box"] * 10)
    >>> log_shape_1nn().fit(X, y).predict(X[[0, 15]]).tolist()
    ['cup', 'box']
    """
    return make_pipeline(
        FunctionTransformer(_log_shape_columns),
        StandardScaler(),
        KNeighborsClassifier(n_neighbors=1),
    )


#: The monotone per-column transforms a baseline may use before standardisation (the
#: classifier's ``shape_transform`` candidates, so that both are compared on the same terms).
def transformed_baseline(kind: str, transform: str, random_state: int = 0) -> Pipeline:
    """Return a baseline on log-transformed, standardised signatures.

    Parameters
    ----------
    kind : {"1-nn", "k-nn", "svm", "svm-proba"}
        One nearest neighbour, k = 5 neighbours, an RBF-kernel SVC (C = 10), or that SVC
        with Platt probabilities (for conformal sets).
    transform : str
        One of `BASELINE_TRANSFORMS` (see `ColumnLog`); ``"log-var-weighted"`` is
        ``"log-var"`` with the robust preset's weights of the signature's groups applied to
        the standardised columns (`GroupWeights`); ``"log-var-weighted-form"`` first appends
        the form cues (`FormCues`) and weighs their group too: the classifier's own columns.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = np.abs(rng.normal(1.0, 0.1, (20, 12)))
    >>> X[10:, :3] *= 3.0
    >>> y = np.array(["cup"] * 10 + ["box"] * 10)
    >>> transformed_baseline("1-nn", "log-var").fit(X, y).predict(X[[0, 15]]).tolist()
    ['cup', 'box']
    """
    models: dict[str, Any] = {
        "1-nn": lambda: KNeighborsClassifier(n_neighbors=1),
        "k-nn": lambda: KNeighborsClassifier(n_neighbors=5),
        "svm": lambda: SVC(C=10.0, random_state=random_state),
        "svm-proba": lambda: PlattSVC(C=10.0, random_state=random_state),
    }
    if kind not in models:
        raise InputError(f"kind must be one of {sorted(models)}; got {kind!r}")
    steps: list[Any] = [ColumnLog(transform), StandardScaler()]
    if transform == "log-var-weighted":
        steps.append(GroupWeights(preset_group_weights()))
    if transform == "log-var-weighted-form":  # the preset's own 19 columns, weighed as it does
        steps = [FormCues(), *steps, GroupWeights(preset_group_weights(form=True))]
    return make_pipeline(*steps, models[kind]())


class PlattSVC(ClassifierMixin, BaseEstimator):  # type: ignore[misc, unused-ignore]
    """SVC with probabilities from Platt scaling on internal cross-validation.

    ``CalibratedClassifierCV(SVC(), ensemble=False)`` with as many folds as the rarest class
    allows (at most 5, at least 2), so it also runs on the small shipped sample.

    Parameters
    ----------
    C : float
    random_state : int

    Examples
    --------
    >>> X = np.r_[np.zeros((4, 1)), np.ones((4, 1))] + np.arange(8)[:, None] * 0.01
    >>> PlattSVC().fit(X, list("aaaabbbb")).predict_proba(X).shape
    (8, 2)
    """

    def __init__(self, C: float = 10.0, random_state: int = 0) -> None:
        self.C = C
        self.random_state = random_state

    def fit(self, X: np.ndarray, y: Sequence[Any] | np.ndarray) -> PlattSVC:
        """Fit the SVC and its Platt calibration.

        Examples
        --------
        >>> X = np.r_[np.zeros((4, 1)), np.ones((4, 1))] + np.arange(8)[:, None] * 0.01
        >>> svc = PlattSVC().fit(X, list("aaaabbbb"))
        >>> svc.classes_.tolist()
        ['a', 'b']
        """
        _, counts = np.unique(np.asarray(y).astype(str), return_counts=True)
        folds = int(min(5, counts.min()))
        svc = SVC(C=self.C, random_state=self.random_state)
        if folds < 2:  # a class with one object: no fold to calibrate on
            raise InputError(
                f"Platt scaling needs at least 2 training objects per class; the rarest "
                f"class has {counts.min()}"
            )
        self.model_ = CalibratedClassifierCV(svc, cv=folds, ensemble=False).fit(X, y)
        self.classes_ = self.model_.classes_
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        """Return ``(n, K)`` calibrated probabilities, columns in ``classes_``.

        Examples
        --------
        >>> X = np.r_[np.zeros((4, 1)), np.ones((4, 1))] + np.arange(8)[:, None] * 0.01
        >>> svc = PlattSVC().fit(X, list("aaaabbbb"))
        >>> p = svc.predict_proba(np.array([[0.0], [1.0]]))
        >>> p.shape, bool(np.allclose(p.sum(axis=1), 1.0)), bool(p[0, 0] > p[0, 1])
        ((2, 2), True, True)
        """
        proba: np.ndarray = self.model_.predict_proba(X)
        return proba

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Return the most probable class.

        Examples
        --------
        >>> X = np.r_[np.zeros((4, 1)), np.ones((4, 1))] + np.arange(8)[:, None] * 0.01
        >>> svc = PlattSVC().fit(X, list("aaaabbbb"))
        >>> svc.predict(np.array([[0.0], [1.05]])).tolist()
        ['a', 'b']
        """
        labels: np.ndarray = self.model_.predict(X)
        return labels


@dataclass(frozen=True)
class BaselineRow:
    """One method's figures on the test objects.

    Attributes
    ----------
    method : str
    top1_accuracy : float or None
        Point predictions (None for the RBF sets, which have no single answer here).
    target_coverage : float or None
        The coverage the conformal sets were calibrated to (1 - alpha).
    coverage : float or None
        Share of test objects whose set holds the true label.
    mean_labels : float or None
        Mean set size.

    Examples
    --------
    >>> BaselineRow("knn", 0.9, None, None, None).to_dict()["top1_accuracy"]
    0.9
    """

    method: str
    top1_accuracy: float | None
    target_coverage: float | None
    coverage: float | None
    mean_labels: float | None

    def to_dict(self) -> dict[str, object]:
        """Return the JSON form.

        Examples
        --------
        >>> BaselineRow("split conformal", 0.8, 0.9, 0.91, 1.4).to_dict()
        ... # doctest: +NORMALIZE_WHITESPACE
        {'method': 'split conformal', 'top1_accuracy': 0.8, 'target_coverage': 0.9,
         'coverage': 0.91, 'mean_labels': 1.4}
        """
        return asdict(self)


def compare_baselines(
    X_train: np.ndarray,
    y_train: Sequence[Any] | np.ndarray,
    X_test: np.ndarray,
    y_test: Sequence[Any] | np.ndarray,
    *,
    target_coverage: float | Sequence[float],
    groups: Sequence[Any] | np.ndarray | None = None,
    random_state: int = 0,
) -> list[BaselineRow]:
    """Top-1 accuracy and split-conformal sets of k-NN and SVM on the same split.

    Parameters
    ----------
    X_train, y_train, X_test, y_test
        Signatures ``(n, 12)`` and labels, as given to the RBF classifier. Test objects whose
        label is not in the training set are left out (they measure rejection, not accuracy).
    target_coverage : float in (0, 1), or a sequence of them
        Coverage(s) the conformal sets aim at: the RBF sets' coverage (and e.g. the usual
        0.9), each clipped to [0.05, 0.99].
    groups : (n_train,) hashable, optional
        Object/video of each training object, so calibration holds out whole groups.
    random_state : int

    Returns
    -------
    list of BaselineRow
        For each baseline ``name``: a row ``name`` (top-1) and one ``name+conformal`` row per
        target coverage (coverage reached and mean set size). Conformal coverage is a lower
        bound: with tied scores (k-NN votes) it can lie well above the target.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = np.r_[rng.normal(0, 1, (40, 2)), rng.normal(6, 1, (40, 2))]
    >>> y = np.array(["a"] * 40 + ["b"] * 40)
    >>> rows = compare_baselines(X[::2], y[::2], X[1::2], y[1::2], target_coverage=0.9)
    >>> [(r.method, r.top1_accuracy) for r in rows][:1]
    [('knn', 1.0)]
    """
    y_tr, y_te = np.asarray(y_train).astype(str), np.asarray(y_test).astype(str)
    known = np.isin(y_te, y_tr)
    if not known.any():
        raise InputError("no test object has a label seen in training; nothing to compare")
    X_te, y_te = np.asarray(X_test, float)[known], y_te[known]
    targets = np.atleast_1d(np.asarray(target_coverage, dtype=float))
    alphas = 1.0 - np.clip(targets, 0.05, 0.99)
    rows = []
    # k-NN's k cannot exceed the objects in the conformal fitting part (about 3/4 of train)
    k = int(max(1, min(5, 0.7 * len(y_tr))))
    for name, (model, proba_model) in make_baselines(random_state, k).items():
        fitted = clone(model).fit(X_train, y_tr)
        rows.append(BaselineRow(name, top1_accuracy(fitted.predict(X_te), y_te), None, None, None))
        for alpha in alphas:
            cp = SplitConformalClassifier(
                proba_model, alpha=float(alpha), random_state=random_state
            )
            overall = set_metrics(
                cp.fit(X_train, y_tr, groups).predict_set(X_te), y_te, cp.classes_
            ).overall
            rows.append(
                BaselineRow(
                    f"{name}+conformal",
                    None,
                    1 - float(alpha),
                    overall.coverage,
                    overall.mean_labels,
                )
            )
    return rows


def format_baselines(rows: Sequence[BaselineRow]) -> str:
    """Return the rows as a Markdown table (``-`` where a figure does not apply).

    Examples
    --------
    >>> print(format_baselines([BaselineRow("knn", 0.95, None, None, None)]).splitlines()[2])
    | knn | 95.00 | - | - | - |
    """

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.2f}"

    lines = [
        "| method | top-1 (%) | target coverage (%) | coverage (%) | mean labels |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        ml = "-" if r.mean_labels is None else f"{r.mean_labels:.2f}"
        lines.append(
            f"| {r.method} | {pct(r.top1_accuracy)} | {pct(r.target_coverage)} | "
            f"{pct(r.coverage)} | {ml} |"
        )
    return "\n".join(lines) + "\n"


def nearest_sample_distance(X_train: np.ndarray, X_test: np.ndarray) -> np.ndarray:
    """Distance of each test object to its nearest training object, standardised signatures.

    A novelty score for rejection that knows nothing of classes: the columns are scaled by
    the training mean and standard deviation (as the k-NN baseline sees them).

    Parameters
    ----------
    X_train : (n_train, d) float
    X_test : (n_test, d) float

    Returns
    -------
    (n_test,) float
        Euclidean distance in standard deviations of the training columns.

    Raises
    ------
    InputError
        Empty training set or different numbers of columns.

    Examples
    --------
    >>> nearest_sample_distance(np.array([[0.0, 0.0], [2.0, 2.0]]), np.array([[2.0, 3.0]]))
    array([1.])
    """
    from sklearn.neighbors import NearestNeighbors

    X_train, X_test = np.asarray(X_train, float), np.asarray(X_test, float)
    if X_train.ndim != 2 or X_test.ndim != 2 or len(X_train) == 0:
        raise InputError(
            f"X_train must be a non-empty (n, d) array and X_test (m, d); got shapes "
            f"{X_train.shape} and {X_test.shape}"
        )
    if X_train.shape[1] != X_test.shape[1]:
        raise InputError(
            f"X_train and X_test must have the same columns; got {X_train.shape[1]} and "
            f"{X_test.shape[1]}"
        )
    scaler = StandardScaler().fit(X_train)
    index = NearestNeighbors(n_neighbors=1).fit(scaler.transform(X_train))
    distances: np.ndarray = index.kneighbors(scaler.transform(X_test))[0][:, 0]
    return distances
