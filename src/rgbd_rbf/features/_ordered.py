"""Per-region moments of regions given as runs of pixel indices: the pipeline's numba path.

`ordered_shape_colour` returns what `rgbd_rbf.features._grouped.grouped_shape_colour` does
(extents, mass variances, colour means and colour variances, two passes about the means) for
regions laid out as runs of an organized frame's pixel indices (from
`rgbd_rbf.segmentation.region_order`). It reads only the labelled pixels, in their own dtype,
and converts each pixel's colour once, by table (`_hue_tables`); `gather_regions` lays the
regions' pixels out contiguously. The numpy reference is ``_grouped``'s (tests check they agree).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.errors import InputError
from rgbd_rbf.features._grouped import eig_descending

__all__ = ["gather_regions", "ordered_shape_colour"]


def ordered_shape_colour(
    points: np.ndarray,
    colours: np.ndarray,
    order: np.ndarray,
    starts: np.ndarray,
    cart: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`_grouped.grouped_shape_colour` of regions given as runs of pixel indices (numba).

    Reads only the labelled pixels, in their own dtype: no full-frame float64 copy, no
    full-frame colour conversion.

    Parameters
    ----------
    points : (N, 3) float32 or float64
        Flat organized points, metres; finite at every pixel of ``order``.
    colours : (N, 3) uint8
        Flat RGB.
    order : (M,) int64
        Pixel indices of region ``k`` at ``order[starts[k] : starts[k + 1]]`` (from
        `rgbd_rbf.segmentation.region_order`).
    starts : (R + 1,) int64
    cart : (≥ M, 3) float64, optional
        Scratch for the Cartesian colours (a stream passes one buffer for every frame).

    Returns
    -------
    extents, mass, colour_mean, colour_var, counts
        As `_grouped.grouped_shape_colour`.

    Raises
    ------
    InputError
        A pixel of a region has a NaN or infinite coordinate.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0.0, 0, 1], [0.2, 0, 1], [9.0, 9, 9]], np.float32)
    >>> out = ordered_shape_colour(pts, np.zeros((3, 3), np.uint8), np.array([0, 1]),
    ...                            np.array([0, 2]))
    >>> float(out[0][0, 0].round(6)), out[4].tolist()
    (0.2, [2])
    """
    if cart is None:
        cart = np.empty((order.shape[0], 3))
    counts, mean_p, cov_p, mean_c, cov_c, finite = _ordered_moments(
        points, colours, order, starts, cart, *_hue_tables()
    )
    if not finite:
        raise InputError("xyz must be finite wherever labels > 0; got NaN or inf in a region")
    # one batched eigh of both stacks (each matrix is solved on its own: the same values)
    values, vectors = eig_descending(np.concatenate([cov_p, cov_c]))
    n = len(cov_p)
    mass, axes, colour_var = values[:n], vectors[:n], values[n:]
    extents = _ordered_extents(points, order, starts, mean_p, np.ascontiguousarray(axes))
    return -np.sort(-extents, axis=1), mass, mean_c, colour_var, counts


_HUE_TABLES: list[tuple[np.ndarray, np.ndarray]] = []


def _hue_tables() -> tuple[np.ndarray, np.ndarray]:
    """``trig (65536, 2)`` and ``scale (256, 2)`` float64: the tables of `_cart_table`.

    The hexagonal hue of a uint8 colour is ``π/3 · (offset + n / c)`` with integer ``n`` (a
    difference of two channels) and ``c`` (the chroma), ``|n| ≤ c``, so a table of the base
    angle and a rotation by the sector offset give the Cartesian colour without a
    ``cos``/``sin`` call per pixel. ``trig[c² + c + n]`` holds ``cos`` and ``sin`` of
    ``π/3 · n / max(c, 1)``: the pairs of one chroma side by side, low chromas (most pixels
    of a real image) in the first kilobytes, so that the lookups stay in cache (a table
    indexed ``[n + 255, c]`` put every chroma's pairs 6 kB apart). ``scale[v]`` holds
    ``1 / max(v, 1)`` and ``v / 255`` (divisions were a third of the conversion's time).
    Built once; entries agree with direct trigonometry to a few ulp.
    """
    if not _HUE_TABLES:
        c = np.repeat(np.arange(256), 2 * np.arange(256) + 1)
        n = np.arange(c.size) - c * c - c  # -c..c for each chroma c
        angle = np.pi / 3.0 * (n.astype(np.float64) / np.maximum(c, 1).astype(np.float64))
        trig = np.empty((c.size, 2))
        trig[:, 0], trig[:, 1] = np.cos(angle), np.sin(angle)
        v = np.arange(256, dtype=np.float64)
        scale = np.empty((256, 2))
        scale[:, 0], scale[:, 1] = 1.0 / np.maximum(v, 1.0), v / 255.0
        _HUE_TABLES.append((trig, scale))
    return _HUE_TABLES[0]


