"""The 16 nearest samples of each sample of a region, through a uniform grid (private).

The surface kernel (`rgbd_rbf.features._surface_kernels`) needs, for each of a region's (at
most 600) samples, the `_NEIGHBOURS` samples nearest it: by squared distance summed
``dx² + dy² + dz²`` as `rgbd_rbf.features.surface.nearest_samples` sums it, a tie going to
the sample earlier in the region. All m × m distances were most of the kernel's time; here a
query computes those of a few grid cells around it, and finds the same neighbours.

`_grid` counting-sorts the samples into a uniform grid over their bounding box, cells about
`_PER_CELL` samples wide on the region's surface (its box's two longest sides). It records,
from the samples themselves rather than the cells' edges (so that no rounding of an edge can
hide a sample), each cell's box and, along each axis, the lowest coordinate of the samples in
a slab of cells and the slabs after it, and the highest of a slab and the slabs before it.

`_nearest` computes the distances of the samples in the block of cells within a guessed
radius of the query (the last query's 16th distance, times 1.5), keeps those within it, and
takes the 16 first in order of (squared distance, index). It stops once the 16th distance is
below that of every sample outside the block (the nearest slab coordinate beyond it, per axis
and side); else it widens the block, or the radius when fewer than 16 were within. The test
is strict and exact: rounding is monotone, so a sample's computed distance is at least the
bound computed the same way from a coordinate no nearer, and a sample only as far as the
16th (a tie) is always within the block. A grid of one cell (every sample on one point, or
an extent beyond floating point) searches all samples.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

__all__: list[str] = []

_NEIGHBOURS = 16  # `surface.SURFACE_NEIGHBOURS` (the tests check it)
_PER_CELL = 8.0  # samples a cell holds on a flat region: one shell around a query then suffices
CELLS = 4096  # at most this many cells, so that the scratch is fixed
AXIS_CELLS = 1024  # at most this many along one axis

Floats = NDArray[np.float64]
Ints = NDArray[np.int64]
Grid = tuple[Floats, Ints, Ints, Ints, Ints, Floats, Floats, Floats, Ints, Ints]


@kernel()
def scratch(samples: int) -> Grid:  # pragma: no cover - compiled
    """Return the arrays of a grid of up to ``samples`` samples (`_grid` fills them).

    ``G`` (3, samples) the samples in cell order, ``order`` the sample at each column of
    ``G``, ``where`` (3, samples) each sample's cell along each axis, ``starts`` (CELLS + 1,)
    where each cell's columns start, ``dims`` the cells along each axis then the axes from
    the slowest to the fastest varying in the cells' order, ``frame`` the grid's lowest
    corner and one over its cell side, ``slabs`` (6, AXIS_CELLS) per axis the lowest
    coordinate of a slab and the slabs after it, then the highest of a slab and the slabs
    before it; then a query's candidates (their squared distances and columns) and block
    (its first then last cells along each axis).
    """
    return (
        np.empty((3, samples)),
        np.empty(samples, np.int64),
        np.empty((3, samples), np.int64),
        np.empty(CELLS + 1, np.int64),
        np.empty(6, np.int64),
        np.empty(4),
        np.empty((6, AXIS_CELLS)),
        np.empty(samples),
        np.empty(samples, np.int64),
        np.empty(6, np.int64),
    )


@kernel()
def _cells(S: Floats, m: int, dims: Ints, frame: Floats) -> None:  # pragma: no cover - compiled
    """``dims`` and ``frame`` (see `scratch`) of the grid of the samples ``S[:, :m]``.

    The cell side is chosen for `_PER_CELL` samples on the box's two longest sides, or along
    the longest when the samples lie on a line. The cells run fastest along the longest side,
    so that a row of cells along it is one run of columns.
    """
    e = np.empty(3)
    for a in range(3):
        low, high = S[a, 0], S[a, 0]
        for j in range(1, m):
            low, high = min(low, S[a, j]), max(high, S[a, j])
        frame[a], e[a] = low, high - low
    by_extent = np.argsort(e)  # the fastest varying axis last
    longest, second = e[by_extent[2]], e[by_extent[1]]
    side = max(np.sqrt(longest * second * _PER_CELL / m), longest * _PER_CELL / m)
    for a in range(3):
        dims[a], dims[3 + a] = 1, by_extent[a]
    frame[3] = 0.0
    if not (np.isfinite(longest) and side > 0.0 and np.isfinite(1.0 / side)):
        return  # one cell: every sample on one point, or an extent beyond floating point
    while True:  # coarser until the grid fits its scratch
        for a in range(3):
            dims[a] = int(min(e[a] / side, float(AXIS_CELLS))) + 1
        if max(dims[0], dims[1], dims[2]) <= AXIS_CELLS and dims[0] * dims[1] * dims[2] <= CELLS:
            frame[3] = 1.0 / side
            return
        side *= 1.25


@kernel()
def _cell_of(v: float, a: int, dims: Ints, frame: Floats) -> int:  # pragma: no cover - compiled
    """Return the cell along axis a of coordinate v (the first or last one outside the grid)."""
    f = (v - frame[a]) * frame[3]
    if f >= dims[a] - 1:
        return dims[a] - 1
    return int(f) if f > 0.0 else 0


@kernel()
def _flat(g0: int, g1: int, g2: int, dims: Ints) -> int:  # pragma: no cover - compiled
    """Return the place in the cells' order of the cell (g0, g1, g2), in the axes' own order."""
    g = (g0, g1, g2)
    p, q, r = dims[3], dims[4], dims[5]
    return (g[p] * dims[q] + g[q]) * dims[r] + g[r]


@kernel()
def _grid(S: Floats, m: int, grid: Grid) -> None:  # pragma: no cover - compiled
    """Sort the samples ``S[:, :m]`` into the cells of ``grid`` (`scratch`)."""
    G, order, where, starts, dims, frame, slabs, _, _, _ = grid
    _cells(S, m, dims, frame)
    for j in range(m):
        for a in range(3):
            where[a, j] = _cell_of(S[a, j], a, dims, frame)
    cells = dims[0] * dims[1] * dims[2]
    starts[: cells + 1] = 0
    for j in range(m):  # a counting sort: within a cell, samples keep the region's order
        starts[_flat(where[0, j], where[1, j], where[2, j], dims) + 1] += 1
    for c in range(cells):
        starts[c + 1] += starts[c]
    for a in range(3):
        slabs[a, : dims[a]] = np.inf
        slabs[3 + a, : dims[a]] = -np.inf
    for j in range(m):
        c = _flat(where[0, j], where[1, j], where[2, j], dims)
        t = starts[c]
        starts[c] += 1  # now the next free column of cell c (its end once it is full)
        order[t] = j
        for a in range(3):
            v, s = S[a, j], where[a, j]
            G[a, t] = v
            slabs[a, s], slabs[3 + a, s] = min(slabs[a, s], v), max(slabs[3 + a, s], v)
    for c in range(cells, 0, -1):  # each cell's end back to its start
        starts[c] = starts[c - 1]
    starts[0] = 0
    for a in range(3):  # from this slab on, and up to this slab
        for s in range(dims[a] - 2, -1, -1):
            slabs[a, s] = min(slabs[a, s], slabs[a, s + 1])
        for s in range(1, dims[a]):
            slabs[3 + a, s] = max(slabs[3 + a, s], slabs[3 + a, s - 1])


@kernel()
def _outside_bound(
    slabs: Floats, dims: Ints, block: Ints, q: tuple[float, float, float]
) -> float:  # pragma: no cover - compiled
    """Return the least squared distance from q of a sample outside the block (inf: none).

    A sample outside lies beyond a side of the block along some axis, so its difference
    there is no smaller than that of the nearest slab coordinate beyond that side, computed
    the same way (rounding is monotone), and its squared distance no smaller than its square.
    """
    bound = np.inf
    for a in range(3):
        if block[3 + a] + 1 < dims[a]:
            g = slabs[a, block[3 + a] + 1] - q[a]
            bound = min(bound, g * g)
        if block[a] > 0:
            g = slabs[3 + a, block[a] - 1] - q[a]
            bound = min(bound, g * g)
    return bound


@kernel()
def _gather(
    G: Floats,
    first: int,
    end: int,
    q: tuple[float, float, float],
    bound: float,
    cd: Floats,
    ct: Ints,
    n: int,
) -> int:  # pragma: no cover - compiled
    """Append the columns ``first:end`` of G within ``bound`` of q (squared); returns the count."""
    x, y, z = q
    for t in range(first, end):
        dx, dy, dz = G[0, t] - x, G[1, t] - y, G[2, t] - z
        d = dx * dx + dy * dy + dz * dz  # summed in the reference's order
        cd[n], ct[n] = d, t  # written always, kept when within: no branch to mispredict
        n += d <= bound
    return n


@kernel()
def _nearest(
    S: Floats, i: int, grid: Grid, guess: float, dist: Floats, near: Ints
) -> float:  # pragma: no cover - compiled
    """``near`` ← the `_NEIGHBOURS` samples nearest sample i, by distance, then by index.

    ``grid`` is `_grid`'s; ``guess`` a squared distance about 16 samples may be within (the
    last sample's 16th, times 1.5: samples in pixel order are near one another; inf for
    none). ``dist`` ← their squared distances. Returns the 16th.
    """
    G, order, _, starts, dims, frame, slabs, cd, ct, block = grid
    q = (S[0, i], S[1, i], S[2, i])
    if not guess < np.inf:  # no guess: about the 16th distance on a grid of `_PER_CELL`
        guess = 1.0 / (frame[3] * frame[3]) if frame[3] > 0.0 else np.inf
    bound = guess  # only samples within it are kept: the 16th found must be within too
    reach = np.sqrt(bound)
    for a in range(3):  # the cells within the guessed radius
        block[a] = _cell_of(q[a] - reach, a, dims, frame)
        block[3 + a] = _cell_of(q[a] + reach, a, dims, frame)
    slow, middle, fast = dims[3], dims[4], dims[5]
    while True:
        n = 0
        for g0 in range(block[slow], block[3 + slow] + 1):
            for g1 in range(block[middle], block[3 + middle] + 1):
                row = (g0 * dims[middle] + g1) * dims[fast]  # a run of cells along `fast`
                first, end = starts[row + block[fast]], starts[row + block[3 + fast] + 1]
                n = _gather(G, first, end, q, bound, cd, ct, n)
        whole = True
        for a in range(3):
            whole &= block[a] == 0 and block[3 + a] == dims[a] - 1
        if n >= _NEIGHBOURS:
            kth = _select(cd, ct, order, n, bound, dist, near)
            if whole or kth < _outside_bound(slabs, dims, block, q):
                return kth
            grow = 1  # not proven: one more cell each way
        elif whole:
            bound = np.inf  # fewer than 16 within the bound: keep every sample
            continue
        else:
            bound *= 4.0
            grow = int(np.ceil(np.sqrt(bound) * frame[3])) if np.isfinite(bound) else AXIS_CELLS
        for a in range(3):
            block[a], block[3 + a] = max(block[a] - grow, 0), min(block[3 + a] + grow, dims[a] - 1)


@kernel()
def _within(d: Floats, t: Ints, n: int, guess: float) -> int:  # pragma: no cover - compiled
    """Keep, first in place, the candidates within a bound that keeps 16 or more; their count.

    The bound is found by counting, from ``guess``: one that keeps at least 16 and not many
    more, else any that keeps at least 16 (inf keeps all).
    """
    bound, enough = guess, np.inf  # enough: a bound known to keep enough candidates
    if not bound < np.inf:  # no guess: the mean distance, shrunk to keep about 1.5 × 16
        bound = 0.0
        for c in range(n):
            bound += d[c]
        bound = bound / n * 1.5 * _NEIGHBOURS / n
    for _ in range(8):  # a few tries; any bound that keeps enough will do
        count = 0
        for c in range(n):
            count += d[c] <= bound
        if count >= _NEIGHBOURS:
            enough = bound
            if count <= 2 * _NEIGHBOURS:
                break
            # on a surface the count grows about as the squared radius: aim at 1.5 times 16
            bound = bound * 1.5 * _NEIGHBOURS / count
        elif 4.0 * bound >= enough or bound == 0.0:
            break
        else:
            bound *= 4.0
    kept = 0
    for c in range(n):  # the candidates within, in place: written always, kept when within
        t[kept] = t[c]
        d[kept] = d[c]
        kept += d[c] <= enough
    return kept


@kernel()
def _select(
    d: Floats, t: Ints, order: Ints, n: int, guess: float, dist: Floats, near: Ints
) -> float:  # pragma: no cover - compiled
    """``near`` ← the first `_NEIGHBOURS` of the n candidates by (distance ``d``, sample).

    Candidate c is the sample ``order[t[c]]``.

    Past 32 candidates, only those within a bound that keeps 16 or more (`_within`, from
    ``guess``) are sorted: the 16 first of those are the 16 first of all. Returns the 16th
    distance.
    """
    kept = n if n <= 2 * _NEIGHBOURS else _within(d, t, n, guess)
    filled, last = 0, _NEIGHBOURS - 1
    for c in range(kept):
        dc, jc = d[c], order[t[c]]
        if filled < _NEIGHBOURS:
            pos = filled
            filled += 1
        elif dc < dist[last] or (dc == dist[last] and jc < near[last]):
            pos = last
        else:
            continue
        while pos > 0 and (dist[pos - 1] > dc or (dist[pos - 1] == dc and near[pos - 1] > jc)):
            dist[pos], near[pos] = dist[pos - 1], near[pos - 1]
            pos -= 1
        dist[pos], near[pos] = dc, jc
    return float(dist[last])
