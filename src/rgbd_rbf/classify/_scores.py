"""Vectorised evaluation of every class's network of one feature group at once."""

from __future__ import annotations

import numpy as np

from ..rbf import GaussianRBFNetwork
from ..rbf._kernels import squared_distances

__all__ = ["group_scores"]

# Elements of the (rows × nodes) activation block evaluated at once: 2**21 float64 = 16 MB.
_BLOCK_ELEMENTS = 2**21


def _stack(
    networks: list[GaussianRBFNetwork],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Stack the nodes of K networks into arrays.

    Returns centres ``(M, d)``, ``-1/(2 sigma²)`` per node ``(M,)``, the weights as an
    ``(M, K)`` block matrix and the ``(M, K)`` 0/1 node-owner matrix.
    """
    centers = np.concatenate([net.centers_ for net in networks])
    scale = np.concatenate([np.full(net.n_nodes, -0.5 / net.sigma**2) for net in networks])
    owner = np.repeat(np.arange(len(networks)), [net.n_nodes for net in networks])
    weights = np.zeros((len(centers), len(networks)))
    weights[np.arange(len(centers)), owner] = np.concatenate([net.weights_ for net in networks])
    owners = np.zeros_like(weights)
    owners[np.arange(len(centers)), owner] = 1.0
    return centers, scale, weights, owners


def group_scores(X: np.ndarray, networks: list[GaussianRBFNetwork], normalized: bool) -> np.ndarray:
    """Evaluate the networks of one group's networks (one per class) for every row of ``X``.

    Parameters
    ----------
    X : (n, d) float64
        The group's columns.
    networks : list of K trained networks, one per class, all of dimension d
    normalized : bool
        Normalised output instead of eq. (1).

    Returns
    -------
    (n, K) float64
        Column k is ``networks[k].predict(X)`` (up to rounding).
    """
    centers, scale, weights, owners = _stack(networks)
    out = np.zeros((len(X), len(networks)))
    if len(centers) == 0:
        return out
    rows = max(1, _BLOCK_ELEMENTS // len(centers))
    for start in range(0, len(X), rows):
        phi = squared_distances(X[start : start + rows], centers)
        phi *= scale
        np.exp(phi, out=phi)
        block = phi @ weights
        if normalized:  # sum(w phi) / sum(phi) per class, 0 where every phi is 0
            total = phi @ owners
            block = np.divide(block, total, out=np.zeros_like(block), where=total > 0.0)
        out[start : start + rows] = block
    return out
