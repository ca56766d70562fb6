"""Plain-Python reference of Algorithm 1, the obvious slow version the numba kernel must match.

Every operation is done on Python floats in the same order as in ``_kernels.train_numba``
(``math.exp``, sequential sums), so the two give identical nodes, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["train_reference"]


def _output_and_nearest(
    x: list[float], centers: list[list[float]], weights: list[float], two_s2: float
) -> tuple[float, float, float, int]:
    """Return ``sum(w*phi)``, ``sum(phi)``, the nearest squared distance and its node index."""
    total = total_phi = 0.0
    best_d2, best = math.inf, -1
    for j, c in enumerate(centers):
        d2 = 0.0
        for xk, ck in zip(x, c, strict=True):
            diff = xk - ck
            d2 += diff * diff
        phi = math.exp(-d2 / two_s2)
        total += weights[j] * phi
        total_phi += phi
        if d2 < best_d2:
            best_d2, best = d2, j
    return total, total_phi, best_d2, best


def train_reference(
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
    """Algorithm 1 in plain Python; same arguments and results as ``train_numba``."""
    points = X.tolist()
    centers: list[list[float]] = np.asarray(centers0, dtype=np.float64).tolist()
    weights: list[float] = np.asarray(weights0, dtype=np.float64).tolist()
    two_s2 = 2.0 * sigma * sigma
    keep = 1.0 - centre_mix
    for i in np.asarray(order).ravel().tolist():
        x = points[i]
        total, total_phi, best_d2, best = _output_and_nearest(x, centers, weights, two_s2)
        output = total
        if normalized:
            output = total / total_phi if total_phi > 0.0 else 0.0
        error = 1.0 - output
        if abs(error) < tolerance:
            continue
        if best >= 0 and math.sqrt(best_d2) < threshold:
            centers[best] = [
                keep * ck + centre_mix * xk for ck, xk in zip(centers[best], x, strict=True)
            ]
            weights[best] += learning_rate * error
        else:
            centers.append(list(x))
            weights.append(1.0)
    n_dims = X.shape[1]
    return (
        np.array(centers, dtype=np.float64).reshape(len(centers), n_dims),
        np.array(weights, dtype=np.float64),
    )
