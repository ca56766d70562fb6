"""Compiled kernels of the part join (private; see `_parts`).

`part_stats` gives each region's pixel count and its lowest and highest point above the
support in one raster pass; `part_contacts` counts, for the candidate parts only, the pixel
pairs within a few pixels on the grid and within a gap in 3-D that link them to every other
region. Their numpy references are `_parts.part_stats_reference` and
`_parts.part_contacts_reference` (tested equal). No ``fastmath``.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["part_contacts", "part_stats"]


@kernel("i4[::1], f4[:, ::1], f4[::1], i8[::1], f4[::1], f4[::1]")
def part_stats(
    labels: np.ndarray,
    xyz: np.ndarray,
    plane: np.ndarray,
    count: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``count``, ``low``, ``high`` (R + 1,) ← each region's pixels and height range.

    ``labels`` (N,) int32 regions 1..R, 0 = none; ``xyz`` (N, 3) float32 metres; ``plane``
    (4,) float32 unit normal facing the camera and offset: a point's height is
    ``(n0 x + n1 y + n2 z) + offset``, float32 in that order. Pixels without a point count
    but have no height; a region without any height keeps +inf / −inf.
    """
    count[:] = 0
    low[:] = np.inf
    high[:] = -np.inf
    for i in range(labels.size):
        a = labels[i]
        if a == 0:
            continue
        count[a] += 1
        h = (plane[0] * xyz[i, 0] + plane[1] * xyz[i, 1] + plane[2] * xyz[i, 2]) + plane[3]
        if h < low[a]:  # False for NaN: only points count
            low[a] = h
        if h > high[a]:
            high[a] = h


@kernel("i4[::1], f4[:, ::1], i8, i8, f4, i4[::1], i8, i4[:, ::1]")
def part_contacts(
    labels: np.ndarray,
    xyz: np.ndarray,
    width: int,
    reach: int,
    gap2: np.float32,
    row: np.ndarray,
    enough: int,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """``out[row[a], b]`` ← the contacts of each candidate region a with region b.

    A contact is a pixel p of a and a pixel q of another region b (not 0) at most ``reach``
    rows and columns apart whose points lie closer than ``sqrt(gap2)``, metres (squared
    distance ``dx² + dy² + dz²`` in float32, in that order). ``row`` (R + 1,) int32: the
    candidate's row of ``out``, −1 for every other region; ``out`` (n_candidates, R + 1)
    int32 is zeroed first.

    A candidate whose contacts with two regions have reached ``enough`` is searched no
    further: it touches more than one region, which is all the join asks of it, so its row
    holds those counts so far (every other row is complete).

    Along each run of a candidate's pixels in a row, the other regions' pixels in each
    column of the window's rows are counted once, and the window's count slides along the
    run: only windows holding some are searched, and in them only the columns holding
    some (most of a region's pixels lie farther than ``reach`` from any other region).
    Written out in one loop: calls per pixel cost more than the search.
    """
    out[:] = 0
    touching = np.zeros(out.shape[0], np.int32)  # regions each candidate has enough with
    height = labels.size // width
    column = np.zeros(width + 2 * reach + 1, np.int32)  # other regions' pixels per column
    for r in range(height):
        r0, r1 = max(r - reach, 0), min(r + reach + 1, height)
        c = 0
        while c < width:
            a = labels[r * width + c]
            if a == 0 or row[a] < 0:
                c += 1
                continue
            k, start = row[a], c
            end = c
            while end < width and labels[r * width + end] == a:
                end += 1
            if touching[k] >= 2:  # decided: it touches two regions
                c = end
                continue
            lo, hi = max(start - reach, 0), min(end + reach, width)
            for cc in range(lo, hi):  # column cc at column[cc + reach]
                n = 0
                for rr in range(r0, r1):
                    b = labels[rr * width + cc]
                    n += b != 0 and b != a
                column[cc + reach] = n
            foreign = 0
            for cc in range(start - reach, min(start + reach + 1, width)):
                if cc >= 0:
                    foreign += column[cc + reach]
            for c in range(start, end):
                if foreign > 0:
                    i = r * width + c
                    x, y, z = xyz[i, 0], xyz[i, 1], xyz[i, 2]
                    # counted in a register while the region stays the same: an increment
                    # in memory per contact made the search several times slower
                    last, run = -1, 0
                    for cc in range(max(c - reach, 0), min(c + reach + 1, width)):
                        if column[cc + reach] == 0:  # no other region's pixel there
                            continue
                        for rr in range(r0, r1):
                            j = rr * width + cc
                            b = labels[j]
                            if b == 0 or b == a:
                                continue
                            dx, dy, dz = xyz[j, 0] - x, xyz[j, 1] - y, xyz[j, 2] - z
                            if dx * dx + dy * dy + dz * dz < gap2:  # False for NaN
                                if b == last:
                                    run += 1
                                else:
                                    if last > 0:
                                        before = out[k, last]
                                        out[k, last] = before + run
                                        touching[k] += before < enough <= before + run
                                    last, run = b, 1
                    if last > 0:
                        before = out[k, last]
                        out[k, last] = before + run
                        touching[k] += before < enough <= before + run
                    if touching[k] >= 2:
                        break
                if c + reach + 1 < hi:  # slide: column c + reach + 1 in, c − reach out
                    foreign += column[c + reach + 1 + reach]
                if c - reach >= 0:
                    foreign -= column[c - reach + reach]
            c = end
