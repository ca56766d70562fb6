"""The novelty score (``novelty="nearest-node"``): how far an object is from ANY class's nodes.

Kept apart from class membership: the membership score of class ``k`` asks "how far from
*k*'s nodes", the novelty score asks "how far from *every* training node, whatever its
class". Per feature group ``g`` it takes the Euclidean distance from the object's columns of
``g`` to the nearest node centre of group ``g`` in the pool of every class's network of that
group, and sums these distances over the groups, in the classifier's model space (after the
log and global scaling; a class's own frame, ``scaling="class"``, is undone so that every
class's nodes share one space):

    novelty(x) = sum_g min over classes k, nodes j of ||x_g - c_{k,g,j}||.

Why per group and not on the whole vector: the nodes are per group (each group's network
recruits its own nodes), so there is no "whole vector node"; the per-group sum is in the
units of the membership score of ``combine="sum-centre-distance"`` (sum of standardised
distances). Each group may find its nearest node in a different class: an object counts
as novel only when some group is far from everything seen, not when its groups merely do
not agree on one class — that is the membership score's job.

Its threshold is split-conformal on the cross-fitted calibration objects of the first fit
(`calibration_scores`), frozen afterwards. A class added later (``partial_fit``) adds its
nodes to the pool (the pool is read from the state's networks at each prediction), so
objects near the new class stop being novel; the frozen threshold and every other class's
networks and thresholds are untouched.
"""

from __future__ import annotations

import numpy as np

from ..rbf import GaussianRBFNetwork
from ._class_model import ClassModel

__all__ = [
    "calibration_scores",
    "group_distances",
    "nearest_node",
    "node_pool",
    "novelty_scores",
    "other_class_node_distances",
]


def nearest_node(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Distance ``(n,)`` from each of ``points`` ``(n, d)`` to the nearest of ``centres``.

    Examples
    --------
    >>> nearest_node(np.array([[2.0]]), np.array([[0.0], [5.0]])).tolist()
    [2.0]
    """
    net = GaussianRBFNetwork.from_nodes(centres, np.ones(len(centres)), sigma=1.0)
    return net.distance(np.ascontiguousarray(points), kind="centre")


def model_centres(model: ClassModel, cols: np.ndarray, g: int) -> np.ndarray:
    """Centres ``(n_nodes, len(cols))`` of class ``model``'s group-``g`` network in model space."""
    centres = model.networks[g].centers_
    undone: np.ndarray = centres * model.scale[cols] + model.shift[cols]  # the class frame, or 1, 0
    return undone


def node_pool(models: list[ClassModel], groups: list[np.ndarray]) -> list[np.ndarray]:
    """Per group ``g``, the centres of every class's group-``g`` network, ``(N_g, d_g)``.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> state = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"]).state_
    >>> node_pool(state.models, state.groups)[0].ravel().tolist()
    [0.0, 1.0, 5.0]
    """
    return [
        np.concatenate([model_centres(m, cols, g) for m in models])
        if models
        else np.zeros((0, len(cols)))
        for g, cols in enumerate(groups)
    ]


def group_distances(Xm: np.ndarray, pool: list[np.ndarray], groups: list[np.ndarray]) -> np.ndarray:
    """Distance of each row to the nearest pooled centre of each group, ``(n, G)`` float64.

    ``inf`` in a group whose pool has no node.

    Examples
    --------
    >>> group_distances(np.array([[2.0]]), [np.array([[0.0], [5.0]])], [np.array([0])]).tolist()
    [[2.0]]
    """
    out = np.full((len(Xm), len(groups)), np.inf)
    for g, (centres, cols) in enumerate(zip(pool, groups, strict=True)):
        if len(centres):
            out[:, g] = nearest_node(Xm[:, cols], centres)
    return out


def novelty_scores(
    Xm: np.ndarray, models: list[ClassModel], groups: list[np.ndarray]
) -> np.ndarray:
    """Novelty of each row of ``Xm`` (model space), ``(n,)`` float64: the summed distances.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> state = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"]).state_
    >>> novelty_scores(np.array([[0.5], [9.0]]), state.models, state.groups).tolist()
    [0.5, 4.0]
    """
    out: np.ndarray = group_distances(Xm, node_pool(models, groups), groups).sum(axis=1)
    return out


def other_class_node_distances(
    Xm: np.ndarray, index: list[np.ndarray], models: list[ClassModel], groups: list[np.ndarray]
) -> list[np.ndarray]:
    """Per class, its rows' distance to the nearest node of every *other* class, per group.

    Class ``k``'s entry is ``(n_k, G)`` for its rows ``Xm[index[k]]`` (``inf`` where no
    other class has a node): summed over the groups, the novelty class ``k``'s objects
    would have had ``k`` never been trained.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> state = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"]).state_
    >>> [d.tolist() for d in other_class_node_distances(np.array([[0.0], [1.0], [5.0]]),
    ...     [np.array([0, 1]), np.array([2])], state.models, state.groups)]
    [[[5.0], [4.0]], [[4.0]]]
    """
    out = []
    for k, rows in enumerate(index):
        others = [m for j, m in enumerate(models) if j != k]
        out.append(group_distances(Xm[rows], node_pool(others, groups), groups))
    return out


def calibration_scores(
    Xm: np.ndarray,
    own: list[np.ndarray],
    index: list[np.ndarray],
    models: list[ClassModel],
    groups: list[np.ndarray],
) -> np.ndarray:
    """Cross-fitted novelty of the calibration objects of every class, pooled, ``(n_cal,)``.

    For class ``k``'s held-out objects ``Xm[index[k]]``, ``own[k]`` ``(n_k, G)`` holds their
    distance to the nearest node of ``k``'s networks trained *without* them (its
    cross-fitting folds); every other class's final nodes never saw them, so their pool is
    used as it is. Per group the smaller of the two, summed over the groups.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> state = RBFSetClassifier().fit([[0.0], [1.0], [5.0]], ["a", "a", "b"]).state_
    >>> own = [np.array([[3.0]]), np.array([[9.0]])]
    >>> index = [np.array([0]), np.array([2])]
    >>> calibration_scores(np.array([[0.0], [1.0], [5.0]]), own, index, state.models,
    ...                    state.groups).tolist()
    [3.0, 4.0]
    """
    others = other_class_node_distances(Xm, index, models, groups)
    parts = [np.minimum(d, r).sum(axis=1) for d, r in zip(own, others, strict=True)]
    return np.concatenate(parts) if parts else np.zeros(0)
