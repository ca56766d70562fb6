"""Scores of every class's network of one feature group."""

from __future__ import annotations

import numpy as np

from ..rbf import GaussianRBFNetwork
from ..rbf.network import evaluate_networks

__all__ = [
    "COMBINES",
    "DISTANCE_COMBINES",
    "OUTPUT_COMBINES",
    "class_components",
    "combined_score",
    "group_scores",
    "nonconformity",
]


def group_scores(X: np.ndarray, networks: list[GaussianRBFNetwork]) -> np.ndarray:
    """Evaluate one group's networks (one per class) on every row of ``X``.

    Each class's network is evaluated on its own nodes (all classes in one compiled call,
    `rgbd_rbf.rbf.network.evaluate_networks`), so a class's scores depend only on its own
    networks, bit for bit, whatever other classes exist.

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
    return evaluate_networks(X, networks)


# How the groups of one class combine (the ``combine`` parameter of RBFSetClassifier).
OUTPUT_COMBINES = ("and", "product", "mean")
DISTANCE_COMBINES = ("sum-distance", "sum-centre-distance")
COMBINES = OUTPUT_COMBINES + DISTANCE_COMBINES
# Outputs below this count as this when a log is taken (eq. (1) underflows far away).
_TINY = 1e-300


def class_components(
    Xk: np.ndarray, networks: list[GaussianRBFNetwork], groups: list[np.ndarray], combine: str
) -> np.ndarray:
    """Per-group raw scores of one class's networks, ``(n, n_groups)`` float64.

    ``"and"``/``"mean"``: network outputs, eq. (1); ``"product"``: their natural log (by
    log-sum-exp, no underflow); ``"sum-distance"``: soft distances
    ``sigma sqrt(-2 ln y)``; ``"sum-centre-distance"``: distance to the nearest centre.
    """
    out = np.empty((len(Xk), len(groups)))
    for g, (net, cols) in enumerate(zip(networks, groups, strict=True)):
        points = np.ascontiguousarray(Xk[:, cols])
        if combine in ("and", "mean"):
            out[:, g] = net._evaluate(points)
        elif combine == "product":
            out[:, g] = net.log_predict(points)
        else:
            kind = "soft" if combine == "sum-distance" else "centre"
            out[:, g] = net.distance(points, kind)
    return out


def combined_score(components: np.ndarray, combine: str, weights: np.ndarray) -> np.ndarray:
    """Return the class's analog score (larger = more like the class), ``(n,)`` float64.

    ``"and"``: minimum output (≥ 0.5 ⟺ Algorithm 2 accepts); ``"product"``: geometric
    mean of the outputs; ``"mean"``: arithmetic mean; distances: minus the weighted sum.
    """
    out: np.ndarray
    if combine == "and":
        out = components.min(axis=1)
    elif combine == "product":
        out = np.exp(components.mean(axis=1))
    elif combine == "mean":
        out = components.mean(axis=1)
    else:
        out = -(components @ weights)
    return np.asarray(out)


def nonconformity(components: np.ndarray, combine: str, weights: np.ndarray) -> np.ndarray:
    """Distance-like score ≥ 0 of one class (smaller = more typical), ``(n,)`` float64.

    Output combines: ``max(0, -ln score)`` (0 inside the class, where the score is ≥ 1);
    distance combines: the weighted sum of the group distances.
    """
    out: np.ndarray
    if combine in DISTANCE_COMBINES:
        out = components @ weights
    elif combine == "product":
        out = np.maximum(0.0, -components.mean(axis=1))
    else:
        score = combined_score(components, combine, weights)
        out = np.maximum(0.0, -np.log(np.maximum(score, _TINY)))
    return np.asarray(out)
