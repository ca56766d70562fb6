"""Per-region moments for many regions at once, a region index per point: numpy and numba.

Both versions take points and Cartesian colours of all regions concatenated, with a region
index per point, and return the per-region PCA box extents, mass variances, colour means and
colour variances. Means come first and the second moments are taken about them (two passes), so
that a region 0.8 m from the camera with millimetre spread keeps its precision (one-pass sums of
x² lose it). Covariances are population covariances (÷ N), as in :mod:`rgbd_rbf.features.shape`.

The numpy version is the reference for the kernels, here and in
:mod:`rgbd_rbf.features._ordered` (regions as runs of pixel indices; tests check they agree).
The only per-region work left in Python is the batched ``np.linalg.eigh`` of the (R, 3, 3)
covariances (`eig_descending`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.features.colour import ANGLE_SNAP, HUE_UNDEFINED_TOL

__all__ = ["eig_descending", "grouped_hsv_means", "grouped_shape_colour"]


def grouped_shape_colour(
    points: np.ndarray,
    cart: np.ndarray,
    group: np.ndarray,
    n_groups: int,
    *,
    engine: str = "numba",
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Extents, mass variances, colour means and colour variances of every group.

    Parameters
    ----------
    points : (M, 3) float64
        Positions of all regions' points.
    cart : (M, 3) float64
        Their colours in the Cartesian HSV cylinder.
    group : (M,) int
        Region index of each point, in 0..n_groups − 1.
    n_groups : int
        Number of regions R (a region may be empty: its rows are 0 and its count 0).
    engine : {"numba", "numpy"}
        Compiled kernel or plain numpy.

    Returns
    -------
    extents, mass, colour_mean, colour_var : (R, 3) float64
        Descending where they are eigenvalues or extents.
    counts : (R,) int64
        Points per region.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0.0, 0, 0], [2.0, 0, 0], [5.0, 5, 5]])
    >>> ext, mass, _, _, n = grouped_shape_colour(pts, np.zeros((3, 3)), np.array([0, 0, 1]), 2)
    >>> ext[:, 0].tolist(), mass[:, 0].tolist(), n.tolist()
    ([2.0, 0.0], [1.0, 0.0], [2, 1])
    """
    group = np.ascontiguousarray(group, dtype=np.int64)
    points = np.ascontiguousarray(points, dtype=np.float64)
    cart = np.ascontiguousarray(cart, dtype=np.float64)
    moments = _moments_numba if engine == "numba" else _moments_numpy
    counts, mean_p, cov_p, mean_c, cov_c = moments(points, cart, group, n_groups)
    mass, axes = eig_descending(cov_p)
    colour_var, _ = eig_descending(cov_c)
    extents_fn = _extents_numba if engine == "numba" else _extents_numpy
    extents = extents_fn(points, group, mean_p, np.ascontiguousarray(axes), counts)
    return -np.sort(-extents, axis=1), mass, mean_c, colour_var, counts


def grouped_hsv_means(hsv: np.ndarray, group: np.ndarray, n_groups: int) -> np.ndarray:
    """Per-group paper-form mean colour: (circular mean hue in degrees, mean S, mean V).

    Hue as in :func:`rgbd_rbf.features.colour.circular_mean_hue`: unweighted circular mean over
    the pixels with saturation > 0; 0° when undefined.

    Examples
    --------
    >>> import numpy as np
    >>> hsv = np.array([[np.deg2rad(350.0), 1, 1], [np.deg2rad(10.0), 1, 1], [0, 0, 0.5]])
    >>> grouped_hsv_means(hsv, np.array([0, 0, 1]), 2).round(6).tolist()
    [[0.0, 1.0, 1.0], [0.0, 0.0, 0.5]]
    """
    counts = np.bincount(group, minlength=n_groups).astype(np.float64)
    safe = np.maximum(counts, 1.0)
    has_hue = hsv[:, 1] > 0
    n_hue = np.bincount(group, weights=has_hue, minlength=n_groups)
    cos_sum = np.bincount(group, weights=np.cos(hsv[:, 0]) * has_hue, minlength=n_groups)
    sin_sum = np.bincount(group, weights=np.sin(hsv[:, 0]) * has_hue, minlength=n_groups)
    n_hue_safe = np.maximum(n_hue, 1.0)
    resultant = np.hypot(cos_sum / n_hue_safe, sin_sum / n_hue_safe)
    angle = np.arctan2(sin_sum, cos_sum) % (2.0 * np.pi)
    # as colour.wrap_angle: rounding residue around 0 is 0; as circular_mean_hue: undefined → 0
    snapped = (angle < ANGLE_SNAP) | (angle > 2.0 * np.pi - ANGLE_SNAP)
    undefined = (n_hue == 0) | (resultant < HUE_UNDEFINED_TOL)
    hue = np.where(snapped | undefined, 0.0, np.rad2deg(angle))
    sat = np.bincount(group, weights=hsv[:, 1], minlength=n_groups) / safe
    val = np.bincount(group, weights=hsv[:, 2], minlength=n_groups) / safe
    return np.stack([hue, sat, val], axis=1)


