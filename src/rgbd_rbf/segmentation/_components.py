"""Depth-gap connected components on the organized grid — the compiled kernels (paper §III).

Private: `segment_points`, `region_order` and `FrameBuffers` are the public, checked side
(as scikit-image keeps ``measure.label`` public and its kernels in ``_ccomp``).

Two-pass raster scan with provisional labels and a union-find (the classic Rosenfeld–Pfaltz
scheme, as in PCL's ``OrganizedConnectedComponentSegmentation``): the first pass gives each
pixel the label of a connected left or upper neighbour, uniting two labels only where they
differ; the second pass resolves every label to its root. Roots are always the smallest
provisional label of a region, so the final labels come out in raster order of each region's
first pixel.

The neighbour test is PCL's ``EuclideanClusterComparator``: float32 arithmetic,
``sqrtf(dx² + dy² + dz²) < max_gap`` (strict, not squared), false when either point is
invalid. No ``fastmath``: it lets LLVM assume no NaN and breaks the validity tests.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

Flat32: TypeAlias = NDArray[np.float32]  # organized points, (H, W, 3) or flattened (3·H·W,)
Labels: TypeAlias = NDArray[np.int32]  # label image (H, W) or flattened, or label tables
Index: TypeAlias = NDArray[np.int64]  # pixel indices, counts, region starts

__all__ = [
    "label_components",
    "label_components_ordered",
    "region_order",
    "region_order_into",
]


@kernel()
def _find(parent: Labels, x: int) -> int:
    while parent[x] != x:  # path halving
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


@kernel()
def _unite(parent: Labels, a: int, b: int) -> int:
    ra = _find(parent, a)
    rb = _find(parent, b)
    if ra == rb:
        return ra
    if ra < rb:  # the smaller label stays root: keeps raster order
        parent[rb] = ra
        return ra
    parent[ra] = rb
    return rb


@kernel()
def _close(
    x: float, y: float, z: float, xyz: Flat32, j: int, gap: np.float32, depth_only: bool
) -> bool:
    """PCL's comparator between the centre point (x, y, z) and flat point ``j``."""
    # unsigned offsets whatever ``j``'s type: numba corrects every signed index for
    # negative values, a sizeable part of a pass that reads neighbours per pixel
    k = np.uint64(j) * np.uint64(3)
    dz = z - xyz[k + np.uint64(2)]
    if depth_only:
        near: bool = abs(dz) < gap
        return near
    dx = x - xyz[k]
    dy = y - xyz[k + np.uint64(1)]
    close: bool = np.sqrt(dx * dx + dy * dy + dz * dz) < gap
    return close


@kernel()
def _join(
    lf: Labels,
    parent: Labels,
    lab: int,
    j: int,
    x: float,
    y: float,
    z: float,
    xyz: Flat32,
    gap: np.float32,
    depth_only: bool,
) -> int:
    """Join earlier pixel ``j`` when close: take its label, or unite; return the label."""
    other: int = lf[j]
    if other == 0 or other == lab or not _close(x, y, z, xyz, j, gap, depth_only):
        return lab
    if lab == 0:
        return other
    return _unite(parent, lab, other)


