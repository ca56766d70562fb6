"""Compiled region labelling of the convexity segmentation (private; see `convexity`).

Leftover pixels (what no seed reached) are labelled by breadth-first walks from a raster
scan, so each costs the pixels it reaches; a walk joins neighbours by `_components._close`
(the depth gap of `label_components`, symmetric), so it reaches exactly a union-find's
component and the labels are `label_components`' (tested). `finish_regions` then drops small
regions and renumbers in raster order. No ``fastmath``, as every kernel of the package.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.segmentation._components import _close

__all__ = [
    "finish_joined_regions",
    "finish_regions",
    "label_leftovers",
    "label_leftovers_listed",
    "relabel",
]


@kernel()
def _walk(
    xyz3: np.ndarray,
    open_: np.ndarray,
    labels: np.ndarray,
    width: int,
    gap: np.float32,
    start: int,
    mark: int,
    queue: np.ndarray,
    base: int,
) -> int:
    """Give ``mark`` to the 4-connected component of ``start`` among the open pixels.

    A pixel is open when ``open_[i]`` and ``labels[i] == 0``; neighbours join when `_close`
    (the depth gap of `label_components`, symmetric, so the walk reaches exactly a
    union-find's component). The component's pixels end in ``queue[base:end]``, walk order;
    returns ``end``.
    """
    size, w32 = labels.size, np.uint32(width)
    labels[start] = mark
    queue[base] = start
    head, top = base, base + 1
    while head < top:
        i = queue[head]
        head += 1
        k = np.uint64(3 * i)  # unsigned reads (see `_components._close`)
        x, y, z = xyz3[k], xyz3[k + np.uint64(1)], xyz3[k + np.uint64(2)]
        # the column by 32-bit unsigned division (a frame has under 2³² pixels), the rows by
        # comparisons: no int64 division per walked pixel
        c = np.int64(np.uint32(i) % w32)
        for j, inside in ((i - 1, c > 0), (i - width, i >= width), (i + 1, c + 1 < width),
                          (i + width, i + width < size)):  # fmt: skip
            if inside and labels[j] == 0 and open_[j] and _close(x, y, z, xyz3, j, gap, False):
                labels[j] = mark
                queue[top] = j
                top += 1
    return top


@kernel("f4[::1], b1[::1], i4[::1], i8, f4, i8, i8[::1]")
def label_leftovers(
    xyz3: np.ndarray,
    ok: np.ndarray,
    labels: np.ndarray,
    width: int,
    gap: np.float32,
    n: int,
    queue: np.ndarray,
) -> int:
    """Label the usable pixels still at 0 by their depth-gap components, as ``n + 1, n + 2…``.

    The components and their numbers are `label_components`' on the mask ``ok & (labels ==
    0)`` (4-connected, numbered in raster order of their first pixel): a raster scan starts a
    walk at each such pixel not yet labelled, and the walk labels its component at once.
    ``xyz3`` (3·N,) float32 flat points, ``ok`` (N,) bool, ``labels`` (N,) int32 in place;
    ``queue`` (N,) int64 scratch. Returns how many were added.
    """
    k = 0
    for s in range(labels.size):
        if labels[s] == 0 and ok[s]:
            k += 1
            _walk(xyz3, ok, labels, width, gap, s, n + k, queue, 0)
    return k


@kernel("f4[::1], b1[::1], i4[::1], i8, f4, i8, i8[::1], i4[::1], i8")
def label_leftovers_listed(
    xyz3: np.ndarray,
    ok: np.ndarray,
    labels: np.ndarray,
    width: int,
    gap: np.float32,
    n: int,
    queue: np.ndarray,
    listed: np.ndarray,
    m: int,
) -> int:
    """`label_leftovers` when every usable pixel still at 0 is among ``listed[:m]``.

    ``listed`` (int32 flat pixels, raster order, all usable) is what `grow_regions` lists:
    the walks start from the same pixels in the same order, without a scan of the frame.
    """
    k = 0
    for t in range(m):
        s = listed[t]
        if labels[s] == 0:
            k += 1
            _walk(xyz3, ok, labels, width, gap, s, n + k, queue, 0)
    return k


@kernel("i4[::1], i4[::1], i8")
def finish_joined_regions(labels: np.ndarray, table: np.ndarray, min_size: int) -> int:
    """`relabel` by ``table``, then `finish_regions`, in two passes over the labels.

    ``labels`` flat int32 in place, each a valid index of ``table`` (int32, ``table[0]`` 0,
    values ≥ 0: a join's numbers, `_occlusion.join_table`). The regions are those of
    ``table[labels]``: each is counted, and numbered in raster order of its first pixel, as
    `finish_regions` would after `relabel` (the relabelling pass, and the scan for the
    largest label that sized the counts, are spared). Returns R.
    """
    n = 0
    for k in range(table.size):
        n = max(n, table[k])
    counts = np.zeros(n + 1, dtype=np.int64)
    # counted by runs of one label along the raster: a counter incremented per pixel waits
    # on its own last store (and label 0, most of the frame, is not counted)
    prev, run = 0, 0  # runs of one label before the table (a run maps to one region)
    for i in range(labels.size):
        lab = labels[i]
        if lab != prev:
            if prev != 0:
                counts[table[prev]] += run
            prev, run = lab, 0
        run += 1
    if prev != 0:
        counts[table[prev]] += run
    number = np.zeros(n + 1, dtype=np.int32)
    kept = 0
    prev, value = 0, 0  # the run's label (before the table) and its new number
    for i in range(labels.size):
        lab = labels[i]
        if lab == 0:
            prev = 0
            continue
        if lab != prev:
            joined = table[lab]
            if number[joined] == 0:
                if counts[joined] >= min_size:
                    kept += 1
                    number[joined] = kept
                else:
                    number[joined] = -1
            prev, value = lab, max(number[joined], 0)
        labels[i] = value
    return kept


@kernel("i4[::1], i8, i8")
def finish_regions(labels: np.ndarray, n: int, min_size: int) -> int:
    """Drop regions under ``min_size`` pixels, renumber 1..R in raster order of first pixel.

    ``labels`` flat int32 in place, values in 0..n. Returns R.
    """
    # the joined kernel's passes by the identity table (one more read per run of one label).
    # Not one inner kernel under both: out of line, numba's code for the passes ran 14-19 %
    # slower on real frames, the joined kernel's too
    return finish_joined_regions(labels, np.arange(n + 1, dtype=np.int32), min_size)


@kernel("i4[::1], i4[::1], i4[::1]")
def relabel(labels: np.ndarray, table: np.ndarray, out: np.ndarray) -> int:
    """``out[i] = table[labels[i]]`` (flat int32; every label indexes ``table``).

    The table is read once per run of one label along the raster, not per pixel. Returns
    the largest value written (0 for no pixel): the joined labels' count, without a pass
    of its own.
    """
    prev, value = -1, 0  # no label is -1 (each indexes the table)
    largest = 0
    for i in range(labels.size):
        lab = labels[i]
        if lab != prev:
            prev, value = lab, table[lab]
            largest = max(largest, value)
        out[i] = value
    return largest
