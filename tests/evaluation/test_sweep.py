import csv
import io

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import SWEEP_COLUMNS, default_coefficients, set_metrics, sigma_sweep


class RadiusSets:
    """Stand-in set classifier: every class with a training point within ``coef``."""

    def __init__(self, coef):
        self.coef = coef
        self.n_fits = 0

    def fit(self, X, y):
        self.X, self.y = np.asarray(X, float), np.asarray(y).astype(str)
        self.classes_ = np.unique(self.y)
        self.n_fits += 1
        return self

    def predict_set(self, X):
        d = np.abs(np.asarray(X, float)[:, None, 0] - self.X[None, :, 0])
        return np.stack([(d[:, self.y == c] <= self.coef).any(1) for c in self.classes_], 1)


X_TR = np.array([[0.0], [1.0], [4.0], [5.0]])
Y_TR = ["a", "a", "b", "b"]
X_TE = np.array([[0.5], [2.5], [4.5], [9.0]])
Y_TE = ["a", "b", "b", "c"]


def test_default_grid():
    c = default_coefficients()
    assert c.shape == (25,) and c[0] == pytest.approx(0.2) and c[-1] == pytest.approx(8.0)
    assert np.allclose(np.diff(np.log(c)), np.log(40) / 24)


def test_sweep_matches_independent_computation():
    models = []

    def make(coef):
        models.append(RadiusSets(coef))
        return models[-1]

    coefs = [0.1, 0.6, 2.0]
    res = sigma_sweep(X_TR, Y_TR, X_TE, Y_TE, coefs, make_model=make)
    assert [m.n_fits for m in models] == [1, 1, 1]  # trained once per coefficient
    for coef, rep in zip(coefs, res.reports, strict=True):
        ref = RadiusSets(coef).fit(X_TR, Y_TR)
        assert rep == set_metrics(ref.predict_set(X_TE), Y_TE, ref.classes_)
    # by hand: coef 0.6 -> sets {a}, {}, {b} on the 3 known objects (the 'c' one is unknown)
    assert res.reports[1].overall.correct == 2 and res.reports[1].unknown.n == 1
    assert res.false_negative_rate.tolist() == pytest.approx([1.0, 1 / 3, 0.0])
    assert res.mean_labels.tolist() == pytest.approx([0.0, 2 / 3, 4 / 3])
    assert res.multi_label_rate.tolist() == pytest.approx([0.0, 0.0, 1 / 3])
    assert res.nearest_coverage(0.6) == 0.6


def test_csv_structure():
    res = sigma_sweep(X_TR, Y_TR, X_TE, Y_TE, [0.3, 3.0], make_model=RadiusSets)
    rows = list(csv.DictReader(io.StringIO(res.to_csv())))
    assert tuple(rows[0]) == SWEEP_COLUMNS and len(rows) == 2
    assert float(rows[1]["sigma_coef"]) == 3.0 and int(rows[1]["n"]) == 3


def test_bad_coefficients_raise():
    with pytest.raises(InputError, match="positive finite"):
        sigma_sweep(X_TR, Y_TR, X_TE, Y_TE, [0.0, 1.0], make_model=RadiusSets)
    with pytest.raises(InputError, match="0 < start <= stop"):
        default_coefficients(2.0, 1.0)