@kernel()
def _first_pass(
    xyz3: Flat32,
    mask: NDArray[np.bool_],
    use_mask: bool,
    gap: np.float32,
    depth_only: bool,
    eight: bool,
    labels: Labels,
    parent: Labels,
) -> int:
    """Provisional labels in raster order; returns how many were issued.

    An earlier pixel is valid exactly when it holds a label (≥ 1), so no validity image is
    needed; a neighbour with the pixel's current label needs neither distance nor union.
    The 4-neighbour body is written out: moving it into a function called per pixel made this
    loop 5-7× slower under numba.
    """
    height, width = labels.shape
    xyz, lf, mf = xyz3.ravel(), labels.ravel(), mask.ravel()
    n = 0
    one, two, three, w = np.uint64(1), np.uint64(2), np.uint64(3), np.uint64(width)
    for r in range(height):
        for c in range(width):
            i = r * width + c
            u = np.uint64(i)  # unsigned reads: see `_close`
            # the mask first: a masked-out pixel's point is never read (the seeds of the
            # convexity regions are a small part of the frame)
            if use_mask and not mf[u]:
                lf[u] = 0
                continue
            k = three * u
            x, y, z = xyz[k], xyz[k + one], xyz[k + two]
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
                lf[u] = 0
                continue
            lab = 0  # int64: an np.int32 here makes numba 5× slower (type unification)
            if c > 0 and lf[u - one] != 0 and _close(x, y, z, xyz, u - one, gap, depth_only):
                lab = lf[u - one]
            up = lf[u - w] if r > 0 else 0
            if up != 0 and up != lab and _close(x, y, z, xyz, u - w, gap, depth_only):
                lab = up if lab == 0 else _unite(parent, lab, up)
            if eight and r > 0:
                if c > 0:
                    lab = _join(lf, parent, lab, i - width - 1, x, y, z, xyz, gap, depth_only)
                if c + 1 < width:
                    lab = _join(lf, parent, lab, i - width + 1, x, y, z, xyz, gap, depth_only)
            if lab == 0:
                n += 1
                parent[n] = n
                lab = n
            lf[u] = lab
    return n


@kernel()
def _number_roots(parent: Labels, n: int) -> tuple[Labels, int]:
    """Map provisional labels to their root's number, roots numbered 1..R in raster order."""
    final = np.zeros(n + 1, dtype=np.int32)
    n_roots = 0
    for lab in range(1, n + 1):
        if parent[lab] == lab:
            n_roots += 1
            final[lab] = n_roots
        else:  # the root is smaller, so already numbered
            final[lab] = final[_find(parent, lab)]
    return final, n_roots


@kernel()
def _relabel_and_count(flat: Labels, final: Labels, n_roots: int) -> Index:
    """Relabel ``flat`` to root numbers in place; return the pixel count of each (R + 1,)."""
    # Label-0 pixels are skipped, not counted: incrementing one counter for most of the
    # frame serialises on store-to-load forwarding (this pass ran as long as the first one).
    counts = np.zeros(n_roots + 1, dtype=np.int64)
    for i in range(flat.size):
        if flat[i] != 0:
            lab = final[np.uint64(flat[i])]  # unsigned: no negative-index correction
            flat[i] = lab
            counts[np.uint64(lab)] += 1
    return counts


@kernel()
def _size_filter(counts: Index, n_roots: int, min_size: int, max_size: int) -> tuple[Labels, int]:
    """Give the regions within the size limits the numbers 1..R' (others 0): (keep, R')."""
    keep = np.zeros(n_roots + 1, dtype=np.int32)
    kept = 0
    for lab in range(1, n_roots + 1):
        if counts[lab] >= min_size and (max_size < 0 or counts[lab] <= max_size):
            kept += 1
            keep[lab] = kept
    return keep, kept


@kernel()
def _resolve(labels: Labels, parent: Labels, n: int, min_size: int, max_size: int) -> int:
    """Roots → 1..R in raster order, count, drop sizes outside limits, renumber 1..R'."""
    final, n_regions = _number_roots(parent, n)
    flat = labels.ravel()
    if min_size <= 1 and max_size < 0:
        for i in range(flat.size):
            flat[i] = final[flat[i]]
        return n_regions
    counts = _relabel_and_count(flat, final, n_regions)
    keep, kept = _size_filter(counts, n_regions, min_size, max_size)
    for i in range(flat.size):
        if flat[i] != 0:
            flat[i] = keep[flat[i]]
    return kept


@kernel("f4[:, :, ::1], b1[:, ::1], b1, f4, b1, b1, i8, i8, i4[:, ::1], i4[::1]")
def label_components(
    xyz: Flat32,
    mask: NDArray[np.bool_],
    use_mask: bool,
    gap: np.float32,
    depth_only: bool,
    eight: bool,
    min_size: int,
    max_size: int,
    labels: Labels,
    parent: Labels,
) -> int:
    """Label ``labels`` (H, W) int32 in place; return the number of regions R.

    ``xyz`` (H, W, 3) float32 C-contiguous; ``mask`` (H, W) bool pixels allowed when
    ``use_mask``; ``max_size < 0`` for no upper limit; ``parent`` (H·W + 1,) int32 scratch
    (worst case: every pixel its own provisional label), reused across frames by a stream.
    Checked by the caller, `segment_points`.
    """
    n = _first_pass(xyz, mask, use_mask, gap, depth_only, eight, labels, parent)
    n_regions: int = _resolve(labels, parent, n, min_size, max_size)
    return n_regions


