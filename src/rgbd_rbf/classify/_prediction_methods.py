"""The prediction methods of `RBFSetClassifier`: its five answers for objects X.

`PredictionMethods` holds `decision_function`, `nonconformity`, `novelty_score`,
`predict_set` and `predict`. Each checks X once, the scikit-learn way (`FittedViews`), and asks
the `SetPredictor` of ``state_`` and the current parameters, which computes the answer: the
estimator and a predictor made from a saved model answer alike, bit for bit.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._views import FittedViews

__all__ = ["PredictionMethods"]


class PredictionMethods(FittedViews):
    """What a fitted `RBFSetClassifier` answers for objects X (documented there).

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [5.0]], ["a", "a", "b"])
    >>> isinstance(clf, PredictionMethods), clf.predict([[4.9]]).tolist()
    (True, ['b'])
    """

    def decision_function(self, X: Any) -> np.ndarray:
        """Analog score of each class: larger = more typical, ``>= 0.5`` exactly when accepted.

        ``predict_set(X) == (decision_function(X) >= 0.5)`` in every configuration. In the
        paper's uncalibrated output mode (``coverage=None`` and ``combine`` one of ``"and"``,
        ``"product"``, ``"mean"``) the score is the combined network output: for ``"and"``
        the minimum over groups, so that ``>= 0.5`` is Algorithm 2. Otherwise it is
        ``2 ** -r`` with ``r = nonconformity / thresholds_`` (0.5 exactly at the threshold,
        1 at nonconformity 0). With ``relative_margin``, a class inside its own threshold but
        dropped by the margin gets ``min(score, 0.5 - 2**-54)`` (just below 0.5, still above
        it for classes further out). Scores are not probabilities.

        Parameters
        ----------
        X : (n_samples, n_features) array-like of float

        Returns
        -------
        (n_samples, n_classes) float64
            Columns follow ``classes_``.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [1.0]], [0, 0])
        >>> np.round(clf.decision_function([[0.0], [9.0]]), 3).tolist()
        [[1.034], [0.0]]
        """
        return self._predictor().decision_function(self._checked(X))

    def nonconformity(self, X: Any) -> np.ndarray:
        """Distance-like score of each class (smaller = more typical), ``(n, n_classes)``.

        The quantity the coverage calibration thresholds: ``max(0, -ln score)`` for the
        output combines, the (weighted) sum of group distances for the distance combines.
        ``predict_set`` keeps a class when it is ``<= thresholds_`` (except in the paper's
        uncalibrated output mode, which tests the outputs ``>= 0.5`` directly), and, with
        ``relative_margin``, within the margin of the best class. It depends on the class's
        own networks only, whatever other classes exist.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier(combine="sum-centre-distance").fit([[0.0], [1.0]], [0, 0])
        >>> clf.nonconformity([[3.0]]).tolist()
        [[2.0]]
        """
        return self._predictor().nonconformity(self._checked(X))

    def novelty_score(self, X: Any) -> np.ndarray:
        """Class-free novelty of each object, ``(n,)`` float64 (larger = further from training).

        Per feature group, the distance to the nearest node centre of any class's network
        of that group, summed over the groups, in model space (see the ``novelty``
        parameter). Defined for every fitted model; with ``novelty="nearest-node"``,
        ``predict_set`` empties the sets of objects above ``novelty_threshold_``.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"])
        >>> clf.novelty_score([[0.5], [9.0]]).tolist()
        [0.5, 4.0]
        """
        return self._predictor().novelty_score(self._checked(X))

    def predict_set(self, X: Any) -> np.ndarray:
        """Label sets, Algorithm 2: a class is kept when every group's network answers ≥ 0.5.

        With the options beyond the paper: kept when ``nonconformity <= thresholds_`` (and,
        with ``relative_margin``, when within the margin of the best class). Always equal
        to ``decision_function(X) >= 0.5``.

        Parameters
        ----------
        X : (n_samples, n_features) array-like of float

        Returns
        -------
        (n_samples, n_classes) bool
            Columns follow ``classes_``; a row may hold 0, 1 or several True.

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier().fit([[0.0], [0.1], [0.2], [0.3]], [0, 0, 1, 1])
        >>> clf.predict_set([[0.15], [9.0]]).tolist()
        [[True, True], [False, False]]
        """
        return self._predictor().predict_set(self._checked(X))

    def predict(self, X: Any) -> np.ndarray:
        """Most probable label (largest score), or ``outlier_label`` when no class accepts.

        Parameters
        ----------
        X : (n_samples, n_features) array-like of float

        Returns
        -------
        (n_samples,) array of labels

        Examples
        --------
        >>> from rgbd_rbf.classify import RBFSetClassifier
        >>> clf = RBFSetClassifier(outlier_label="unknown")
        >>> clf.fit([[0.0], [0.1], [5.0], [5.1]], ["cup", "cup", "box", "box"]).predict(
        ...     [[0.0], [2.5]]
        ... ).tolist()
        ['cup', 'unknown']
        """
        return self._predictor().predict(self._checked(X))