@kernel()
def _cart_table(  # pragma: no cover - compiled
    r8: np.uint8,
    g8: np.uint8,
    b8: np.uint8,
    trig: NDArray[np.float64],
    scale: NDArray[np.float64],
) -> tuple[float, float, float]:
    """Return (s·cos h, s·sin h, v) of one uint8 RGB, by table (the formulas of ``rgb_to_hsv``).

    Branch-free (selects, not jumps): a noisy image's pixels change hue sector at random, and
    mispredicted branches cost more than the arithmetic.
    """
    r, g, b = np.int64(r8), np.int64(g8), np.int64(b8)
    hi = max(r, g, b)
    chroma = hi - min(r, g, b)
    is_r = hi == r
    is_g = hi == g
    # sector offset 0 (the "% 6" of the formula is a full turn), 2 (2π/3) or 4 (4π/3)
    n = g - b if is_r else (b - r if is_g else r - g)
    co = 1.0 if is_r else -0.5
    so = 0.0 if is_r else (0.8660254037844386 if is_g else -0.8660254037844387)
    # unsigned table rows (never negative): numba corrects every signed index
    top = np.uint64(hi)
    s = chroma * scale[top, 0]  # chroma / hi (0 for grey and black: no hue), by table
    at = np.uint64(chroma * chroma + chroma + n)
    cb, sb = trig[at, 0], trig[at, 1]
    return s * (cb * co - sb * so), s * (sb * co + cb * so), scale[top, 1]


@kernel("f4[:, ::1], u1[:, ::1], i8[::1], i8[::1], f8[:, ::1], f8[:, ::1], f8[:, ::1]")
def _ordered_moments(  # pragma: no cover - compiled
    points: NDArray[np.floating],
    colours: NDArray[np.uint8],
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    cart: NDArray[np.float64],
    trig: NDArray[np.float64],
    scale: NDArray[np.float64],
) -> tuple[
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    bool,
]:
    """Two passes per region (means, then centred covariances), colours converted once.

    Sums live in scalars, not in the output arrays: stores into arrays inside the pixel loop
    made numba reload them every pixel (3× slower).
    """
    n_groups = starts.shape[0] - 1
    counts = np.zeros(n_groups, np.int64)
    mean_p = np.zeros((n_groups, 3))
    mean_c = np.zeros((n_groups, 3))
    cov_p = np.zeros((n_groups, 3, 3))
    cov_c = np.zeros((n_groups, 3, 3))
    finite = True
    for g in range(n_groups):
        lo, hi = starts[g], starts[g + 1]
        counts[g] = hi - lo
        c = max(hi - lo, 1)
        sx = sy = sz = su = sv = sw = 0.0
        for k in range(lo, hi):
            i, kk = np.uint64(order[k]), np.uint64(k)  # unsigned: see `_cart_table`
            u, v, w = _cart_table(colours[i, 0], colours[i, 1], colours[i, 2], trig, scale)
            cart[kk, 0], cart[kk, 1], cart[kk, 2] = u, v, w
            sx += np.float64(points[i, 0])
            sy += np.float64(points[i, 1])
            sz += np.float64(points[i, 2])
            su += u
            sv += v
            sw += w
        if not (np.isfinite(sx) and np.isfinite(sy) and np.isfinite(sz)):
            finite = False
        mx, my, mz, mu, mv, mw = sx / c, sy / c, sz / c, su / c, sv / c, sw / c
        pxx = pxy = pxz = pyy = pyz = pzz = 0.0
        cuu = cuv = cuw = cvv = cvw = cww = 0.0
        for k in range(lo, hi):
            i, kk = np.uint64(order[k]), np.uint64(k)
            dx = np.float64(points[i, 0]) - mx
            dy = np.float64(points[i, 1]) - my
            dz = np.float64(points[i, 2]) - mz
            pxx += dx * dx
            pxy += dx * dy
            pxz += dx * dz
            pyy += dy * dy
            pyz += dy * dz
            pzz += dz * dz
            du, dv, dw = cart[kk, 0] - mu, cart[kk, 1] - mv, cart[kk, 2] - mw
            cuu += du * du
            cuv += du * dv
            cuw += du * dw
            cvv += dv * dv
            cvw += dv * dw
            cww += dw * dw
        mean_p[g, 0], mean_p[g, 1], mean_p[g, 2] = mx, my, mz
        mean_c[g, 0], mean_c[g, 1], mean_c[g, 2] = mu, mv, mw
        _store_cov(cov_p[g], pxx / c, pxy / c, pxz / c, pyy / c, pyz / c, pzz / c)
        _store_cov(cov_c[g], cuu / c, cuv / c, cuw / c, cvv / c, cvw / c, cww / c)
    return counts, mean_p, cov_p, mean_c, cov_c, finite


