"""One class's learned part, `ClassModel`, and the one list of its values beside the networks.

A `ClassModel` depends on that class's samples only (the paper's independence, §V-B): adding
or training another class never changes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..rbf import GaussianRBFNetwork

__all__ = ["CLASS_VALUES", "ClassModel", "ClassValue", "StateError"]


class StateError(InputError):
    """Arrays that do not form a `ClassifierState` (missing entries, shapes, dtypes, values).

    Examples
    --------
    >>> issubclass(StateError, ValueError)
    True
    """


class ClassValue(NamedTuple):
    """One learned per-class value of `ClassModel` beside its networks (a row of `CLASS_VALUES`).

    Examples
    --------
    >>> CLASS_VALUES[3].field, CLASS_VALUES[3].name, CLASS_VALUES[3].since
    ('threshold', 'thresholds', 2)
    """

    field: str  # attribute of ClassModel
    name: str  # estimator attribute without the trailing "_"; file entry "learned_<name>"
    dtype: type  # dtype of the stacked (K, ...) array
    file_dtype: type  # dtype of the model file's entry
    since: int = 2  # first model-file format version holding the entry


# The one list of learned per-class values (the estimator's stacked attributes and the
# model file's entries follow it, in this order). A new value: a ClassModel field with a
# default (what older files imply) and a row here with ``since`` = the new format version.
CLASS_VALUES = (
    ClassValue("shift", "class_shift", np.float64, np.float64),
    ClassValue("scale", "class_scale", np.float64, np.float64),
    ClassValue("group_weights", "group_weights", np.float64, np.float64),
    ClassValue("threshold", "thresholds", np.float64, np.float64),
    ClassValue("calibration_scale", "calibration_scale", np.float64, np.float64),
    ClassValue("coverage_exact", "coverage_exact", np.bool_, np.float64),
    ClassValue("n_calibration", "n_calibration", np.int64, np.int64),
)


@dataclass(eq=False)
class ClassModel:
    """One class's learned part: its networks and the values beside them.

    Attributes
    ----------
    networks : list of G GaussianRBFNetwork
        ``networks[g]``: the class's network of group ``g``.
    shift, scale : (F,) float64
        The class's frame in model space (0 and 1 unless ``scaling="class"``).
    group_weights : (G,) float64
        Weights of the group distances (ones unless ``group_weights="calibrated"``).
    threshold : float
        Acceptance threshold on the class's nonconformity.
    calibration_scale : float
        The class's 90th-percentile calibration score (1 when uncalibrated).
    coverage_exact : bool
        Whether the threshold is the finite-sample conformal rank.
    n_calibration : int
        Number of cross-fitted calibration scores.
    exemplars : (m, F) float64
        The class's kept training samples in model space (after the log and global scaling,
        not in the class frame), at most the ``exemplars`` parameter of them; ``(0, F)`` when
        none are kept. Memory: ``m × F × 8`` bytes.

    Examples
    --------
    >>> from rgbd_rbf.rbf import GaussianRBFNetwork
    >>> net = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=0.5)
    >>> cm = ClassModel([net], np.zeros(1), np.ones(1), np.ones(1), threshold=0.69)
    >>> cm.sigma.tolist(), cm.n_nodes.tolist()
    ([0.5], [1])
    """

    networks: list[GaussianRBFNetwork]
    shift: np.ndarray
    scale: np.ndarray
    group_weights: np.ndarray
    threshold: float
    calibration_scale: float = 1.0
    coverage_exact: bool = False
    n_calibration: int = 0
    exemplars: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def sigma(self) -> np.ndarray:
        """Width of each group's network, ``(G,)`` float64.

        Examples
        --------
        >>> from rgbd_rbf.rbf import GaussianRBFNetwork
        >>> nets = [GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=s) for s in (0.5, 2.0)]
        >>> ClassModel(nets, np.zeros(2), np.ones(2), np.ones(2), 1.0).sigma.tolist()
        [0.5, 2.0]
        """
        return np.array([net.sigma for net in self.networks])

    @property
    def n_nodes(self) -> np.ndarray:
        """Hidden nodes of each group's network, ``(G,)`` int64.

        Examples
        --------
        >>> from rgbd_rbf.rbf import GaussianRBFNetwork
        >>> net = GaussianRBFNetwork.from_nodes([[0.0], [1.0]], [1.0, 1.0], sigma=0.5)
        >>> ClassModel([net], np.zeros(1), np.ones(1), np.ones(1), 1.0).n_nodes.tolist()
        [2]
        """
        return np.array([net.n_nodes for net in self.networks], dtype=np.int64)

    def in_frame(self, Xm: np.ndarray) -> np.ndarray:
        """Return model-space rows ``(n, F)`` in this class's frame (``scaling="class"``).

        Examples
        --------
        >>> cm = ClassModel([], np.array([1.0]), np.array([2.0]), np.ones(0), 0.0)
        >>> cm.in_frame(np.array([[5.0]])).tolist()
        [[2.0]]
        """
        out: np.ndarray = (Xm - self.shift) / self.scale
        return out
