"""Compiled kernel of the container join (private; see `_containers`).

`rim_links` lists every grid link across which one region lies behind another, and each
region's column extent, in one raster pass. Its numpy reference is
`_containers.rim_links_reference` (tested equal). No ``fastmath``.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["rim_links"]


@kernel()
def _step(
    labels: np.ndarray,
    xyz: np.ndarray,
    i: int,
    j: int,
    gap: np.float32,
    depth: np.float32,
    n: int,
    out_far: np.ndarray,
    out_near: np.ndarray,
    out_within: np.ndarray,
) -> int:
    """Record link (i, j) when its two regions differ and lie over ``gap`` apart in depth."""
    a, b = labels[i], labels[j]
    if b == 0 or a == b:
        return n
    dz = xyz[j, 2] - xyz[i, 2]
    if not (dz > gap or -dz > gap):  # NaN-safe: no point, no step
        return n
    if n < out_far.size:
        if dz > gap:  # j lies behind i
            out_far[n], out_near[n] = b, a
        else:
            out_far[n], out_near[n] = a, b
        out_within[n] = abs(dz) <= depth
    return n + 1


@kernel("i4[::1], f4[:, ::1], i8, f4, f4, i4[::1], i4[::1], b1[::1], i4[::1], i4[::1]")
def rim_links(
    labels: np.ndarray,
    xyz: np.ndarray,
    width: int,
    gap: np.float32,
    depth: np.float32,
    out_far: np.ndarray,
    out_near: np.ndarray,
    out_within: np.ndarray,
    col_min: np.ndarray,
    col_max: np.ndarray,
) -> int:
    """Write the (far, near, within) region pairs of every step link; return how many.

    ``labels`` (H * W,) int32 regions 1..R, 0 = none; ``xyz`` (H * W, 3) float32 points,
    metres (z: depth).
    A *step link* joins a pixel to its right or lower neighbour of another region, their
    depths more than ``gap`` apart: ``far`` is the region behind, ``near`` the one in front,
    ``within`` whether the step is at most ``depth``. Only the first ``out_far.size`` are
    written (call again with more room when the count is larger). ``col_min`` / ``col_max``
    (R + 1,) int32 receive each region's first and last column (``width`` and −1 when
    absent).
    """
    for k in range(col_min.size):
        col_min[k], col_max[k] = width, -1
    height = labels.size // width
    n = 0
    for r in range(height):
        for c in range(width):
            i = r * width + c
            a = labels[i]
            if a == 0:
                continue
            col_min[a] = min(col_min[a], c)
            col_max[a] = max(col_max[a], c)
            if c + 1 < width:
                n = _step(labels, xyz, i, i + 1, gap, depth, n, out_far, out_near, out_within)
            if r + 1 < height:
                n = _step(labels, xyz, i, i + width, gap, depth, n, out_far, out_near, out_within)
    return n
