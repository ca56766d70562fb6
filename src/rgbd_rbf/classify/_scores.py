"""Scores of every class's network of one feature group."""

from __future__ import annotations

import numpy as np

from ..rbf import GaussianRBFNetwork

__all__ = ["group_scores"]


def group_scores(X: np.ndarray, networks: list[GaussianRBFNetwork]) -> np.ndarray:
    """Evaluate one group's networks (one per class) on every row of ``X``.

    Each class's network is evaluated on its own (vectorised over the rows), so a class's
    scores depend only on its own networks, bit for bit, whatever other classes exist.

    Parameters
    ----------
    X : (n, d) float64, finite
        The group's columns.
    networks : list of K trained networks, one per class, all of dimension d

    Returns
    -------
    (n, K) float64
        Column k is ``networks[k].predict(X)``.
    """
    out = np.empty((len(X), len(networks)))
    for k, net in enumerate(networks):
        out[:, k] = net._evaluate(X)
    return out
