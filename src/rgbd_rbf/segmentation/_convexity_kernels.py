"""Compiled kernels of the convexity segmentation (private; see `convexity`).

Every kernel computes in float32 in the same order as `_convexity_reference`, so the two agree
pixel for pixel. No ``fastmath``: it lets LLVM reorder sums and assume no NaN.
Thresholds arrive as float32 scalars: a float64 literal in a float32 expression would promote
it and change the rounding.

The per-pixel passes index their arrays with unsigned (``np.uint64``) flat indices: numba adds
a negative-index correction to every signed index, and on passes that read a dozen
neighbours per pixel those corrections were a third of the work. Every unsigned operand is
unsigned too (numba types an unsigned and a signed integer together as a float).
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf._runtime.kernels import kernel

__all__ = [
    "grow_regions",
    "point_normals",
    "seed_mask",
    "usable_gap_prefix",
    "usable_points",
]


@kernel("f4[:, ::1], b1[::1], b1, b1[::1]")
def usable_points(xyz: np.ndarray, mask: np.ndarray, use_mask: bool, ok: np.ndarray) -> None:
    """``ok`` (N,) ← points with three finite coordinates (and ``mask`` when ``use_mask``)."""
    for i in range(ok.size):
        ok[i] = (
            np.isfinite(xyz[i, 0])
            and np.isfinite(xyz[i, 1])
            and np.isfinite(xyz[i, 2])
            and (not use_mask or mask[i])
        )


@kernel()
def _near(xyz: np.ndarray, i: int, j: int, lim2: np.float32) -> bool:
    """Squared float32 distance of flat points i and j below ``lim2``."""
    dx = xyz[i, 0] - xyz[j, 0]
    dy = xyz[i, 1] - xyz[j, 1]
    dz = xyz[i, 2] - xyz[j, 2]
    near: bool = dx * dx + dy * dy + dz * dz < lim2
    return near


@kernel("f4[:, ::1], b1[::1], f4, i4[:, ::1], i4[:, ::1]")
def gap_prefix(
    xyz: np.ndarray, ok: np.ndarray, gap2: np.float32, rows: np.ndarray, cols: np.ndarray
) -> None:
    """Count broken grid links, so that any straight stretch can be tested in O(1).

    A link between two 4-neighbours is broken when either is unusable or they are not closer
    than ``sqrt(gap2)``. ``rows[r, c]`` (H, W) int32 ← broken links between columns j and j + 1
    of row r for j < c; ``cols[r, c]`` the same down column c for rows above r. The stretch
    from (r, c0) to (r, c1) is unbroken when ``rows[r, c1] == rows[r, c0]``. One raster pass
    writes both (the row above is still in cache when a pixel's upper link is read; the
    body is written out because a function called per pixel made the pass 10× slower).
    """
    height, width = rows.shape
    for r in range(height):
        for c in range(width):
            i = r * width + c
            if c == 0:
                rows[r, 0] = 0
            else:
                link = ok[i - 1] and ok[i] and _near(xyz, i - 1, i, gap2)
                rows[r, c] = rows[r, c - 1] + (0 if link else 1)
            if r == 0:
                cols[0, c] = 0
            else:
                link = ok[i - width] and ok[i] and _near(xyz, i - width, i, gap2)
                cols[r, c] = cols[r - 1, c] + (0 if link else 1)


@kernel("f4[:, ::1], b1[::1], b1, f4, b1[::1], i4[:, ::1], i4[:, ::1]")
def usable_gap_prefix(
    xyz: np.ndarray,
    mask: np.ndarray,
    use_mask: bool,
    gap2: np.float32,
    ok: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
) -> None:
    """`usable_points` then `gap_prefix` in one raster pass (same results).

    ``ok[i]`` is set when the pass reaches pixel i, before its left and upper links (which
    look only backwards) are counted. The mask is read first and a pixel's own ``ok`` before
    its neighbour's: most pixels of a frame are masked out (the supports), and then neither
    the coordinates nor the neighbours need reading (25 % faster on the PCL scene).
    """
    height, width = rows.shape
    rf, cf = rows.ravel(), cols.ravel()
    one, w = np.uint64(1), np.uint64(width)
    for r in range(height):
        for c in range(width):
            i = np.uint64(r * width + c)
            good = (
                (not use_mask or mask[i])
                and np.isfinite(xyz[i, 0])
                and np.isfinite(xyz[i, 1])
                and np.isfinite(xyz[i, 2])
            )
            ok[i] = good
            if c == 0:
                rf[i] = 0
            else:
                link = good and ok[i - one] and _near(xyz, i - one, i, gap2)
                rf[i] = rf[i - one] + (0 if link else 1)
            if r == 0:
                cf[i] = 0
            else:
                link = good and ok[i - w] and _near(xyz, i - w, i, gap2)
                cf[i] = cf[i - w] + (0 if link else 1)


@kernel()
def _normal_of(xyz: np.ndarray, i: int, across: int, down: int, out: np.ndarray, k: int) -> bool:
    """Write the unit normal at flat pixel i to ``out[k]``; False (nothing written) if degenerate.

    From the points ``across`` flat steps left and right and ``down`` flat steps above and
    below (``step`` and ``step * width``). Integer arguments are all signed or all unsigned
    (see the module's note).
    """
    left, right = i - across, i + across
    up, below = i - down, i + down
    ux = xyz[right, 0] - xyz[left, 0]
    uy = xyz[right, 1] - xyz[left, 1]
    uz = xyz[right, 2] - xyz[left, 2]
    vx = xyz[below, 0] - xyz[up, 0]
    vy = xyz[below, 1] - xyz[up, 1]
    vz = xyz[below, 2] - xyz[up, 2]
    # v × u: the camera looks along +z with rows going down, so this faces the camera
    nx = vy * uz - vz * uy
    ny = vz * ux - vx * uz
    nz = vx * uy - vy * ux
    norm = np.float32(np.sqrt(nx * nx + ny * ny + nz * nz))
    if not norm > 0:
        return False
    out[k, 0] = nx / norm
    out[k, 1] = ny / norm
    out[k, 2] = nz / norm
    return True


@kernel("f4[:, ::1], i4[:, ::1], i4[:, ::1], i8, f4[:, ::1], b1[:, ::1]")
def point_normals(
    xyz: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    step: int,
    normals: np.ndarray,
    has_normal: np.ndarray,
) -> int:
    """Fill ``has_normal`` (H, W) bool and ``normals`` (N, 3) float32; return the count.

    ``xyz`` (N, 3) float32 flat points; ``rows``/``cols`` from `gap_prefix`. A pixel has a
    normal when the stretches ``step`` pixels left to right and up to down are unbroken.
    Only the rows of ``normals`` where ``has_normal`` is set are written (every reader
    looks at those only), so it may come uninitialised.
    """
    height, width = has_normal.shape
    hn, rf, cf = has_normal.ravel(), rows.ravel(), cols.ravel()
    hn[:] = False
    across, down = np.uint64(step), np.uint64(step * width)
    n = 0
    for r in range(step, height - step):
        for c in range(step, width - step):
            i = np.uint64(r * width + c)
            if rf[i + across] != rf[i - across] or cf[i + down] != cf[i - down]:
                continue
            if _normal_of(xyz, i, across, down, normals, i):
                hn[i] = True
                n += 1
    return n


@kernel()
def _concave(xyz: np.ndarray, normals: np.ndarray, a: int, b: int, cos_max: np.float32) -> bool:
    """Whether the patches at flat a and b meet in a concave crease sharper than the limit."""
    na0, na1, na2 = normals[a, 0], normals[a, 1], normals[a, 2]
    nb0, nb1, nb2 = normals[b, 0], normals[b, 1], normals[b, 2]
    cos = na0 * nb0 + na1 * nb1 + na2 * nb2
    if not cos < cos_max:
        return False
    # LCCP's convexity test (Stein et al. 2014, eq. 3): (n_a − n_b) · (x_a − x_b) > 0 is convex
    conv = (
        (na0 - nb0) * (xyz[a, 0] - xyz[b, 0])
        + (na1 - nb1) * (xyz[a, 1] - xyz[b, 1])
        + (na2 - nb2) * (xyz[a, 2] - xyz[b, 2])
    )
    concave: bool = conv < np.float32(0)
    return concave


@kernel("f4[:, ::1], f4[:, ::1], b1[:, ::1], i4[:, ::1], i4[:, ::1], i8, f4, b1[:, ::1], i8[::1]")
def seed_mask(
    xyz: np.ndarray,
    normals: np.ndarray,
    has_normal: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    reach: int,
    cos_max: np.float32,
    seeds: np.ndarray,
    creases: np.ndarray,
) -> int:
    """Mark (H, W) ``seeds``: pixels with a normal and on no crease; list the crease pixels.

    ``creases`` (≥ H·W,) int64 ← the flat pixels with a normal that are no seed, in raster
    order (what widening the creases reads: no pass over the frame to find them again);
    returns how many.

    A pixel is on a crease when the patches ``reach`` pixels away on either side across its
    row, or its column, meet concavely, where that stretch lies on the grid and is unbroken
    (no depth gap: across a gap the two patches are on different objects anyway, and their
    bend means nothing). The test runs only at pixels with a normal (such a pixel is
    usable): elsewhere its answer could not change the seeds.
    """
    height, width = seeds.shape
    hn, sf, rf, cf = has_normal.ravel(), seeds.ravel(), rows.ravel(), cols.ravel()
    sf[:] = False
    across, down = np.uint64(reach), np.uint64(reach * width)
    n = 0
    for r in range(height):
        for c in range(width):
            i = np.uint64(r * width + c)
            if not hn[i]:
                continue
            if reach <= c < width - reach and rf[i + across] == rf[i - across]:
                a, b = i - across, i + across
                if hn[a] and hn[b] and _concave(xyz, normals, a, b, cos_max):
                    creases[n] = i
                    n += 1
                    continue
            if reach <= r < height - reach and cf[i + down] == cf[i - down]:
                a, b = i - down, i + down
                if hn[a] and hn[b] and _concave(xyz, normals, a, b, cos_max):
                    creases[n] = i
                    n += 1
                    continue
            sf[i] = True
    return n


@kernel()
def _ring(
    labels: np.ndarray,
    xyz: np.ndarray,
    cand: np.ndarray,
    m: int,
    width: int,
    height: int,
    lim2: np.float32,
    taken: np.ndarray,
    todo: np.ndarray,
) -> int:
    """Label ``cand[:m]`` from the current labels (read all, then write); return the count.

    A candidate takes the label of its first labelled neighbour within ``sqrt(lim2)``, in the
    order left, up, right, down. The pixels labelled are written first in ``todo``. The
    neighbour tests are written out (a function called per candidate made the rings 2× slower).
    """
    w32, one, w = np.uint32(width), np.uint64(1), np.uint64(width)
    size = np.uint64(height * width)
    for k in range(m):
        i = np.uint64(cand[k])  # unsigned (a neighbour off the grid is never read)
        c = np.int64(np.uint32(i) % w32)  # see `_next_ring`
        x, y, z = xyz[i, 0], xyz[i, 1], xyz[i, 2]
        lab = 0
        for d in range(4):
            if d == 0:
                j, inside = i - one, c > 0
            elif d == 1:
                j, inside = i - w, i >= w
            elif d == 2:
                j, inside = i + one, c + 1 < width
            else:
                j, inside = i + w, i + w < size
            if inside and labels[j] != 0:
                dx = x - xyz[j, 0]
                dy = y - xyz[j, 1]
                dz = z - xyz[j, 2]
                if dx * dx + dy * dy + dz * dz < lim2:
                    lab = labels[j]
                    break
        taken[k] = lab
    got = 0
    for k in range(m):
        if taken[k] != 0:
            labels[cand[k]] = taken[k]
            todo[got] = cand[k]
            got += 1
    return got


@kernel()
def _next_ring(
    labels: np.ndarray,
    ok: np.ndarray,
    grown: np.ndarray,
    n_grown: int,
    width: int,
    height: int,
    cand: np.ndarray,
) -> int:
    """Collect the unlabelled usable neighbours of the pixels just grown, each once.

    They are the only pixels whose answer can change in the next ring. A pixel collected is
    marked with label −1 while collecting (so it is taken once), then set back to 0: no
    frame-sized scratch is needed.
    """
    m = 0
    w32, one, w = np.uint32(width), np.uint64(1), np.uint64(width)
    size = np.uint64(height * width)
    for k in range(n_grown):
        i = np.uint64(grown[k])  # unsigned (a neighbour off the grid is never read)
        # the column by 32-bit unsigned division (a frame has under 2³² pixels) and the row
        # tests by comparisons: the int64 floor division per pixel cost a fifth of the rings
        c = np.int64(np.uint32(i) % w32)
        for d in range(4):
            if d == 0:
                j, inside = i - one, c > 0
            elif d == 1:
                j, inside = i - w, i >= w
            elif d == 2:
                j, inside = i + one, c + 1 < width
            else:
                j, inside = i + w, i + w < size
            if inside and labels[j] == 0 and ok[j]:
                labels[j] = -1
                cand[m] = j
                m += 1
    for k in range(m):
        labels[cand[k]] = 0
    return m


@kernel("i4[::1], f4[:, ::1], b1[::1], i8, f4, i8, i4[::1], i8[::1], i8[::1], i4[::1]")
def grow_regions(
    labels: np.ndarray,
    xyz: np.ndarray,
    ok: np.ndarray,
    width: int,
    lim2: np.float32,
    iterations: int,
    unlabelled: np.ndarray,
    cand: np.ndarray,
    todo: np.ndarray,
    taken: np.ndarray,
) -> tuple[int, int]:
    """Grow labelled regions into unlabelled usable pixels, one ring per iteration.

    Synchronous (each ring reads the previous one): an unlabelled pixel takes the label of
    its first labelled neighbour within ``sqrt(lim2)``, in the order left, up, right, down.
    ``labels`` flat int32 of H·W, in place. The first ring looks at every unlabelled usable
    pixel with a labelled neighbour, each later one only at the neighbours of the pixels the
    ring before labelled (no other pixel's answer can change), so the rings cost the pixels
    they grow, not the frame.
    ``unlabelled`` (≥ H·W,) int32 ← the pixels that were unlabelled and usable before
    growing, in raster order (the only ones that may still be unlabelled after it:
    `label_leftovers_listed` reads them). ``cand``, ``todo`` (≥ H·W,) int64 and ``taken``
    (≥ H·W,) int32 are the rings' scratch (a stream keeps them: nothing is allocated here).
    Returns ``(rings that changed something, how many were listed)``.
    """
    size = labels.size
    height = size // width
    listed = m = 0
    one, w = np.uint64(1), np.uint64(width)
    for r in range(height):
        for c in range(width):
            i = np.uint64(r * width + c)
            if labels[i] == 0 and ok[i]:
                unlabelled[listed] = i
                listed += 1
                # the first ring's candidates: a pixel without a labelled neighbour would
                # take nothing (10 % of the growing on the desk, where most are such)
                if (
                    (c > 0 and labels[i - one] != 0)
                    or (r > 0 and labels[i - w] != 0)
                    or (c + 1 < width and labels[i + one] != 0)
                    or (r + 1 < height and labels[i + w] != 0)
                ):
                    cand[m] = i
                    m += 1
    # every candidate of every ring is one of the listed pixels, each at most once per ring
    for it in range(iterations):
        got = _ring(labels, xyz, cand, m, width, height, lim2, taken, todo)
        if got == 0:
            return it, listed
        m = _next_ring(labels, ok, todo, got, width, height, cand)
    return iterations, listed
