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


@kernel(
    "const f8[:, ::1], const f8[:, ::1], const i8[::1], const i8[::1], const f8[:, ::1], "
    "const f8[:, ::1], f8[:, ::1]",
    nogil=False,
)
def _grouped_nearest(
    X: np.ndarray,
    points: np.ndarray,
    owner: np.ndarray,
    bounds: np.ndarray,
    centres: np.ndarray,
    radial: np.ndarray,
    out: np.ndarray,
) -> None:
    """Fill ``out[i, k] = min over points j of owner k of sum_g ||X[i, g] - points[j, g]||``.

    The columns of group ``g`` are ``bounds[g]:bounds[g + 1]`` (contiguous); ``out`` starts
    at +inf (or a cap). ``centres[k]`` is a point of owner ``k`` space (its mean) and
    ``radial[j, g] = ||points[j, g] - centres[owner[j], g]||``: by the triangle inequality
    ``sum_g |  ||X[i, g] - centres[k, g]|| - radial[j, g] |`` is a lower bound of the pair's
    distance, so a point whose bound reaches the owner's best so far is skipped, and a pair
    is abandoned as soon as its partial sum reaches it (the sum only grows): every minimum
    stays exact.
    """
    n_groups = bounds.shape[0] - 1
    to_centre = np.empty((centres.shape[0], n_groups))
    for i in range(X.shape[0]):
        for k in range(centres.shape[0]):
            for g in range(n_groups):
                acc = 0.0
                for c in range(bounds[g], bounds[g + 1]):
                    diff = X[i, c] - centres[k, c]
                    acc += diff * diff
                to_centre[k, g] = math.sqrt(acc)
        for j in range(points.shape[0]):
            k = owner[j]
            best = out[i, k]
            bound = 0.0
            for g in range(n_groups):
                bound += abs(to_centre[k, g] - radial[j, g])
            if bound >= best:
                continue
            total = 0.0
            for g in range(n_groups):
                acc = 0.0
                for c in range(bounds[g], bounds[g + 1]):
                    diff = X[i, c] - points[j, c]
                    acc += diff * diff
                total += math.sqrt(acc)
                if total >= best:
                    break
            if total < best:
                out[i, k] = total


def grouped_nearest_distances(
    X: np.ndarray,
    points: np.ndarray,
    owner: np.ndarray,
    group: np.ndarray,
    n_owners: int,
    cap: np.ndarray | None = None,
) -> np.ndarray:
    """Distance from every row of ``X`` to the nearest point of each owner, ``(n, n_owners)``.

    The distance is the sum over column groups (``group[c]``: the group of column ``c``) of
    the Euclidean distance within the group; an owner with no point gets ``inf``. With
    ``cap`` ``(n_owners,)``: ``min(distance, cap)`` (pairs are abandoned at the cap: faster).
    """
    order = np.argsort(group, kind="stable")  # each group's columns side by side
    sorted_group = group[order]
    bounds = np.searchsorted(sorted_group, np.arange(int(group.max(initial=-1)) + 2))
    pts = np.ascontiguousarray(np.asarray(points, dtype=np.float64)[:, order])
    owner = np.ascontiguousarray(owner, dtype=np.int64)
    centres = np.zeros((n_owners, pts.shape[1]))
    counts = np.bincount(owner, minlength=n_owners)
    np.add.at(centres, owner, pts)
    centres /= np.maximum(counts, 1)[:, None]
    squared = (pts - centres[owner]) ** 2
    radial = np.zeros((len(pts), len(bounds) - 1))
    np.add.at(radial.T, sorted_group, squared.T)
    start = np.inf if cap is None else np.asarray(cap, dtype=np.float64)
    out = np.array(np.broadcast_to(start, (len(X), n_owners)), dtype=np.float64, order="C")
    _grouped_nearest(
        np.ascontiguousarray(np.asarray(X, dtype=np.float64)[:, order]),
        pts,
        owner,
        np.ascontiguousarray(bounds, dtype=np.int64),
        centres,
        np.sqrt(radial),
        out,
    )
    return out
