"""The outline measurements of `rgbd_rbf.features.outline` in one compiled pass over a frame.

:func:`outline_counts` counts, per region, what `rgbd_rbf.features.outline.attached_share`
and `rgbd_rbf.features.outline.border_cut` compute with numpy (they are its reference; the
tests check that the shares agree): the outline pairs and the attached ones, the bounding box,
and the lines of each border band the region occupies.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["frame_bounds_z", "outline_counts"]


@kernel("const i4[:, ::1], const f4[:, :, ::1], i8, f8, i8, i8, i8, i8, i8")
def outline_counts(  # pragma: no cover - compiled
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    n: int,
    gap: float,
    top: int,
    bottom: int,
    left: int,
    right: int,
    band: int,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
    """Return ``(total, attached, box, cut)``, indexed by label ``0..n`` (labels above n ignored).

    ``total`` / ``attached`` (n + 1,): outline pairs of each region, and those whose other
    side is a region within ``gap`` in depth (camera z, ``xyz[..., 2]``). ``box`` (n + 1, 4):
    min row, max row, min column, max column. ``cut`` (n + 1, 2): the longest stretch, in
    lines, on the top or bottom band (columns) and on the left or right band (rows); the bands
    are ``band`` pixels inside the bounds ``top``, ``bottom``, ``left``, ``right``.
    """
    h, w = labels.shape
    total = np.zeros(n + 1, np.int64)
    attached = np.zeros(n + 1, np.int64)
    box = np.empty((n + 1, 4), np.int64)
    box[:, 0], box[:, 1], box[:, 2], box[:, 3] = h, -1, w, -1
    below_empty = h == 0 or _empty_row(labels, 0)
    # flat unsigned reads (numba corrects every signed index for negative values)
    lf, zf = labels.ravel(), xyz.ravel()
    one, step = np.uint64(1), np.uint64(w)
    for y in range(h):
        # a row without labels whose next row has none either adds no pair and no box
        here_empty = below_empty
        below_empty = y + 1 >= h or _empty_row(labels, y + 1)
        if here_empty and below_empty:
            continue
        prev = -1  # the label on the left; a run of one label starts where it changes
        u = np.uint64(y * w)  # the flat index of (y, x)
        x = 0
        while x < w:
            a = lf[u]
            if a != prev:
                if 0 < a <= n:  # rows come in order: the first one seen is the top one
                    if box[a, 1] < 0:
                        box[a, 0] = y
                    box[a, 1] = y
                    box[a, 2] = min(box[a, 2], x)
                if 0 < prev <= n:
                    box[prev, 3] = max(box[prev, 3], x - 1)
                if x > 0:
                    _count(zf, prev, a, u - one, u, n, gap, total, attached)
            if y + 1 < h and lf[u + step] != a:
                _count(zf, a, lf[u + step], u, u + step, n, gap, total, attached)
            prev = a
            u += one
            x += 1
            if y + 1 < h:
                u, x = _same_run(lf, a, u, x, w, step)
        if 0 < prev <= n:
            box[prev, 3] = max(box[prev, 3], w - 1)
    cut = np.zeros((n + 1, 2), np.int64)
    lo_top, hi_top = top, min(top + band, h - 1)
    lo_bottom, hi_bottom = max(bottom - band, 0), bottom
    lo_left, hi_left = left, min(left + band, w - 1)
    lo_right, hi_right = max(right - band, 0), right
    _band_rows(labels, lo_top, hi_top, n, cut)
    _band_rows(labels, lo_bottom, hi_bottom, n, cut)
    _band_columns(labels, lo_left, hi_left, n, cut)
    _band_columns(labels, lo_right, hi_right, n, cut)
    return total, attached, box, cut


@kernel()
def _same_run(  # pragma: no cover - compiled
    lf: NDArray[np.int32], a: int, u: np.uint64, x: int, w: int, step: np.uint64
) -> tuple[np.uint64, int]:
    """Skip the pixels from flat ``u`` (column ``x``) labelled ``a`` over ``a`` below: 8 at a time.

    Such a pixel neither starts a run nor makes a pair, so the pass has nothing to do there
    (most of a frame); return where it resumes, ``(u, x)``, at most 7 pixels early.
    """
    one = np.uint64(1)
    while x + 8 <= w:
        d = 0
        for k in range(8):
            d |= (lf[u + np.uint64(k)] ^ a) | (lf[u + step + np.uint64(k)] ^ a)
        if d != 0:
            return u, x
        u += np.uint64(8) * one
        x += 8
    return u, x


@kernel()
def _empty_row(labels: NDArray[np.int32], y: int) -> bool:  # pragma: no cover - compiled
    """Whether row ``y`` holds label 0 only.

    An OR of the whole row, without an early exit: the integer reduction vectorizes (exact
    in any order), which the test per pixel did not; a frame's rows are mostly empty, and
    this scan was most of the pass on frames of few regions.
    """
    row = labels[y]
    acc = np.int32(0)
    for x in range(row.shape[0]):
        acc |= row[x]
    return bool(acc == 0)


@kernel()
def _count(  # pragma: no cover - compiled
    zf: NDArray[np.float32],
    a: int,
    b: int,
    p: int,
    q: int,
    n: int,
    gap: float,
    total: NDArray[np.int64],
    attached: NDArray[np.int64],
) -> None:
    """Count a 4-neighbour pair of different labels ``a``, ``b`` for both its sides.

    ``zf`` (3·H·W,) the flat points; ``p``, ``q`` the pair's flat pixels (unsigned).
    """
    if a < 0 or a > n or b < 0 or b > n:
        return
    total[a] += 1
    total[b] += 1
    three, two = np.uint64(3), np.uint64(2)
    if a > 0 and b > 0 and abs(zf[three * p + two] - zf[three * q + two]) < gap:  # NaN: no
        attached[a] += 1
        attached[b] += 1


@kernel()
def _band_rows(  # pragma: no cover - compiled
    labels: NDArray[np.int32], lo: int, hi: int, n: int, cut: NDArray[np.int64]
) -> None:
    """Count the columns each region occupies in a top or bottom band (rows ``lo..hi``)."""
    seen = np.full(n + 1, -1, np.int64)
    count = np.zeros(n + 1, np.int64)
    for x in range(labels.shape[1]):
        for y in range(lo, hi + 1):
            a = labels[y, x]
            if 0 < a <= n and seen[a] != x:
                seen[a] = x
                count[a] += 1
    for a in range(n + 1):
        cut[a, 0] = max(cut[a, 0], count[a])


@kernel()
def _band_columns(  # pragma: no cover - compiled
    labels: NDArray[np.int32], lo: int, hi: int, n: int, cut: NDArray[np.int64]
) -> None:
    """Count the rows each region occupies in a left or right band (columns ``lo..hi``)."""
    seen = np.full(n + 1, -1, np.int64)
    count = np.zeros(n + 1, np.int64)
    for y in range(labels.shape[0]):
        for x in range(lo, hi + 1):
            a = labels[y, x]
            if 0 < a <= n and seen[a] != y:
                seen[a] = y
                count[a] += 1
    for a in range(n + 1):
        cut[a, 1] = max(cut[a, 1], count[a])


@kernel("const f4[:, :], i8")
def frame_bounds_z(z: NDArray[np.float32], margin: int) -> tuple[int, int, int, int]:
    """`rgbd_rbf.features.outline.frame_bounds` of a float32 (H, W) depth, in one kernel.

    ``(top, bottom, left, right)``: on each side the first line from that edge holding a
    finite value when it lies at most ``margin`` lines inside, else the edge. Reads only
    the lines up to the first reading of each side.
    """
    h, w = z.shape
    top, bottom, left, right = 0, h - 1, 0, w - 1
    for k in range(min(margin + 1, h)):
        if _row_reads(z, k):
            top = k
            break
    for k in range(min(margin + 1, h)):
        if _row_reads(z, h - 1 - k):
            bottom = h - 1 - k
            break
    for k in range(min(margin + 1, w)):
        if _column_reads(z, k):
            left = k
            break
    for k in range(min(margin + 1, w)):
        if _column_reads(z, w - 1 - k):
            right = w - 1 - k
            break
    return top, bottom, left, right


@kernel()
def _row_reads(z: NDArray[np.float32], y: int) -> bool:  # pragma: no cover - compiled
    """Whether row ``y`` holds a finite value."""
    for x in range(z.shape[1]):  # noqa: SIM110 (a generator does not compile in numba)
        if np.isfinite(z[y, x]):
            return True
    return False


@kernel()
def _column_reads(z: NDArray[np.float32], x: int) -> bool:  # pragma: no cover - compiled
    """Whether column ``x`` holds a finite value."""
    for y in range(z.shape[0]):  # noqa: SIM110 (a generator does not compile in numba)
        if np.isfinite(z[y, x]):
            return True
    return False