@kernel()
def _store_cov(  # pragma: no cover - compiled
    out: NDArray[np.float64], xx: float, xy: float, xz: float, yy: float, yz: float, zz: float
) -> None:
    """Write a symmetric 3×3 from its six entries."""
    out[0, 0], out[0, 1], out[0, 2] = xx, xy, xz
    out[1, 0], out[1, 1], out[1, 2] = xy, yy, yz
    out[2, 0], out[2, 1], out[2, 2] = xz, yz, zz


@kernel("f4[:, ::1], i8[::1], i8[::1], f8[:, ::1], f8[:, :, ::1]")
def _ordered_extents(  # pragma: no cover - compiled
    points: NDArray[np.floating],
    order: NDArray[np.int64],
    starts: NDArray[np.int64],
    mean: NDArray[np.float64],
    axes: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Per region: max − min of the centred points projected on its principal axes."""
    n_groups = starts.shape[0] - 1
    extents = np.zeros((n_groups, 3))
    for g in range(n_groups):
        if starts[g + 1] == starts[g]:
            continue
        ax = axes[g]
        mx, my, mz = mean[g, 0], mean[g, 1], mean[g, 2]
        h0 = h1 = h2 = -np.inf
        l0 = l1 = l2 = np.inf
        for k in range(starts[g], starts[g + 1]):
            i = np.uint64(order[k])  # unsigned: see `_cart_table`
            dx = np.float64(points[i, 0]) - mx
            dy = np.float64(points[i, 1]) - my
            dz = np.float64(points[i, 2]) - mz
            p0 = dx * ax[0, 0] + dy * ax[1, 0] + dz * ax[2, 0]
            p1 = dx * ax[0, 1] + dy * ax[1, 1] + dz * ax[2, 1]
            p2 = dx * ax[0, 2] + dy * ax[1, 2] + dz * ax[2, 2]
            h0, l0 = max(h0, p0), min(l0, p0)
            h1, l1 = max(h1, p1), min(l1, p1)
            h2, l2 = max(h2, p2), min(l2, p2)
        extents[g, 0], extents[g, 1], extents[g, 2] = h0 - l0, h1 - l1, h2 - l2
    return extents


@kernel("f4[:, ::1], u1[:, ::1], i8[::1], f4[:, ::1], u1[:, ::1]")
def gather_regions(  # pragma: no cover - compiled
    points: NDArray[np.floating],
    colours: NDArray[np.uint8],
    order: NDArray[np.int64],
    points_out: NDArray[np.floating],
    colours_out: NDArray[np.uint8],
) -> None:
    """``points_out[k] = points[order[k]]`` and the same for colours, for k < len(order).

    One compiled pass that lays every region's pixels out contiguously (the objects' arrays,
    and sequential reads for the moment kernels). Consecutive pixels (a region's row runs)
    are copied as one stretch.
    """
    m = order.shape[0]
    p_in, p_out = points.reshape(-1), points_out.reshape(-1)
    c_in, c_out = colours.reshape(-1), colours_out.reshape(-1)
    k = 0
    while k < m:
        first, end = order[k], k + 1
        while end < m and order[end] == first + (end - k):
            end += 1
        src, dst = np.uint64(3 * first), np.uint64(3 * k)  # unsigned: see `_cart_table`
        for j in range(np.uint64(3 * (end - k))):
            p_out[dst + j] = p_in[src + j]
            c_out[dst + j] = c_in[src + j]
        k = end
