"""Compiled helpers of `supports` (private): grid cell areas and a plane's band of pixels."""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["cell_areas", "plane_band"]


@njit(cache=True, nogil=True)
def cell_areas(xyz: np.ndarray, idx: np.ndarray, width: int, height: int, out: np.ndarray) -> None:
    """``out[k]`` ← area, m², of the grid cell at flat pixel ``idx[k]`` (NaN at the border).

    The cell spans the pixel, its right and its lower neighbour: ``|(p→ − p) × (p↓ − p)|``.
    """
    for k in range(idx.size):
        i = idx[k]
        r, c = i // width, i % width
        if c + 1 >= width or r + 1 >= height:
            out[k] = np.nan
            continue
        ax = xyz[i + 1, 0] - xyz[i, 0]
        ay = xyz[i + 1, 1] - xyz[i, 1]
        az = xyz[i + 1, 2] - xyz[i, 2]
        bx = xyz[i + width, 0] - xyz[i, 0]
        by = xyz[i + width, 1] - xyz[i, 1]
        bz = xyz[i + width, 2] - xyz[i, 2]
        cx = ay * bz - az * by
        cy = az * bx - ax * bz
        cz = ax * by - ay * bx
        out[k] = np.sqrt(cx * cx + cy * cy + cz * cz)  # NaN when a neighbour is missing


@njit(cache=True, nogil=True)
def plane_band(
    xyz: np.ndarray,
    valid: np.ndarray,
    normal: np.ndarray,
    offset: float,
    distance: float,
    out: np.ndarray,
) -> None:
    """``out`` (N,) ← valid points within ``distance`` of the plane (float64 arithmetic)."""
    for i in range(valid.size):
        if valid[i]:
            s = normal[0] * xyz[i, 0] + normal[1] * xyz[i, 1] + normal[2] * xyz[i, 2] + offset
            out[i] = abs(s) <= distance
        else:
            out[i] = False
