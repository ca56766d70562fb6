"""Surface cues of one region: how its visible surface bends, free of its size and colour.

The signature's numbers (box sides, mass, colour) describe *this* object; another box of the
same category is larger, another cylinder has another colour. What stays is the kind of
surface the camera sees: a box shows flat faces (its normals gather in one or two
directions), a cylinder a side that turns (its normals spread along an arc), a ball or an
apple a dome (they spread every way).

`surface_cues` measures that from the region's points alone. It takes `SURFACE_SAMPLES`
points spread over the region (in the order given: for a region read off an image, pixel
order), so a neighbourhood of `SURFACE_NEIGHBOURS` of them covers the same share of any
region whatever its size or range: the cues are scale-free, and a large neighbourhood keeps
the depth sensor's quantisation out of the normals. Each point's normal is the least
principal axis of its neighbourhood: its `SURFACE_NEIGHBOURS` nearest samples (itself
included), a tie at the last distance going to the sample earlier in the region, so the
neighbourhood is defined by the points alone (a tree search's own order would pick another
of two equally far samples, and depth images tie often). Then:

- ``normal_mu2``, ``normal_mu3``: the second and third eigenvalues of the normals' scatter
  matrix (mean of n nᵀ; a normal's sign does not matter; the three sum to 1): a flat face
  gives (≈0, ≈0), two faces or an arc a large ``mu2``, a dome a large ``mu3``;
- ``flat_share_1``, ``flat_share_2``: the largest share of normals within
  `SURFACE_FLAT_ANGLE` degrees of one direction, then of the rest around a second
  direction: a box's faces, where a turning surface has none;
- ``variation``: the median over the points of their neighbourhood's surface variation
  (smallest eigenvalue over the sum, times 3, in [0, 1]): 0 on a plane.

The neighbourhood size, the sample count and the angle are set by hand (not tuned on any
data); the directions tried for the shares are `SURFACE_CANDIDATES` of the sampled normals.
Cost: about 5–10 ms of one core per region here (the neighbour search and the 600 small
eigen-decompositions). `surface_cues_of_regions` computes the regions of a frame in one
compiled pass at about 1 ms each (``benchmarks/bench_surface.json``), the same cues.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from rgbd_rbf.errors import InputError

__all__ = [
    "SURFACE_CANDIDATES",
    "SURFACE_CUE_NAMES",
    "SURFACE_FLAT_ANGLE",
    "SURFACE_NEIGHBOURS",
    "SURFACE_SAMPLES",
    "nearest_samples",
    "region_surface_cues",
    "surface_cues",
    "surface_cues_of_regions",
]

SURFACE_CUE_NAMES = ("normal_mu2", "normal_mu3", "flat_share_1", "flat_share_2", "variation")
SURFACE_SAMPLES = 600
"""Points of a region the cues are computed on (every point when it has fewer)."""
SURFACE_NEIGHBOURS = 16
"""Neighbours (among the samples) whose principal axes give a point's normal."""
SURFACE_FLAT_ANGLE = 12.0
"""Degrees within which two normals count as one face's."""
SURFACE_CANDIDATES = 150
"""Sampled normals tried as a face's direction."""


def _spread(n: int, count: int) -> np.ndarray:
    """``count`` indices spread evenly over ``range(n)`` (all of them when ``n <= count``)."""
    if n <= count:
        return np.arange(n)
    spread: np.ndarray = np.linspace(0, n - 1, count).round().astype(np.intp)
    return spread


