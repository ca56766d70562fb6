"""Exemplars: a bounded subset of a class's training samples, and distances to the nearest one.

A Bugmann node is an average of the views it absorbed (eq. 3 moves a centre toward each
point it covers), so a view seen from a new side may lie nearer to some *sample* of its
class than to any of its nodes. Keeping a bounded subset of the samples beside the nodes
lets a classifier ask both questions.

The distance is the one the nodes are compared with under ``combine="sum-centre-distance"``:
per feature group the Euclidean distance within the group's columns, summed over the groups
(``sum_g ||x_g - e_g||``), so node and exemplar distances are in the same units.

The subset is chosen by farthest-point sampling (greedy k-centre): it starts at the sample
nearest to the class's mean and adds, each time, the sample farthest from those kept. It is
deterministic, keeps the extreme views that an average would lose, and at most ``limit``
samples are kept, so memory is ``limit × n_features × 8`` bytes per class at most.
"""

from __future__ import annotations

import numpy as np

from ._kernels import grouped_nearest_distances

__all__ = ["column_groups", "farthest_point_subset", "nearest_exemplar_distances"]


def column_groups(groups: list[np.ndarray], n_features: int) -> np.ndarray:
    """Return the group of every column, ``(n_features,)`` int64 (each column in one group).

    Examples
    --------
    >>> column_groups([np.array([0, 2]), np.array([1])], 3).tolist()
    [0, 1, 0]
    """
    out = np.full(n_features, -1, dtype=np.int64)
    for g, cols in enumerate(groups):
        out[np.asarray(cols, dtype=np.int64)] = g
    return out


def _grouped_distance(points: np.ndarray, one: np.ndarray, group: np.ndarray) -> np.ndarray:
    """``sum_g ||points_g - one_g||`` for every row of ``points``, ``(n,)``."""
    squared = (points - one) ** 2
    per_group = np.zeros((len(points), int(group.max()) + 1))
    np.add.at(per_group.T, group, squared.T)
    out: np.ndarray = np.sqrt(per_group).sum(axis=1)
    return out


def farthest_point_subset(points: np.ndarray, limit: int, group: np.ndarray) -> np.ndarray:
    """Return the indices of at most ``limit`` rows of ``points`` chosen by farthest-point sampling.

    Parameters
    ----------
    points : (n, F) float64
        One class's samples (model space).
    limit : int, ≥ 1
    group : (F,) int64
        Group of each column (`column_groups`).

    Returns
    -------
    (min(n, limit),) int64
        Row indices in the order chosen (the most central sample first, so that a nearest
        search meets a close exemplar early); every row, in order, when ``n <= limit``.
        Exact duplicates are kept once only when the subset is cut.

    Examples
    --------
    >>> pts = np.array([[0.0], [0.1], [5.0], [10.0]])
    >>> farthest_point_subset(pts, 2, np.array([0])).tolist()
    [2, 0]
    """
    n = len(points)
    if n <= limit:
        return np.arange(n, dtype=np.int64)
    start = int(np.argmin(_grouped_distance(points, points.mean(axis=0), group)))
    chosen = [start]
    nearest = _grouped_distance(points, points[start], group)
    for _ in range(limit - 1):
        far = int(np.argmax(nearest))
        if nearest[far] == 0.0:
            break  # the rest duplicate rows already kept
        chosen.append(far)
        np.minimum(nearest, _grouped_distance(points, points[far], group), out=nearest)
    return np.array(chosen, dtype=np.int64)


def nearest_exemplar_distances(
    X: np.ndarray, exemplars: list[np.ndarray], group: np.ndarray
) -> np.ndarray:
    """Distance from every row of X to the nearest exemplar of each class, ``(n, K)`` float64.

    Parameters
    ----------
    X : (n, F) float64
        Objects (model space).
    exemplars : list of K (m_k, F) float64
        Each class's exemplars; a class with none gets ``inf``.
    group : (F,) int64
        Group of each column (`column_groups`).

    Examples
    --------
    >>> E = [np.array([[0.0, 0.0]]), np.array([[3.0, 4.0], [1.0, 1.0]])]
    >>> nearest_exemplar_distances(np.array([[0.0, 0.0]]), E, np.array([0, 0])).tolist()
    [[0.0, 1.4142135623730951]]
    """
    X = np.asarray(X, dtype=np.float64)
    if not exemplars:
        return np.zeros((len(X), 0))
    points = np.concatenate([np.asarray(e, dtype=np.float64).reshape(-1, X.shape[1])
                             for e in exemplars])  # fmt: skip
    owner = np.repeat(np.arange(len(exemplars)), [len(e) for e in exemplars])
    return grouped_nearest_distances(X, points, owner, group, len(exemplars))