@kernel("f4[:, :, ::1], b1[:, ::1], b1, f4, b1, b1, i8, i8, i4[:, ::1], i4[::1], i8[::1]")
def label_components_ordered(
    xyz: Flat32,
    mask: NDArray[np.bool_],
    use_mask: bool,
    gap: np.float32,
    depth_only: bool,
    eight: bool,
    min_size: int,
    max_size: int,
    labels: Labels,
    parent: Labels,
    order: Index,
) -> Index:
    """`label_components`, also sorting the labelled pixels by region; return starts (R + 1,).

    The final relabelling pass scatters each pixel into ``order`` as well (the counting sort
    of `region_order_into` without its two extra passes over the image): region ``k``
    (1-based) is ``order[starts[k - 1] : starts[k]]``, ascending flat indices.
    """
    n = _first_pass(xyz, mask, use_mask, gap, depth_only, eight, labels, parent)
    final, n_roots = _number_roots(parent, n)
    flat = labels.ravel()
    counts = _relabel_and_count(flat, final, n_roots)
    keep, kept = _size_filter(counts, n_roots, min_size, max_size)
    starts = np.zeros(kept + 1, dtype=np.int64)
    for lab in range(1, n_roots + 1):
        if keep[lab]:
            starts[keep[lab]] = counts[lab]
    for k in range(1, kept + 1):
        starts[k] += starts[k - 1]
    fill = starts[:-1].copy()
    for i in range(flat.size):
        lab = flat[i]
        if lab != 0:
            lab = keep[lab]
            flat[i] = lab
            if lab != 0:
                order[fill[lab - 1]] = i
                fill[lab - 1] += 1
    return starts


@kernel("i8[::1], i8", "i4[::1], i8")
def region_order(flat_labels: NDArray[np.integer], n_regions: int) -> tuple[Index, Index]:
    """Sort pixel indices by label in O(N): (order of labelled pixels, starts (R + 1,))."""
    order = np.empty(flat_labels.size, dtype=np.int64)
    starts = region_order_into(flat_labels, n_regions, order)
    return order[: starts[-1]], starts


@kernel("i4[::1], i8, i8[::1]")
def region_order_into(flat_labels: NDArray[np.integer], n_regions: int, order: Index) -> Index:
    """Sort the labelled pixels by label into ``order[:M]``; return starts (R + 1,) int64.

    Region ``k`` (1-based) holds ``order[starts[k - 1] : starts[k]]``, ascending flat indices;
    ``M = starts[R]`` pixels are labelled. ``order`` has at least as many slots as pixels.
    Both passes go by runs of one label along the raster (a counter updated per pixel
    waits on its own last store).
    """
    starts = np.zeros(n_regions + 1, dtype=np.int64)
    prev, run = 0, 0  # the label of the run so far, and its length
    for i in range(flat_labels.size):
        lab = flat_labels[i]
        if lab != prev:
            if prev > 0:
                starts[np.uint64(prev)] += run  # unsigned: no negative-index correction
            prev, run = lab, 0
        run += 1
    if prev > 0:
        starts[np.uint64(prev)] += run
    for k in range(1, n_regions + 1):
        starts[k] += starts[k - 1]
    fill = starts[:-1].copy()
    prev, at = 0, 0  # the run's label and its next slot
    for i in range(flat_labels.size):
        lab = flat_labels[i]
        if lab != prev:
            if prev > 0:
                fill[np.uint64(prev - 1)] = at
            prev = lab
            if lab > 0:
                at = fill[np.uint64(lab - 1)]
        if lab > 0:
            order[np.uint64(at)] = i
            at += 1
    if prev > 0:
        fill[np.uint64(prev - 1)] = at
    return starts
