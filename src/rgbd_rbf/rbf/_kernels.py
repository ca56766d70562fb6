"""Compiled kernel of Bugmann's training loop (Algorithm 1) and vectorised activations.

The training loop is inherently sequential (every point sees the nodes left by the points
before it), so it is compiled with numba. It is compiled *without* ``fastmath`` and sums in a
fixed order, so it gives bit for bit the same nodes as the plain-Python reference in
``_reference.py`` (tested).

Cost of training: for each epoch and each training point the loop evaluates every node once
(the output, eq. (1), needs them all anyway, and the nearest node comes for free in the same
pass), so one network costs ``O(epochs × n_points × n_nodes × n_dims)``. Nodes are only
recruited where no node lies within ``threshold`` of the point, so their number is bounded by a
covering of the class's points at that scale and stays small for the paper's settings (tens
to a few hundred); a spatial index would not help, because the output sum visits every node.
"""

from __future__ import annotations

import math

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = [
    "grouped_nearest_distances",
    "log_network_outputs",
    "nearest_center_distances",
    "network_outputs",
    "runs_outputs",
    "squared_distances",
    "train_numba",
]

_INITIAL_CAPACITY = 16


@kernel(nogil=False)
def _grow(centers: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Double the node storage, keeping the nodes already there."""
    n_cap, n_dims = centers.shape
    new_centers = np.empty((2 * n_cap, n_dims), dtype=np.float64)
    new_weights = np.empty(2 * n_cap, dtype=np.float64)
    new_centers[:n_cap] = centers
    new_weights[:n_cap] = weights
    return new_centers, new_weights


@kernel(
    "const f8[:, ::1], const i8[:, ::1], f8, f8, f8, f8, f8, b1, f8[:, ::1], f8[::1]",
    nogil=False,
)
def train_numba(
    X: np.ndarray,
    order: np.ndarray,
    sigma: float,
    tolerance: float,
    learning_rate: float,
    threshold: float,
    centre_mix: float,
    normalized: bool,
    centers0: np.ndarray,
    weights0: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Run Algorithm 1 on one class's points, target output 1, starting from given nodes.

    Parameters
    ----------
    X : (n_points, n_dims) float64
        Training points, C-contiguous.
    order : (n_epochs, n_points) int64
        Row ``e`` lists the indices of ``X`` in the order they are shown in epoch ``e``.
    sigma : float
        Width of every Gaussian, eq. (2), in the units of ``X``.
    tolerance, learning_rate, threshold, centre_mix : float
        Algorithm 1's parameters; ``threshold`` is an absolute distance (already × sigma).
    normalized : bool
        Use ``sum(w*phi)/sum(phi)`` instead of eq. (1) for the output.
    centers0 : (n_nodes0, n_dims) float64
        Nodes to start from (``n_nodes0 = 0`` for a new network); not modified.
    weights0 : (n_nodes0,) float64

    Returns
    -------
    centers : (n_nodes, n_dims) float64
    weights : (n_nodes,) float64
    """
    n_dims = X.shape[1]
    n_nodes = centers0.shape[0]
    capacity = max(_INITIAL_CAPACITY, 2 * n_nodes)
    centers = np.empty((capacity, n_dims), dtype=np.float64)
    weights = np.empty(capacity, dtype=np.float64)
    centers[:n_nodes] = centers0
    weights[:n_nodes] = weights0
    two_s2 = 2.0 * sigma * sigma
    keep = 1.0 - centre_mix
    for epoch in range(order.shape[0]):
        for r in range(order.shape[1]):
            i = order[epoch, r]
            # One pass over the nodes: output (eq. 1 and 2) and nearest node together.
            total = 0.0
            total_phi = 0.0
            best_d2 = np.inf
            best = -1
            for j in range(n_nodes):
                d2 = 0.0
                for k in range(n_dims):
                    diff = X[i, k] - centers[j, k]
                    d2 += diff * diff
                phi = math.exp(-d2 / two_s2)
                total += weights[j] * phi
                total_phi += phi
                if d2 < best_d2:
                    best_d2 = d2
                    best = j
            output = total
            if normalized:
                output = total / total_phi if total_phi > 0.0 else 0.0
            error = 1.0 - output
            if abs(error) < tolerance:  # Algorithm 1: "error < tolerance", read as |error|
                continue
            if best >= 0 and math.sqrt(best_d2) < threshold:
                for k in range(n_dims):  # eq. (3)
                    centers[best, k] = keep * centers[best, k] + centre_mix * X[i, k]
                weights[best] += learning_rate * error  # eq. (4)
            else:  # recruit a node on the point, output weight 1
                if n_nodes == centers.shape[0]:
                    centers, weights = _grow(centers, weights)
                for k in range(n_dims):
                    centers[n_nodes, k] = X[i, k]
                weights[n_nodes] = 1.0
                n_nodes += 1
    return centers[:n_nodes].copy(), weights[:n_nodes].copy()


@kernel("const f8[:, ::1], const f8[:, ::1], f8, f8[:, ::1]", nogil=False)
def _exp_arguments(X: np.ndarray, centers: np.ndarray, two_s2: float, out: np.ndarray) -> None:
    """Fill ``out[i, j] = -||X[i] - centers[j]||² / two_s2`` (the exponent of eq. (2))."""
    for i in range(X.shape[0]):
        for j in range(centers.shape[0]):
            d2 = 0.0
            for k in range(X.shape[1]):
                diff = X[i, k] - centers[j, k]
                d2 += diff * diff
            out[i, j] = -d2 / two_s2


@kernel("const f8[:, ::1], const f8[::1], b1, f8[::1]", nogil=False)
def _weighted_sums(phi: np.ndarray, weights: np.ndarray, normalized: bool, out: np.ndarray) -> None:
    """Fill ``out[i] = sum_j w_j phi[i, j]``, eq. (1), or that sum over ``sum_j phi[i, j]``."""
    for i in range(phi.shape[0]):
        total = 0.0
        total_phi = 0.0
        for j in range(phi.shape[1]):
            total += weights[j] * phi[i, j]
            total_phi += phi[i, j]
        if normalized:
            total = total / total_phi if total_phi > 0.0 else 0.0
        out[i] = total


@kernel("const f8[:, ::1], const f8[:, ::1], const i8[::1], const f8[::1], f8[:, ::1]", nogil=False)
def _exp_arguments_runs(
    X: np.ndarray, centers: np.ndarray, starts: np.ndarray, two_s2: np.ndarray, out: np.ndarray
) -> None:
    """`_exp_arguments` of several networks at once.

    Network ``k``'s nodes are the rows ``starts[k] ≤ j < starts[k + 1]`` of ``centers``, its
    ``two_s2`` is ``two_s2[k]``.
    """
    for i in range(X.shape[0]):
        for net in range(starts.shape[0] - 1):
            t = two_s2[net]
            for j in range(starts[net], starts[net + 1]):
                d2 = 0.0
                for k in range(X.shape[1]):
                    diff = X[i, k] - centers[j, k]
                    d2 += diff * diff
                out[i, j] = -d2 / t


@kernel("const f8[:, ::1], const f8[::1], const i8[::1], const b1[::1], f8[:, ::1]", nogil=False)
def _weighted_sums_runs(
    phi: np.ndarray,
    weights: np.ndarray,
    starts: np.ndarray,
    normalized: np.ndarray,
    out: np.ndarray,
) -> None:
    """`_weighted_sums` of several networks at once (their nodes as in `_exp_arguments_runs`).

    ``out[i, k]`` is network ``k``'s output at row ``i`` (0 for a network without nodes).
    """
    for i in range(phi.shape[0]):
        for net in range(starts.shape[0] - 1):
            total = 0.0
            total_phi = 0.0
            for j in range(starts[net], starts[net + 1]):
                total += weights[j] * phi[i, j]
                total_phi += phi[i, j]
            if normalized[net]:
                total = total / total_phi if total_phi > 0.0 else 0.0
            out[i, net] = total


def runs_outputs(
    X: np.ndarray,
    centers: np.ndarray,
    starts: np.ndarray,
    weights: np.ndarray,
    two_s2: np.ndarray,
    normalized: np.ndarray,
) -> np.ndarray:
    """Evaluate K networks at every row of ``X``, their nodes laid out one after the other.

    Bit for bit `network_outputs` of each network (the same operations in the same order,
    one exponential call over all of them), with two kernel calls for all K.

    Parameters
    ----------
    X : (n, d) float64, C-contiguous
    centers : (m, d) float64, C-contiguous
        Network ``k``'s nodes are the rows ``starts[k]:starts[k + 1]``.
    starts : (K + 1,) int64
    weights : (m,) float64
    two_s2 : (K,) float64
        ``2 sigma²`` of each network.
    normalized : (K,) bool

    Returns
    -------
    (n, K) float64
    """
    phi = np.empty((len(X), len(centers)))
    _exp_arguments_runs(X, centers, starts, two_s2, phi)
    np.exp(phi, out=phi)
    out = np.empty((len(X), len(starts) - 1))
    _weighted_sums_runs(phi, weights, starts, normalized, out)
    return out


def squared_distances(X: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Squared Euclidean distances between the rows of ``X`` and of ``centers``.

    Computed from the coordinate differences (no ``||x||² − 2x·c + ||c||²`` cancellation) in
    a compiled loop, so each value depends only on its two points, not on the batch.

    Parameters
    ----------
    X : (n, d) float64
    centers : (m, d) float64

    Returns
    -------
    (n, m) float64, ≥ 0
    """
    out = np.empty((len(X), len(centers)))
    _exp_arguments(np.ascontiguousarray(X), np.ascontiguousarray(centers), -1.0, out)
    return out


def network_outputs(
    X: np.ndarray, centers: np.ndarray, weights: np.ndarray, sigma: float, normalized: bool
) -> np.ndarray:
    """Evaluate one network at every row of ``X``: eq. (1) with eq. (2), or normalised.

    Distances and sums run in compiled loops; the exponential is numpy's vectorised one
    (so outputs may differ from the training loop's ``math.exp`` in the last bit).

    Parameters
    ----------
    X : (n, d) float64, C-contiguous
    centers : (m, d) float64
    weights : (m,) float64
    sigma : float
    normalized : bool

    Returns
    -------
    (n,) float64
    """
    phi = np.empty((len(X), len(centers)))
    _exp_arguments(X, np.ascontiguousarray(centers), 2.0 * sigma * sigma, phi)
    np.exp(phi, out=phi)
    out = np.empty(len(X))
    _weighted_sums(phi, np.ascontiguousarray(weights), normalized, out)
    return out


@kernel("const f8[:, ::1], const f8[:, ::1], const f8[::1], f8, f8[::1]", nogil=False)
def _log_outputs(
    X: np.ndarray, centers: np.ndarray, weights: np.ndarray, two_s2: float, out: np.ndarray
) -> None:
    """Fill ``out[i] = ln sum_{j: w_j > 0} w_j exp(-||X[i] - c_j||² / two_s2)``, no underflow.

    The largest term is factored out (log-sum-exp), so far points keep a finite, ordered
    value instead of underflowing to ``ln 0``. Only nodes of positive weight count: Algorithm
    1 can drive a weight below 0 where outputs overshoot 1, and such a node would make the
    output negative (its log undefined) far from the class.
    """
    n_nodes = centers.shape[0]
    expo = np.empty(n_nodes)
    for i in range(X.shape[0]):
        top = -np.inf
        for j in range(n_nodes):
            d2 = 0.0
            for k in range(X.shape[1]):
                diff = X[i, k] - centers[j, k]
                d2 += diff * diff
            expo[j] = -d2 / two_s2 + math.log(weights[j]) if weights[j] > 0.0 else -np.inf
            top = max(top, expo[j])
        total = 0.0
        for j in range(n_nodes):
            if weights[j] > 0.0:
                total += math.exp(expo[j] - top)
        out[i] = top + math.log(total) if total > 0.0 else -np.inf


@kernel("const f8[:, ::1], const f8[:, ::1], f8[::1]", nogil=False)
def _nearest_distances(X: np.ndarray, centers: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out[i] = min_j ||X[i] - c_j||`` (Euclidean)."""
    for i in range(X.shape[0]):
        best = np.inf
        for j in range(centers.shape[0]):
            d2 = 0.0
            for k in range(X.shape[1]):
                diff = X[i, k] - centers[j, k]
                d2 += diff * diff
            best = min(best, d2)
        out[i] = math.sqrt(best)


def log_network_outputs(
    X: np.ndarray, centers: np.ndarray, weights: np.ndarray, sigma: float
) -> np.ndarray:
    """Natural log of eq. (1) over the positive-weight nodes, by log-sum-exp (no underflow).

    Parameters
    ----------
    X : (n, d) float64
    centers : (m, d) float64, m ≥ 1
    weights : (m,) float64
    sigma : float

    Returns
    -------
    (n,) float64
        ``ln y(x)`` when every weight is positive; ``-inf`` if no weight is.
    """
    out = np.empty(len(X))
    _log_outputs(
        np.ascontiguousarray(X),
        np.ascontiguousarray(centers),
        np.ascontiguousarray(weights),
        2.0 * sigma * sigma,
        out,
    )
    return out


def nearest_center_distances(X: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """Euclidean distance from every row of ``X`` to its nearest centre, ``(n,)`` float64."""
    out = np.empty(len(X))
    _nearest_distances(np.ascontiguousarray(X), np.ascontiguousarray(centers), out)
    return out


@kernel(nogil=False)
def _add_group(
    x: np.ndarray, points_t: np.ndarray, lo: int, hi: int, acc: np.ndarray, total: np.ndarray
) -> None:
    """Add ``||x[lo:hi] - points_t[lo:hi, j]||`` to ``total[j]`` for every point ``j``.

    The squares are summed column by column in the order of the columns, and the square root
    is taken in the pass over the group's last column (one pass fewer over ``acc``). Every
    loop runs over the points, so each point's sum keeps its order and the loop vectorises
    without ``fastmath``: the same bits as a point-by-point loop. An empty group adds 0.
    """
    if hi == lo:
        return
    acc[:] = 0.0
    for c in range(lo, hi - 1):
        xc = x[c]
        row = points_t[c]
        for j in range(acc.shape[0]):
            diff = xc - row[j]
            acc[j] += diff * diff
    xc = x[hi - 1]
    row = points_t[hi - 1]
    for j in range(acc.shape[0]):
        diff = xc - row[j]
        total[j] += math.sqrt(acc[j] + diff * diff)


@kernel(nogil=False)
def _owner_minima(total: np.ndarray, starts: np.ndarray, out: np.ndarray) -> None:
    """Fill ``out[k] = min(total[starts[k]:starts[k + 1]])`` (``inf`` for an empty range)."""
    for k in range(starts.shape[0] - 1):
        best = np.inf
        for j in range(starts[k], starts[k + 1]):
            if total[j] < best:
                best = total[j]
        out[k] = best


@kernel("const f8[:, ::1], const f8[:, ::1], const i8[::1], const i8[::1], f8[:, ::1]", nogil=False)
def _grouped_nearest(
    X: np.ndarray, points_t: np.ndarray, starts: np.ndarray, bounds: np.ndarray, out: np.ndarray
) -> None:
    """Fill ``out[i, k] = min over points j of owner k of sum_g ||X[i, g] - points_t[g, j]||``.

    ``points_t`` ``(F, P)`` holds the points as columns, owner by owner (owner ``k``'s are
    ``starts[k]:starts[k + 1]``); the columns of group ``g`` are ``bounds[g]:bounds[g + 1]``
    (contiguous) in ``X`` and in ``points_t``. Every object is compared with every point: no
    search to prune, so a frame costs the same whatever it shows, and the loops over the
    points vectorise (about four times faster than a pruned search over 64 exemplars of 9
    classes, where a triangle-inequality bound in 12 dimensions skipped few points).
    """
    acc = np.empty(points_t.shape[1])
    total = np.empty(points_t.shape[1])
    for i in range(X.shape[0]):
        total[:] = 0.0
        for g in range(bounds.shape[0] - 1):
            _add_group(X[i], points_t, bounds[g], bounds[g + 1], acc, total)
        _owner_minima(total, starts, out[i])


def grouped_nearest_distances(
    X: np.ndarray, points: np.ndarray, owner: np.ndarray, group: np.ndarray, n_owners: int
) -> np.ndarray:
    """Distance from every row of ``X`` to the nearest point of each owner, ``(n, n_owners)``.

    The distance is the sum over column groups (``group[c]``: the group of column ``c``) of
    the Euclidean distance within the group; an owner with no point gets ``inf``.

    Parameters
    ----------
    X : (n, F) float64
    points : (P, F) float64
    owner : (P,) int
        Owner of each point, in ``0 .. n_owners - 1``.
    group : (F,) int
        Group of each column.
    n_owners : int

    Returns
    -------
    (n, n_owners) float64
    """
    columns = np.argsort(group, kind="stable")  # each group's columns side by side
    bounds = np.searchsorted(group[columns], np.arange(int(group.max(initial=-1)) + 2))
    by_owner = np.argsort(owner, kind="stable")
    starts = np.searchsorted(np.asarray(owner)[by_owner], np.arange(n_owners + 1))
    points_t = np.asarray(points, dtype=np.float64)[by_owner][:, columns].T
    X = np.asarray(X, dtype=np.float64)
    if not np.array_equal(columns, np.arange(len(columns))):
        X = X[:, columns]
    out = np.empty((len(X), n_owners))
    _grouped_nearest(
        np.ascontiguousarray(X),
        np.ascontiguousarray(points_t),
        np.ascontiguousarray(starts, dtype=np.int64),
        np.ascontiguousarray(bounds, dtype=np.int64),
        out,
    )
    return out
