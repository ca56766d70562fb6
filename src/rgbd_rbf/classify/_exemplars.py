"""Exemplars beside the nodes: membership by the nearest kept sample, and its novelty test.

A class keeps a bounded subset of its training samples (``exemplars=<m>``, chosen by
farthest-point sampling, `rgbd_rbf.rbf.exemplars`) in model space. Three options read them:

* ``membership``: a class's nonconformity is the summed group distance to its nodes
  (``"nodes"``, as before), to its nearest exemplar (``"exemplars"``), or the smaller of
  the two (``"nodes-or-exemplars"``): a view near one of the class's *samples* but far from
  its nodes (averages of views) keeps the class;
* ``novelty="nearest-exemplar"``: an object's novelty is its distance to the nearest
  exemplar of *any* class; beyond the split-conformal threshold it gets the empty set (far
  from every class's samples: unknown). With ``novelty_scale="class"`` each class's distance
  is first divided by that class's calibration scale (the 90th percentile of its own
  cross-fitted distances): "far" is measured in each class's own spread, so a class whose
  views vary much (several physical boxes) reaches further than a compact one;
* ``cascade=True``: `predict` picks, among the labels of the object's set, the class of
  the nearest exemplar (the paper's Conclusion: the set as a pre-classifier of an exact
  stage); an empty set falls back to the nearest exemplar of any class (or
  ``outlier_label``).

Distances are ``sum_g ||x_g - e_g||`` (the units of ``combine="sum-centre-distance"``).
"""

from __future__ import annotations

import numpy as np

from ..rbf.exemplars import nearest_exemplar_distances
from ._class_model import ClassModel

__all__ = ["exemplar_calibration_scores", "membership", "other_class_distances"]


def membership(nodes: np.ndarray, exemplars: np.ndarray, mode: str) -> np.ndarray:
    """Return a class's nonconformity from its node and exemplar distances (same shape).

    Examples
    --------
    >>> membership(np.array([1.0, 3.0]), np.array([2.0, 0.5]), "nodes-or-exemplars").tolist()
    [1.0, 0.5]
    >>> membership(np.array([1.0]), np.array([2.0]), "exemplars").tolist()
    [2.0]
    """
    if mode == "nodes":
        return nodes
    if mode == "exemplars":
        return exemplars
    out: np.ndarray = np.minimum(nodes, exemplars)
    return out


def other_class_distances(
    Xm: np.ndarray,
    index: list[np.ndarray],
    models: list[ClassModel],
    group: np.ndarray,
    scales: np.ndarray | None = None,
) -> list[np.ndarray]:
    """Per class, its rows' distance to the nearest exemplar of every *other* class.

    Class ``k``'s entry is ``(n_k,)`` for its rows ``Xm[index[k]]`` (``inf`` with no other
    exemplar): the novelty class ``k``'s objects would have had ``k`` never been trained
    (the other classes never saw them). ``scales`` ``(K,)``: each class's distances are
    divided by its scale first (``novelty_scale="class"``).

    Examples
    --------
    >>> a = ClassModel([], np.zeros(1), np.ones(1), np.ones(1), 1.0, exemplars=np.array([[0.0]]))
    >>> b = ClassModel([], np.zeros(1), np.ones(1), np.ones(1), 1.0, exemplars=np.array([[5.0]]))
    >>> [d.tolist() for d in other_class_distances(np.array([[1.0], [4.0]]),
    ...     [np.array([0]), np.array([1])], [a, b], np.array([0]))]
    [[4.0], [4.0]]
    >>> [d.tolist() for d in other_class_distances(np.array([[1.0], [4.0]]),
    ...     [np.array([0]), np.array([1])], [a, b], np.array([0]), np.array([2.0, 4.0]))]
    [[1.0], [2.0]]
    """
    out = []
    for k, rows in enumerate(index):
        keep = [j for j in range(len(models)) if j != k]
        rest = nearest_exemplar_distances(Xm[rows], [models[j].exemplars for j in keep], group)
        if scales is not None:
            rest = rest / scales[keep]
        out.append(rest.min(axis=1) if rest.shape[1] else np.full(len(rows), np.inf))
    return out


def exemplar_calibration_scores(
    Xm: np.ndarray,
    own: list[np.ndarray],
    index: list[np.ndarray],
    models: list[ClassModel],
    group: np.ndarray,
    scales: np.ndarray | None = None,
) -> np.ndarray:
    """Cross-fitted nearest-exemplar novelty of every class's calibration objects, pooled.

    For class ``k``'s held-out rows ``Xm[index[k]]``, ``own[k]`` ``(n_k,)`` is their
    distance to the nearest exemplar of ``k``'s cross-fitting fold (which never saw them);
    the other classes' final exemplars never saw them either. The smaller of the two
    (each class's distance divided by its scale first when ``scales`` ``(K,)`` is given).

    Examples
    --------
    >>> a = ClassModel([], np.zeros(1), np.ones(1), np.ones(1), 1.0, exemplars=np.array([[0.0]]))
    >>> b = ClassModel([], np.zeros(1), np.ones(1), np.ones(1), 1.0, exemplars=np.array([[5.0]]))
    >>> exemplar_calibration_scores(np.array([[1.0], [4.0]]), [np.array([2.0]), np.array([9.0])],
    ...     [np.array([0]), np.array([1])], [a, b], np.array([0])).tolist()
    [2.0, 4.0]
    """
    others = other_class_distances(Xm, index, models, group, scales)
    mine = own if scales is None else [d / s for d, s in zip(own, scales, strict=True)]
    parts = [np.minimum(dist, rest) for dist, rest in zip(mine, others, strict=True)]
    return np.concatenate(parts) if parts else np.zeros(0)