def eig_descending(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched eigh of (R, 3, 3) covariances: eigenvalues descending (≥ 0), vectors as columns.

    Examples
    --------
    >>> import numpy as np
    >>> values, vectors = eig_descending(np.diag([1.0, 4.0, 2.0])[None])
    >>> values.tolist(), vectors[0, :, 0].tolist()
    ([[4.0, 2.0, 1.0]], [0.0, 1.0, 0.0])
    """
    eigval, eigvec = np.linalg.eigh(cov)
    return np.clip(eigval[:, ::-1], 0.0, None), eigvec[:, :, ::-1]


def _moments_numpy(
    points: np.ndarray, cart: np.ndarray, group: np.ndarray, n_groups: int
) -> tuple[np.ndarray, ...]:
    """Return counts, means and population covariances of points and colours per group."""
    counts = np.bincount(group, minlength=n_groups)
    mean_p, cov_p = _mean_cov_numpy(points, group, n_groups, counts)
    mean_c, cov_c = _mean_cov_numpy(cart, group, n_groups, counts)
    return counts, mean_p, cov_p, mean_c, cov_c


def _mean_cov_numpy(
    values: np.ndarray, group: np.ndarray, n_groups: int, counts: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per-group mean (R, 3) and population covariance (R, 3, 3), two passes of bincount."""
    safe = np.maximum(counts, 1).astype(np.float64)
    mean = (
        np.stack(
            [np.bincount(group, weights=values[:, k], minlength=n_groups) for k in range(3)], axis=1
        )
        / safe[:, None]
    )
    centred = values - mean[group]
    cov = np.empty((n_groups, 3, 3))
    for i in range(3):
        for j in range(i, 3):
            s = np.bincount(group, weights=centred[:, i] * centred[:, j], minlength=n_groups)
            cov[:, i, j] = cov[:, j, i] = s / safe
    return mean, cov


def _extents_numpy(
    points: np.ndarray, group: np.ndarray, mean: np.ndarray, axes: np.ndarray, counts: np.ndarray
) -> np.ndarray:
    """Per-group max − min of the centred points projected on their own principal axes."""
    projected = np.einsum("ni,nij->nj", points - mean[group], axes[group])
    # Sort by group once, then reduce each contiguous run: no per-region scans.
    order = np.argsort(group, kind="stable")
    nonempty = np.flatnonzero(counts)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])[nonempty]
    extents = np.zeros((len(counts), 3))
    if len(nonempty):
        sorted_proj = projected[order]
        high = np.maximum.reduceat(sorted_proj, starts, axis=0)
        low = np.minimum.reduceat(sorted_proj, starts, axis=0)
        extents[nonempty] = high - low
    return extents


@kernel(nogil=False)
def _normalise_covariances(
    cov_p: NDArray[np.float64], cov_c: NDArray[np.float64], counts: NDArray[np.int64]
) -> None:
    """Divide the upper-triangle sums by each group's count and mirror them (in place)."""
    for g in range(cov_p.shape[0]):
        c = max(counts[g], 1)
        for a in range(3):
            for b in range(a, 3):
                cov_p[g, a, b] /= c
                cov_c[g, a, b] /= c
                cov_p[g, b, a] = cov_p[g, a, b]
                cov_c[g, b, a] = cov_c[g, a, b]


@kernel("f8[:, ::1], f8[:, ::1], i8[::1], i8", nogil=False)
def _moments_numba(  # pragma: no cover - compiled
    points: NDArray[np.float64], cart: NDArray[np.float64], group: NDArray[np.int64], n_groups: int
) -> tuple[
    NDArray[np.int64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
    NDArray[np.float64],
]:
    """Numba twin of ``_moments_numpy``: two passes over the points, no temporaries."""
    counts = np.zeros(n_groups, np.int64)
    mean_p = np.zeros((n_groups, 3))
    mean_c = np.zeros((n_groups, 3))
    for n in range(points.shape[0]):
        g = group[n]
        counts[g] += 1
        for k in range(3):
            mean_p[g, k] += points[n, k]
            mean_c[g, k] += cart[n, k]
    for g in range(n_groups):
        if counts[g] > 0:
            for k in range(3):
                mean_p[g, k] /= counts[g]
                mean_c[g, k] /= counts[g]
    cov_p = np.zeros((n_groups, 3, 3))
    cov_c = np.zeros((n_groups, 3, 3))
    dp = np.empty(3)
    dc = np.empty(3)
    for n in range(points.shape[0]):
        g = group[n]
        for k in range(3):
            dp[k] = points[n, k] - mean_p[g, k]
            dc[k] = cart[n, k] - mean_c[g, k]
        for i in range(3):
            for j in range(i, 3):
                cov_p[g, i, j] += dp[i] * dp[j]
                cov_c[g, i, j] += dc[i] * dc[j]
    _normalise_covariances(cov_p, cov_c, counts)
    return counts, mean_p, cov_p, mean_c, cov_c


@kernel("f8[:, ::1], i8[::1], f8[:, ::1], f8[:, :, ::1], i8[::1]", nogil=False)
def _extents_numba(  # pragma: no cover - compiled
    points: NDArray[np.float64],
    group: NDArray[np.int64],
    mean: NDArray[np.float64],
    axes: NDArray[np.float64],
    counts: NDArray[np.int64],
) -> NDArray[np.float64]:
    """Numba twin of ``_extents_numpy``: one pass keeping per-group min and max."""
    n_groups = counts.shape[0]
    high = np.full((n_groups, 3), -np.inf)
    low = np.full((n_groups, 3), np.inf)
    for n in range(points.shape[0]):
        g = group[n]
        for j in range(3):
            p = 0.0
            for i in range(3):
                p += (points[n, i] - mean[g, i]) * axes[g, i, j]
            high[g, j] = max(high[g, j], p)
            low[g, j] = min(low[g, j], p)
    extents = np.zeros((n_groups, 3))
    for g in range(n_groups):
        if counts[g] > 0:
            for j in range(3):
                extents[g, j] = high[g, j] - low[g, j]
    return extents
