"""The height windows in which `supports` looks for each further support (private).

Every horizontal surface piles its pixels up at one height ``-up · x``; the window of
`WINDOW_BINS` bins of ``distance`` holding the most grid area is where the next support is
sought. `fullest_height` is the plain-numpy reference, `fullest_height_compiled` the same
window with the binning in one compiled pass (`height_area`) and no array of the pixels'
size made.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._support_kernels import height_area

__all__ = ["WINDOW_BINS", "fullest_height", "fullest_height_compiled"]

#: Height window, in bins of ``distance``, in which one support's pixels are gathered: a
#: surface tilted by ``max_tilt`` (10°) from ``up`` spans ~5 cm of height over half a metre.
WINDOW_BINS = 5


def fullest_height(
    heights: NDArray[np.float64], cells: NDArray[np.float64], distance: float, min_area: float
) -> tuple[float, float] | None:
    """Return the (low, high) heights of the window holding the most area, or None.

    ``heights`` (M,) float64, metres, M ≥ 1; ``cells`` (M,) float64, their grid cells'
    square metres. The window is `WINDOW_BINS` bins of ``distance``; None when no window
    could hold a support (under half of ``min_area``: the plane's band later adds the pixels
    without a normal).
    """
    lo = heights.min()
    bins = np.floor((heights - lo) / distance).astype(np.int64)
    area = np.bincount(bins, weights=cells)
    return _best_window(area, lo, distance, min_area)


def fullest_height_compiled(
    heights: NDArray[np.float64], cells: NDArray[np.float64], distance: float, min_area: float
) -> tuple[float, float] | None:
    """`fullest_height`, binned by `height_area`: the same window, bit for bit."""
    lo = heights.min()
    # the largest bin is the highest height's (each step is monotonic)
    area = np.zeros(int(np.floor((heights.max() - lo) / distance)) + 1)
    height_area(heights, cells, float(lo), float(distance), area)
    return _best_window(area, lo, distance, min_area)


def _best_window(
    area: NDArray[Any], lo: np.float64, distance: float, min_area: float
) -> tuple[float, float] | None:
    """Return the fullest window of the bins' ``area`` (B,) float64 above ``lo``, or None."""
    window = np.convolve(area, np.ones(WINDOW_BINS))[: area.size]  # bins k-4 … k
    best = int(np.argmax(window))
    if window[best] < 0.5 * min_area:
        return None
    return float(lo + (best + 1 - WINDOW_BINS) * distance), float(lo + (best + 1) * distance)