def surface_cues(points: np.ndarray) -> np.ndarray:
    """Return the five `SURFACE_CUE_NAMES` cues of one region's points, ``(5,)`` float64.

    Parameters
    ----------
    points : (N, 3) float
        The region's positions (any unit: the cues are scale-free); non-finite rows are
        ignored. At least ``SURFACE_NEIGHBOURS + 1`` finite points.

    Returns
    -------
    (5,) float64
        ``normal_mu2, normal_mu3, flat_share_1, flat_share_2, variation``.

    Raises
    ------
    InputError
        ``points`` not ``(N, 3)``, or too few finite points.

    Examples
    --------
    >>> u, v = np.meshgrid(np.linspace(0, 0.2, 30), np.linspace(0, 0.2, 30))
    >>> plane = np.c_[u.ravel(), v.ravel(), np.full(u.size, 1.0)]
    >>> cues = surface_cues(plane)
    >>> [round(float(c), 3) for c in cues]
    [0.0, 0.0, 1.0, 0.0, 0.0]
    >>> t, h = np.meshgrid(np.linspace(-1.0, 1.0, 40), np.linspace(0, 0.2, 20))
    >>> side = np.c_[0.05 * np.sin(t.ravel()), h.ravel(), 1 - 0.05 * np.cos(t.ravel())]
    >>> bool(surface_cues(side)[2] < 0.5)  # a turning side has no dominant face
    True
    """
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3:
        raise InputError(f"surface cues need (N, 3) points; got shape {P.shape}")
    P = P[np.isfinite(P).all(axis=1)]
    if len(P) < SURFACE_NEIGHBOURS + 1:
        raise InputError(
            f"surface cues need at least {SURFACE_NEIGHBOURS + 1} finite points; got {len(P)}"
        )
    P = P[_spread(len(P), SURFACE_SAMPLES)]
    patches = P[nearest_samples(P)]
    patches -= patches.mean(axis=1, keepdims=True)
    scatter = np.einsum("mki,mkj->mij", patches, patches) / SURFACE_NEIGHBOURS
    values, vectors = np.linalg.eigh(scatter)  # ascending: column 0 is the normal
    normals = vectors[:, :, 0]
    total = values.sum(axis=1)
    flat = total <= 0  # every neighbour on one point: no surface to bend
    variation = np.where(flat, 0.0, 3.0 * values[:, 0] / np.where(flat, 1.0, total))
    mu = np.linalg.eigvalsh(normals.T @ normals / len(P))[::-1]
    close = np.abs(normals[_spread(len(P), SURFACE_CANDIDATES)] @ normals.T) > np.cos(
        np.radians(SURFACE_FLAT_ANGLE)
    )
    share = close.mean(axis=1)
    first = int(np.argmax(share))
    rest = ~close[first]
    second = float(close[:, rest].sum(axis=1).max()) / len(P) if rest.any() else 0.0
    cues = [mu[1], mu[2], share[first], second, float(np.median(variation))]
    return np.clip(np.array(cues, dtype=np.float64), 0.0, 1.0)


def region_surface_cues(points: np.ndarray) -> np.ndarray:
    """Return `surface_cues` of one region through the compiled kernel when there is one.

    The cues a model trains on and those the recognizer gives a region of a frame
    (`surface_cues_of_regions`) come from one implementation. Too few points raise the
    reference's `InputError`.

    Examples
    --------
    >>> u, v = np.meshgrid(np.linspace(0, 0.2, 30), np.linspace(0, 0.2, 30))
    >>> plane = np.c_[u.ravel(), v.ravel(), np.full(u.size, 1.0)]
    >>> region_surface_cues(plane).round(3).tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0]
    """
    P = np.asarray(points)
    if P.ndim == 2 and P.shape[1] == 3:
        cues: np.ndarray = surface_cues_of_regions(P, [0, len(P)])[0]
        if not np.isnan(cues).any():
            return cues
    return surface_cues(P)  # the reference names what is wrong


def nearest_samples(P: np.ndarray) -> np.ndarray:
    """Return ``(m, SURFACE_NEIGHBOURS)`` int: each row's nearest rows of ``P (m, 3)``, in order.

    By squared distance (summed ``dx² + dy² + dz²``), ties by the lower row: what a stable
    sort of every row's distances gives. A row is its own nearest. scipy's ``cKDTree`` finds
    twice as many candidates; a row whose candidates might not hold every sample as near as
    its last neighbour (more ties than candidates) is sorted in full. At least
    ``SURFACE_NEIGHBOURS`` rows, whose squared distances are finite (an `InputError`
    otherwise).

    Examples
    --------
    >>> P = np.array([[0.0, 0, 0], [1, 0, 0], [-1, 0, 0]] + [[9.0, 9, k] for k in range(15)])
    >>> nearest_samples(P)[0, :3].tolist()  # the two at distance 1: the earlier first
    [0, 1, 2]
    """
    k, m = SURFACE_NEIGHBOURS, len(P)
    if m < k:
        raise InputError(f"nearest samples need at least {k} rows; got {m}")
    spread = np.ptp(P, axis=0)
    with np.errstate(over="ignore"):
        finite = bool(np.isfinite(spread @ spread))
    if not finite:  # the tree reports no neighbour past an infinite distance
        raise InputError(
            "nearest samples need points whose squared distances are finite; got a spread of "
            f"{float(spread.max()):.3g} along an axis"
        )
    wide = min(m, 2 * k)
    _, found = cKDTree(P).query(P, wide)
    found = np.sort(found.reshape(m, wide), axis=1)  # index order: a stable sort keeps it
    order, kth, far = _by_distance(P, P, found, k)
    near: np.ndarray = np.take_along_axis(found, order[:, :k], axis=1)
    if wide < m:  # cKDTree's distances round otherwise: a margin far above rounding proves
        every = np.arange(m)[None, :]  # that no sample left out is as near as the k-th
        for i in np.flatnonzero(far <= kth * (1.0 + 1e-9)):
            near[i] = _by_distance(P, P[i : i + 1], every, k)[0][0, :k]
    return near


