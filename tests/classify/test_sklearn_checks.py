"""scikit-learn's estimator checks on RBFSetClassifier."""

import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from rgbd_rbf.classify import RBFSetClassifier

# decision_function always returns one independent score per class, (n_samples, n_classes),
# also for two classes (Algorithm 2 keeps or drops each class on its own); scikit-learn's
# convention for binary problems is one signed score (n_samples,) with 0 as the boundary.
# The checks below test that convention first and so stop there; the multiclass half of
# check_classifiers_train is repeated in test_classifier.py::test_sklearn_multiclass_train.
_BINARY_DECISION = (
    "decision_function returns (n_samples, n_classes) independent scores with 0.5 as the "
    "boundary, also for two classes, not scikit-learn's signed binary (n_samples,) score"
)
_EXPECTED = {
    "check_classifiers_train": _BINARY_DECISION,
    "check_classifiers_train(readonly_memmap=True)": _BINARY_DECISION,
    "check_classifiers_train(readonly_memmap=True,X_dtype=float32)": _BINARY_DECISION,
    "check_classifiers_classes": _BINARY_DECISION,
}


def _expected_failures(estimator):
    return _EXPECTED


_CHECKS = parametrize_with_checks([RBFSetClassifier()], expected_failed_checks=_expected_failures)
# scikit-learn 1.7 (the last for Python 3.10) hands pytest a generator, which pytest 9 deprecates
# (and warnings are errors here): the same parameters as a list
_CHECKS = pytest.mark.parametrize(_CHECKS.args[0], list(_CHECKS.args[1]), **_CHECKS.kwargs)


@_CHECKS
def test_sklearn_compatible(estimator, check):
    check(estimator)
