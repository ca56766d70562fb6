"""The surface cues of `rgbd_rbf.features.surface` in one compiled pass per region (private).

:func:`region_surface_cues` computes, for every wanted region of a frame, what
`rgbd_rbf.features.surface.surface_cues` computes with numpy and scipy (it is the reference;
the tests check that the cues agree): the same samples, neighbourhoods, normals, shares and
median, summed in the same order, and the same neighbours. Two things differ in how:

* the 16 nearest samples come from all 600 × 600 squared distances (`_nearest`), each
  summed ``dx² + dy² + dz²`` as the reference sums them, a tie at the 16th distance keeping
  the sample earlier in the region, as the reference's stable order does (it searches
  candidates with scipy's ``cKDTree`` first). Depth images tie often: on the desk_1
  frames, 409 of 704 regions have such a tie, and a tree's own order would move their cues
  by up to 0.043 on a share. A uniform grid (the distances of a few cells around each
  sample, a provable stop, the same ties) finds the same neighbours but was measured no
  faster at 600 samples: choosing and ordering the 16, not the distances, is most of the
  pass's cost;
* the 3 × 3 eigen-decompositions are cyclic Jacobi rotations (`_jacobi3`), accurate to a
  few units of the last place like LAPACK's, not bit for bit the same. Where a normal is
  not defined (a neighbourhood on one straight line: any direction across it will do) the
  two pick different ones.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["compiled_surface_cues", "region_surface_cues"]

# the constants of `surface`, repeated here so that numba freezes them into the kernels (the
# tests check that they agree); the cosine is numpy's, as the reference computes it
_SAMPLES = 600
_NEIGHBOURS = 16
_CANDIDATES = 150
_COS_FLAT = float(np.cos(np.radians(12.0)))
_SWEEPS = 50  # Jacobi converges quadratically: a 3 × 3 matrix takes 4-6 sweeps


@kernel()
def _spread_index(i: int, n: int, count: int) -> int:  # pragma: no cover - compiled
    """Return the i-th of ``count`` indices spread over ``range(n)`` (`surface._spread`)."""
    if n <= count:
        return i
    if i == count - 1:  # numpy's linspace ends exactly on its stop
        return n - 1
    step = (n - 1) / (count - 1)
    return int(np.rint(i * step))


@kernel()
def _sample(
    points: NDArray[np.floating], lo: int, hi: int, out: NDArray[np.float64]
) -> int:  # pragma: no cover - compiled
    """Copy the spread samples of the finite rows ``points[lo:hi]`` into the columns of ``out``.

    Returns their count (the finite rows' when there are at most `_NEIGHBOURS`: none copied).
    """
    finite = 0
    for i in range(lo, hi):
        if np.isfinite(points[i, 0]) and np.isfinite(points[i, 1]) and np.isfinite(points[i, 2]):
            finite += 1
    m = min(finite, _SAMPLES)
    if finite <= _NEIGHBOURS:
        return finite
    k, s, want = 0, 0, _spread_index(0, finite, _SAMPLES)
    for i in range(lo, hi):
        if not (
            np.isfinite(points[i, 0]) and np.isfinite(points[i, 1]) and np.isfinite(points[i, 2])
        ):
            continue
        if k == want:
            for c in range(3):
                out[c, s] = points[i, c]
            s += 1
            if s == m:
                break
            want = _spread_index(s, finite, _SAMPLES)
        k += 1
    return m


@kernel()
def _nearest(
    S: NDArray[np.float64],
    m: int,
    i: int,
    guess: float,
    d: NDArray[np.float64],
    keep: NDArray[np.int64],
    dist: NDArray[np.float64],
    near: NDArray[np.int64],
) -> float:  # pragma: no cover - compiled
    """``near`` ← the `_NEIGHBOURS` samples nearest sample i, by distance, then by index.

    The samples are the columns of ``S`` (3, m); ``guess`` is a squared distance that
    about `_NEIGHBOURS` of them may be within (1.5 times the last sample's). All m squared
    distances are computed (one vectorised pass), then a bound that keeps at least
    `_NEIGHBOURS` and not many more is found by counting, and only the samples within it are
    sorted: the 16 smallest of those are the 16 smallest of all, so the result is exact and
    the same as a full stable sort's. When the bound is the guess or below, only the samples
    from the first to the last within the guess are scanned for them (samples in pixel order:
    a sample's neighbours are a few rows of the region apart). Returns the 16th squared
    distance (the next guess).
    """
    x, y, z = S[0, i], S[1, i], S[2, i]
    count = 0  # within the guess, counted in the same pass
    first, final = m, -1  # the first and last samples within the guess, found there too
    for j in range(m):
        dx, dy, dz = S[0, j] - x, S[1, j] - y, S[2, j] - z
        dj = dx * dx + dy * dy + dz * dz  # summed in the reference's order
        d[j] = dj
        within = dj <= guess
        count += within
        first = min(first, j if within else m)
        final = max(final, j if within else -1)
    bound, enough = guess, np.inf  # enough: a bound known to keep enough samples
    for attempt in range(8):  # a few tries; any bound that keeps enough will do
        if attempt:
            count = 0
            for j in range(m):
                count += d[j] <= bound
        if count >= _NEIGHBOURS:
            enough = bound
            if count <= 2 * _NEIGHBOURS:
                break
            # on a surface the count grows about as the squared radius: aim at 1.5 times enough
            bound = bound * 1.5 * _NEIGHBOURS / count if bound < np.inf else _scale(d, m)
        elif 4.0 * bound >= enough or bound == 0.0:
            break
        else:
            bound *= 4.0
    if not enough <= guess:  # a wider bound: the samples within may lie past the window
        first, final = 0, m - 1
    bound = enough
    kept = 0
    for j in range(first, final + 1):  # those within, in order: written always, kept if within
        keep[kept] = j
        kept += d[j] <= bound
    filled, last = 0, _NEIGHBOURS - 1
    for c in range(kept):
        j = keep[c]
        dj = d[j]
        if filled < _NEIGHBOURS:
            pos = filled
            filled += 1
        elif dj < dist[last]:  # equal ones come later in j: the earlier stays
            pos = last
        else:
            continue
        while pos > 0 and dist[pos - 1] > dj:
            dist[pos], near[pos] = dist[pos - 1], near[pos - 1]
            pos -= 1
        dist[pos], near[pos] = dj, j
    return float(dist[last])


@kernel()
def _scale(d: NDArray[np.float64], m: int) -> float:  # pragma: no cover - compiled
    """Return a first bound: the mean squared distance, shrunk to keep about 1.5 × 16 samples."""
    total = 0.0
    for j in range(m):
        total += d[j]
    return total / m * 1.5 * _NEIGHBOURS / m


@kernel()
def _jacobi3(
    a: NDArray[np.float64], values: NDArray[np.float64], vectors: NDArray[np.float64]
) -> None:  # pragma: no cover - compiled
    """Eigen-decompose the symmetric 3 × 3 ``a`` (overwritten): ascending, vectors as columns.

    Cyclic Jacobi (Golub & Van Loan, Algorithm 8.5.3) with the stable rotation of their
    Algorithm 8.5.1; a rotation is skipped once its entry no longer changes either diagonal
    entry it would move (Numerical Recipes' test), which ends the sweeps.
    """
    for r in range(3):
        for c in range(3):
            vectors[r, c] = 1.0 if r == c else 0.0
    for _ in range(_SWEEPS):
        rotated = False
        for p in range(2):
            for q in range(p + 1, 3):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                g = 100.0 * abs(apq)
                if abs(a[p, p]) + g == abs(a[p, p]) and abs(a[q, q]) + g == abs(a[q, q]):
                    a[p, q] = a[q, p] = 0.0
                    continue
                rotated = True
                tau = (a[q, q] - a[p, p]) / (2.0 * apq)
                t = 1.0 / (abs(tau) + np.sqrt(1.0 + tau * tau))
                if tau < 0.0:
                    t = -t
                cs = 1.0 / np.sqrt(1.0 + t * t)
                sn = t * cs
                for k in range(3):  # a ← a J (columns p, q)
                    akp, akq = a[k, p], a[k, q]
                    a[k, p], a[k, q] = cs * akp - sn * akq, sn * akp + cs * akq
                for k in range(3):  # a ← Jᵀ a (rows p, q)
                    apk, aqk = a[p, k], a[q, k]
                    a[p, k], a[q, k] = cs * apk - sn * aqk, sn * apk + cs * aqk
                a[p, q] = a[q, p] = 0.0
                for k in range(3):
                    vkp, vkq = vectors[k, p], vectors[k, q]
                    vectors[k, p], vectors[k, q] = cs * vkp - sn * vkq, sn * vkp + cs * vkq
        if not rotated:
            break
    for k in range(3):
        values[k] = a[k, k]
    for k in range(1, 3):  # insertion sort of three, carrying the columns
        j = k
        while j > 0 and values[j - 1] > values[j]:
            values[j - 1], values[j] = values[j], values[j - 1]
            for r in range(3):
                vectors[r, j - 1], vectors[r, j] = vectors[r, j], vectors[r, j - 1]
            j -= 1


@kernel()
def _normals(
    S: NDArray[np.float64],
    m: int,
    normals: NDArray[np.float64],
    variation: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """Each sample's normal (a column of ``normals``) and surface variation, from its scatter."""
    dist = np.empty(_NEIGHBOURS)
    near = np.empty(_NEIGHBOURS, np.int64)
    patch = np.empty((3, _NEIGHBOURS))
    scatter = np.empty((3, 3))
    values = np.empty(3)
    vectors = np.empty((3, 3))
    d = np.empty(m)
    keep = np.empty(m, np.int64)
    guess = np.inf
    for i in range(m):
        guess = 1.5 * _nearest(S, m, i, guess, d, keep, dist, near)
        for c in range(3):  # numpy's mean over the neighbours: summed in order, then divided
            total = 0.0
            for k in range(_NEIGHBOURS):
                total += S[c, near[k]]
            mean = total / _NEIGHBOURS
            for k in range(_NEIGHBOURS):
                patch[c, k] = S[c, near[k]] - mean
        for a in range(3):
            for b in range(a, 3):
                total = 0.0
                for k in range(_NEIGHBOURS):
                    total += patch[a, k] * patch[b, k]
                scatter[a, b] = scatter[b, a] = total / _NEIGHBOURS
        _jacobi3(scatter, values, vectors)  # ascending: column 0 is the normal
        for c in range(3):
            normals[c, i] = vectors[c, 0]
        total = values[0] + values[1] + values[2]
        # every neighbour on one point: no surface to bend
        variation[i] = 0.0 if total <= 0.0 else 3.0 * values[0] / total


@kernel()
def _shares(
    normals: NDArray[np.float64], m: int, close: NDArray[np.bool_]
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Return the largest share of normals near one candidate, then of the rest near another."""
    n_cand = min(m, _CANDIDATES)
    best, first = -1, 0
    for c in range(n_cand):
        i = _spread_index(c, m, _CANDIDATES)
        x, y, z = normals[0, i], normals[1, i], normals[2, i]
        count = 0
        for j in range(m):
            near = abs(x * normals[0, j] + y * normals[1, j] + z * normals[2, j]) > _COS_FLAT
            close[c, j] = near
            count += near
        if count > best:  # the first of equal shares, as argmax takes
            best, first = count, c
    second = 0
    for c in range(n_cand):
        count = 0
        for j in range(m):
            count += close[c, j] and not close[first, j]
        second = max(second, count)
    return best / m, second / m


@kernel()
def _cues(
    S: NDArray[np.float64],
    m: int,
    normals: NDArray[np.float64],
    variation: NDArray[np.float64],
    close: NDArray[np.bool_],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``out`` (5,) ← the cues of the ``m`` samples ``S[:, :m]`` (m > `_NEIGHBOURS`)."""
    _normals(S, m, normals, variation)
    scatter = np.zeros((3, 3))
    for i in range(m):
        for a in range(3):
            for b in range(3):
                scatter[a, b] += normals[a, i] * normals[b, i]
    for a in range(3):
        for b in range(3):
            scatter[a, b] /= m
    values = np.empty(3)
    vectors = np.empty((3, 3))
    _jacobi3(scatter, values, vectors)
    out[0], out[1] = values[1], values[0]  # the second and third largest
    out[2], out[3] = _shares(normals, m, close)
    ordered = np.sort(variation[:m])
    half = m // 2
    out[4] = ordered[half] if m % 2 else (ordered[half - 1] + ordered[half]) / 2.0
    for k in range(5):
        out[k] = min(max(out[k], 0.0), 1.0)


@kernel(
    "const f4[:, ::1], const i8[::1], const b1[::1], f8[:, ::1]",
    "const f8[:, ::1], const i8[::1], const b1[::1], f8[:, ::1]",
)
def region_surface_cues(
    points: NDArray[np.floating],
    starts: NDArray[np.int64],
    wanted: NDArray[np.bool_],
    out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled
    """``out`` (n, 5) ← the cues of each wanted region ``points[starts[r]:starts[r + 1]]``.

    Rows of regions not wanted, or with at most `_NEIGHBOURS` finite points, are NaN. The
    caller checks that ``starts`` (n + 1,) rises within ``points`` (M, 3) and that ``out``
    has ``n = len(wanted)`` rows: the kernel reads without bounds checks.
    """
    S = np.empty((3, _SAMPLES))  # columns: more of each row in one cache line
    normals = np.empty((3, _SAMPLES))
    variation = np.empty(_SAMPLES)
    close = np.empty((_CANDIDATES, _SAMPLES), np.bool_)
    for r in range(wanted.size):
        for k in range(5):
            out[r, k] = np.nan
        if not wanted[r]:
            continue
        m = _sample(points, starts[r], starts[r + 1], S)
        if m > _NEIGHBOURS:
            _cues(S, m, normals, variation, close, out[r])


def compiled_surface_cues(
    points: np.ndarray, starts: np.ndarray, wanted: np.ndarray
) -> NDArray[np.float64] | None:
    """`region_surface_cues` of checked arrays, or None (then loop the numpy reference).

    ``points`` (M, 3) C-contiguous float32 or float64, ``starts`` (n + 1,) int64 rising from
    0 or more to M or less, ``wanted`` (n,) bool; anything else is left to the caller.

    Examples
    --------
    >>> u, v = np.meshgrid(np.linspace(0, 0.2, 30), np.linspace(0, 0.2, 30))
    >>> plane = np.c_[u.ravel(), v.ravel(), np.ones(u.size)]
    >>> compiled_surface_cues(plane, np.array([0, 900]), np.array([True])).round(3).tolist()
    [[0.0, 0.0, 1.0, 0.0, 0.0]]
    """
    if points.dtype not in (np.float32, np.float64) or not points.flags.c_contiguous:
        return None
    if points.ndim != 2 or points.shape[1] != 3 or starts.dtype != np.int64 or starts.ndim != 1:
        return None
    if wanted.dtype != np.bool_ or wanted.shape != (starts.size - 1,):
        return None
    if starts.size and (starts[0] < 0 or starts[-1] > len(points) or np.any(np.diff(starts) < 0)):
        return None
    out = np.empty((wanted.size, 5))
    region_surface_cues(points, starts, np.ascontiguousarray(wanted), out)
    return out