def _by_distance(
    P: np.ndarray, centres: np.ndarray, candidates: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each centre's candidate rows of ``P`` in stable order of squared distance.

    Returns the order, the k-th distance and the largest, one per centre.
    """
    gap = P[candidates] - centres[:, None, :]
    d = gap[..., 0] ** 2 + gap[..., 1] ** 2 + gap[..., 2] ** 2
    order = np.argsort(d, axis=1, kind="stable")
    kth = np.take_along_axis(d, order[:, k - 1 : k], axis=1)[:, 0]
    return order, kth, d.max(axis=1)


def surface_cues_of_regions(
    points: ArrayLike,
    starts: ArrayLike,
    wanted: ArrayLike | None = None,
    *,
    engine: Literal["numba", "numpy"] = "numba",
) -> np.ndarray:
    """Return the cues of many regions of one frame, ``(n, 5)`` float64, in one pass.

    Parameters
    ----------
    points : (M, 3) float
        The regions' points one after another: region r is ``points[starts[r]:starts[r + 1]]``
        (any unit; non-finite rows ignored). float32 is read as it is, anything else as float64.
    starts : (n + 1,) int
        Where each region starts, rising from ``starts[0] >= 0`` to ``starts[n] <= M``.
    wanted : (n,) bool, optional
        The regions to compute (default: all); the others cost nothing.
    engine : {"numba", "numpy"}
        The compiled kernel, or `surface_cues` region by region (the reference). They pick
        the same neighbours (ties at the last distance to the earlier sample) and give the
        same cues within 1e-12 (the kernel's 3 × 3 eigen-decompositions are Jacobi
        rotations, the reference's LAPACK's).

    Returns
    -------
    (n, 5) float64
        Row r is ``surface_cues`` of region r; NaN for a region not wanted or with fewer than
        ``SURFACE_NEIGHBOURS + 1`` finite points.

    Raises
    ------
    InputError
        ``points`` not ``(M, 3)``, ``starts`` not rising within them, or ``wanted`` not one
        bool per region.

    Examples
    --------
    >>> u, v = np.meshgrid(np.linspace(0, 0.2, 30), np.linspace(0, 0.2, 30))
    >>> plane = np.c_[u.ravel(), v.ravel(), np.full(u.size, 1.0)]
    >>> points = np.vstack([plane, plane[:10]])  # a plane, then a region of 10 points
    >>> cues = surface_cues_of_regions(points, [0, 900, 910])
    >>> cues.round(3).tolist()[0], bool(np.isnan(cues[1]).all())
    ([0.0, 0.0, 1.0, 0.0, 0.0], True)
    """
    P, bounds, chosen = _check_regions(points, starts, wanted)
    if engine == "numba":
        from rgbd_rbf.features._surface_kernels import compiled_surface_cues

        cues = compiled_surface_cues(P, bounds, chosen)
        if cues is not None:
            return cues
    elif engine != "numpy":
        raise InputError(f"engine must be 'numba' or 'numpy'; got {engine!r}")
    out = np.full((len(chosen), len(SURFACE_CUE_NAMES)), np.nan)
    for r in np.flatnonzero(chosen):
        region = P[bounds[r] : bounds[r + 1]]
        if np.isfinite(region).all(axis=1).sum() > SURFACE_NEIGHBOURS:
            out[r] = surface_cues(region)
    return out


def _check_regions(
    points: ArrayLike, starts: ArrayLike, wanted: ArrayLike | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the points (float32 or float64, C order), int64 starts and bool mask, checked."""
    P = np.asarray(points)
    if P.dtype != np.float32:
        P = P.astype(np.float64, copy=False)
    P = np.ascontiguousarray(P)
    if P.ndim != 2 or P.shape[1] != 3:
        raise InputError(f"surface cues need (M, 3) points; got shape {P.shape}")
    bounds = np.ascontiguousarray(starts, dtype=np.int64)
    if bounds.ndim != 1 or bounds.size == 0:
        raise InputError(f"starts must be (n + 1,) region starts; got shape {bounds.shape}")
    if bounds[0] < 0 or bounds[-1] > len(P) or (np.diff(bounds) < 0).any():
        raise InputError(
            f"starts must rise from 0 or more to at most {len(P)} (the number of points); "
            f"got {bounds[:8].tolist()}{' ...' if bounds.size > 8 else ''}"
        )
    n = bounds.size - 1
    chosen = np.ones(n, bool) if wanted is None else np.asarray(wanted)
    if chosen.dtype != np.bool_ or chosen.shape != (n,):
        raise InputError(
            f"wanted must be ({n},) bool, one per region of starts; "
            f"got {chosen.dtype} of shape {chosen.shape}"
        )
    return P, bounds, np.ascontiguousarray(chosen)
