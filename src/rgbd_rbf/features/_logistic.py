"""The logistic function of the background score, with SciPy's bits and without SciPy."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["expit"]


def expit(x: np.ndarray) -> np.ndarray:
    """Return ``1 / (1 + exp(-x))`` of ``(N,)`` float64, as `scipy.special.expit` gives it.

    Element by element with the C library's ``exp`` (as SciPy's kernel computes it): the
    same bits, without importing SciPy when a command starts (a quarter of a second). The
    rows are a frame's regions: a few dozen.

    Examples
    --------
    >>> expit(np.array([0.0, -1000.0, 2.0])).round(6).tolist()
    [0.5, 0.0, 0.880797]
    """
    out = np.empty(len(x), dtype=np.float64)
    for i, v in enumerate(np.asarray(x, dtype=np.float64).tolist()):
        try:
            out[i] = 1.0 / (1.0 + math.exp(-v))
        except OverflowError:  # exp(-v) beyond a double: the probability is 0
            out[i] = 0.0
    return out
