"""Compiled kernel of the container join (private; see `_containers`).

`rim_links` lists every grid link across which one region lies behind another (with the
height of the near pixel above the support, and which way the far pixel lies from the near
one on the grid), and each region's column and x extents and its highest point, in one
raster pass. `plan_moments` sums, for a few regions, the moments of a parabola fitted to
their points seen from above the support (the bend test). Their numpy references are
`_containers.rim_links_reference` and `_containers.plan_moments_reference` (tested equal).
No ``fastmath``.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["plan_moments", "rim_links"]


@kernel()
def _step(
    labels: np.ndarray,
    xyz: np.ndarray,
    i: int,
    j: int,
    way: int,
    gap: np.float32,
    plane: np.ndarray,
    n: int,
    out_far: np.ndarray,
    out_near: np.ndarray,
    out_step: np.ndarray,
    out_rim: np.ndarray,
    out_way: np.ndarray,
) -> int:
    """Record link (i, j) when its two regions differ and lie over ``gap`` apart in depth.

    j is i's right (``way`` 1) or lower (``way`` 2) neighbour; ``out_way`` gets where the far
    pixel lies from the near one: 1 right, −1 left, 2 below, −2 above.
    """
    a, b = labels[i], labels[j]
    if b == 0 or a == b:
        return n
    dz = xyz[j, 2] - xyz[i, 2]
    if not (dz > gap or -dz > gap):  # NaN-safe: no point, no step
        return n
    if n < out_far.size:
        near = i if dz > gap else j  # j lies behind i, or i behind j
        out_far[n], out_near[n] = (b, a) if dz > gap else (a, b)
        out_step[n] = abs(dz)
        out_rim[n] = _height(xyz, near, plane)
        out_way[n] = way if dz > gap else -way
    return n + 1


@kernel()
def _height(xyz: np.ndarray, i: int, plane: np.ndarray) -> np.float32:
    """Height of point i above the plane (normal, offset), float32 in a fixed order."""
    h: np.float32 = (plane[0] * xyz[i, 0] + plane[1] * xyz[i, 1] + plane[2] * xyz[i, 2]) + plane[3]
    return h


@kernel(
    "i4[::1], f4[:, ::1], i8, f4, f4[::1], i4[::1], i4[::1], f4[::1], f4[::1], i4[::1], f4[:, ::1]"
)
def rim_links(
    labels: np.ndarray,
    xyz: np.ndarray,
    width: int,
    gap: np.float32,
    plane: np.ndarray,
    out_far: np.ndarray,
    out_near: np.ndarray,
    out_step: np.ndarray,
    out_rim: np.ndarray,
    out_way: np.ndarray,
    extents: np.ndarray,
) -> int:
    """Write the (far, near, step, rim, way) of every step link; return how many.

    ``labels`` (H * W,) int32 regions 1..R, 0 = none; ``xyz`` (H * W, 3) float32 points,
    metres (z: depth). A *step link* joins a pixel to its right or lower neighbour of
    another region, their depths more than ``gap`` apart: ``far`` is the region behind,
    ``near`` the one in front, ``step`` the depth between them, ``rim`` the near pixel's
    height above ``plane`` (4,) float32 (unit normal, offset), metres, ``way`` (int32) where
    the far pixel lies from the near one (1 right, −1 left, 2 below, −2 above). Only the first
    ``out_far.size`` are written (call again with more room when the count is larger).
    ``extents`` (R + 1, 5) float32 receives each region's first and last column, the least
    and greatest x of its points and its greatest height, metres (``width``, −1, +inf, −inf,
    −inf when absent).
    """
    for k in range(extents.shape[0]):
        extents[k, 0], extents[k, 1] = width, -1
        extents[k, 2], extents[k, 3], extents[k, 4] = np.inf, -np.inf, -np.inf
    height = labels.size // width
    n = 0
    for r in range(height):
        c = 0
        while c < width:
            a = labels[r * width + c]
            if a == 0:
                c += 1
                continue
            # one run of region a along the row: its extents are kept locally and written
            # once (a store per pixel into the region's row cost several times more)
            first = c
            low, high = np.float32(np.inf), np.float32(-np.inf)
            top = np.float32(-np.inf)
            while c < width and labels[r * width + c] == a:
                i = r * width + c
                x = xyz[i, 0]
                if x < low:  # False for NaN: only points count
                    low = x
                if x > high:
                    high = x
                h = _height(xyz, i, plane)
                if h > top:
                    top = h
                below = labels[i + width] if r + 1 < height else 0
                if below != a and below != 0:
                    n = _step(labels, xyz, i, i + width, 2, gap, plane, n, out_far, out_near,
                              out_step, out_rim, out_way)  # fmt: skip
                c += 1
            last = c - 1
            if c < width and labels[r * width + c] != 0:  # the run's right neighbour
                i = r * width + last
                n = _step(labels, xyz, i, i + 1, 1, gap, plane, n, out_far, out_near, out_step,
                          out_rim, out_way)  # fmt: skip
            _widen(extents, a, first, last, low, high, top)
    return n


@kernel()
def _widen(
    extents: np.ndarray,
    a: int,
    first: int,
    last: int,
    low: np.float32,
    high: np.float32,
    top: np.float32,
) -> None:
    """Widen region a's extents by one run: columns first..last, x low..high, height top."""
    extents[a, 0] = min(extents[a, 0], np.float32(first))
    extents[a, 1] = max(extents[a, 1], np.float32(last))
    extents[a, 2] = min(extents[a, 2], low)
    extents[a, 3] = max(extents[a, 3], high)
    extents[a, 4] = max(extents[a, 4], top)


@kernel("i4[::1], f4[:, ::1], i8, i8, i8, f8[:, ::1], i4[::1], f8[:, ::1]")
def plan_moments(
    labels: np.ndarray,
    xyz: np.ndarray,
    width: int,
    first: int,
    last: int,
    axes: np.ndarray,
    slot: np.ndarray,
    out: np.ndarray,
) -> None:
    """Add up, per wanted region, the moments of its points' plan coordinates (u, v).

    ``labels`` (H * W,) int32, rows of ``width``; only columns ``first..last`` are read
    (every wanted region lies within them); ``xyz`` (H * W, 3) float32 points; ``axes``
    (2, 3) float64 the plan's unit axes (u across the image, v away from the camera, both
    in the support); ``slot`` (R + 1,) int32 the row of ``out`` of each region, −1 for one
    not wanted; ``out`` (k, 8) float64, zeroed, receives 1, u, u², u³, u⁴, v, uv, u²v summed
    in raster order over each region's points.
    """
    for r in range(labels.size // width):
        for c in range(first, last + 1):
            i = r * width + c
            k = slot[labels[i]]
            if k < 0:
                continue
            x, y, z = np.float64(xyz[i, 0]), np.float64(xyz[i, 1]), np.float64(xyz[i, 2])
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
                continue
            u = axes[0, 0] * x + axes[0, 1] * y + axes[0, 2] * z
            v = axes[1, 0] * x + axes[1, 1] * y + axes[1, 2] * z
            u2 = u * u
            out[k, 0] += 1.0
            out[k, 1] += u
            out[k, 2] += u2
            out[k, 3] += u2 * u
            out[k, 4] += u2 * u2
            out[k, 5] += v
            out[k, 6] += u * v
            out[k, 7] += u2 * v
