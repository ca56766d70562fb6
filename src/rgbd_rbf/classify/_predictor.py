"""`SetPredictor`: the predictions of a fitted `ClassifierState`, without scikit-learn.

The one implementation of what a fitted classifier answers (label sets, analog scores,
nonconformity, novelty, the single best label): `RBFSetClassifier`'s prediction methods check
their input the scikit-learn way and delegate here; `rgbd_rbf.models.persistence.load_predictor`
returns one directly, so that ``rgbd-rbf classify`` reads a model and answers without
importing scikit-learn (seconds of start-up on a robot).
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from ..errors import InputError
from ._decision import (
    cascade_labels,
    class_scores,
    decide,
    exemplar_distances,
    label_dtype,
    label_sets,
    novelty,
)
from ._params import Options
from ._state import ClassifierState

__all__ = ["SetPredictor", "predictor_of"]


class SetPredictor:
    """Label sets and scores of a fitted `ClassifierState` with the `Options` it was fitted with.

    Answers exactly as the `RBFSetClassifier` of that state and those options (its
    prediction methods call these), with the same names, so either can be passed where a
    fitted model is read (`rgbd_rbf.recognition.pipeline.recognize`,
    `rgbd_rbf.recognition.tracking`).

    Parameters
    ----------
    state : ClassifierState
    options : Options

    Attributes
    ----------
    state : ClassifierState
    options : Options
    classes_ : (n_classes,) array
        Sorted labels; the columns of every output follow this order.
    n_features_in_ : int

    Examples
    --------
    >>> from rgbd_rbf.classify import Options, RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["cup", "cup", "box", "box"])
    >>> predictor = SetPredictor(clf.state_, Options())
    >>> predictor.predict_set([[0.05], [2.5]]).tolist(), predictor.predict([[5.0]]).tolist()
    ([[False, True], [False, False]], ['box'])
    """

    def __init__(self, state: ClassifierState, options: Options) -> None:
        self.state = state
        self.options = options

    @property
    def classes_(self) -> np.ndarray:
        """``(n_classes,)`` sorted labels."""
        return self.state.classes

    @property
    def n_features_in_(self) -> int:
        """Number of input columns."""
        return self.state.n_inputs

    def check(self, X: Any) -> np.ndarray:
        """Return ``X`` as a finite ``(n, n_features_in_)`` float64 array, or raise `InputError`.

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0, 1.0], [0.1, 1.0]], ["a", "a"])
        >>> try:
        ...     SetPredictor(clf.state_, Options()).check([[0.0]])
        ... except ValueError as err:
        ...     print(err)
        X has 1 features, but this model expects 2
        """
        points = np.asarray(X, dtype=np.float64)
        if points.ndim != 2:
            raise InputError(f"X must be a 2-D array (n_samples, n_features); got {points.shape}")
        if points.shape[1] != self.n_features_in_:
            raise InputError(
                f"X has {points.shape[1]} features, but this model expects {self.n_features_in_}"
            )
        if not np.isfinite(points).all():
            raise InputError("X contains NaN or infinity; remove or impute those rows first")
        return points

    def decision_function(self, X: Any) -> np.ndarray:
        """Analog score of each class, ``(n, n_classes)``, ``>= 0.5`` exactly on the sets.

        See `RBFSetClassifier.decision_function`.

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
        >>> p = SetPredictor(clf.state_, Options())
        >>> bool((p.decision_function([[0.05]]) == clf.decision_function([[0.05]])).all())
        True
        """
        return decide(self.state, self.options, self.check(X))[1]

    def nonconformity(self, X: Any) -> np.ndarray:
        """Distance-like score of each class, ``(n, n_classes)`` (see the estimator's).

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
        >>> p = SetPredictor(clf.state_, Options())
        >>> p.nonconformity([[0.05]]).round(1).tolist()  # inside a, far out of b
        [[0.0, 690.8]]
        """
        return class_scores(self.state, self.options, self.check(X), nonconforming=True)

    def novelty_score(self, X: Any) -> np.ndarray:
        """Class-free novelty of each object, ``(n,)`` (see the estimator's).

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
        >>> p = SetPredictor(clf.state_, Options())
        >>> p.novelty_score([[2.0]]).round(3).tolist()
        [1.9]
        """
        return novelty(self.state, self.options, self.check(X))

    def predict_set(self, X: Any) -> np.ndarray:
        """Label sets ``(n, n_classes)`` bool (see `RBFSetClassifier.predict_set`).

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
        >>> p = SetPredictor(clf.state_, Options())
        >>> p.predict_set([[0.05], [2.5]]).tolist()
        [[True, False], [False, False]]
        """
        return label_sets(self.state, self.options, self.check(X))[0]

    def predict(self, X: Any) -> np.ndarray:
        """Largest-score label, or ``outlier_label`` when no class accepts, ``(n,)``.

        With ``cascade``: among the set's labels, the class of the nearest exemplar (the
        nearest exemplar of any class for an empty set, unless ``outlier_label``).

        Examples
        --------
        >>> from rgbd_rbf.classify import Options, RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
        >>> p = SetPredictor(clf.state_, Options())
        >>> p.predict([[5.0]]).tolist()
        ['b']
        """
        points = self.check(X)
        state, options = self.state, self.options
        near = exemplar_distances(state, options, points)  # once, for the sets and the cascade
        sets, scores = decide(state, options, points, near)
        if options.cascade:  # the exact stage: the nearest exemplar among the set's labels
            best = cascade_labels(state, options, points, sets, near)
        else:
            best = np.argmax(scores, axis=1)
        labels: np.ndarray = self.state.classes[best]
        outlier = self.options.outlier_label
        if outlier is None:
            return labels
        out = labels.astype(label_dtype(self.state.classes, outlier))
        out[~sets.any(axis=1)] = outlier
        return out


def predictor_of(model: Any) -> SetPredictor | None:
    """Return the `SetPredictor` that answers for ``model``, or None for another kind of model.

    A `SetPredictor` is its own; a fitted `RBFSetClassifier` (exactly that class, not a
    subclass, which may answer otherwise) gives the predictor of its state and current
    parameters; a model with a ``set_predictor()`` method (`rgbd_rbf.TrainedModel`) the one
    that method names. The predictor's answers are the estimator's, without scikit-learn's
    input validation (which costs more than scoring a frame's few regions): for callers
    that pass finite float64 arrays they made themselves (the recognizer's signatures); the
    predictor still checks the shape and finiteness.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0], [5.1]], ["a", "a", "b", "b"])
    >>> X = np.array([[0.05], [2.5]])
    >>> bool((predictor_of(clf).decision_function(X) == clf.decision_function(X)).all())
    True
    >>> predictor_of("not a model") is None
    True
    """
    if isinstance(model, SetPredictor):
        return model
    # an estimator exists only once its module is imported: no scikit-learn import here
    estimator = sys.modules.get(f"{__package__}._estimator")
    if estimator is not None and type(model) is estimator.RBFSetClassifier:
        found: SetPredictor = model._predictor()
        return found
    own = getattr(model, "set_predictor", None)  # a wrapper that names its predictor
    if callable(own):
        named: SetPredictor | None = own()
        return named
    return None
