"""A container's inside, seen over its near rim, joined to its outside (private).

Seen from above the side, a mug's or a pot's inner far wall shows over its near rim: the
two meet across a *depth step* (the inside lies a few centimetres behind the rim), not a
touching boundary, so neither the creases, the convex join (`_merge`) nor the bridges
(`_occlusion`) can join them; the inside also splits at its concave bottom. A region A
joins the region B when

1. B is what hides A, from close behind: of all the step links where A lies behind
   another region (depths more than ``max_gap`` apart), at least ``share`` (and
   `MIN_LINKS`) lead to B over a step of at most ``depth`` metres and at most ``width``
   times B's width (its extent in x, metres): an inside lies no deeper behind its rim than
   the container is wide, seen at a slant;
2. A lies within B from side to side: A's columns are inside B's, widened by `SIDE_SLACK`
   of B's columns on either side (the rim's sides rise either side of the opening);
3. the rim is level: A's highest point above the support (the far rim) lies within ``rim``
   metres of the near rim's height (the median height of B's pixels at those links);
4. A shows *over* the rim: at least ``above`` of those links have A's pixel above B's on
   the image (within 45° of the support's normal as the image shows it). A box standing
   beside or half behind another meets it mostly on its side, across the grid's rows; an
   inside meets its near rim from above (0: no such test);
5. the inside is deep: the median step over those links is at least ``min_step`` times B's
   width. The far inner wall lies about a container's diameter behind its near rim; a box
   close behind a wide one lies much less than the front box's width behind it (0: no
   such test);
6. the two bend apart, seen from above: fitted on the support's plane (u across the image,
   v away from the camera) by a parabola v = c u² + …, B's c minus A's, times B's width,
   is at least ``bend``. A cylinder's near outer wall bows towards the camera (c·width
   about +1), the inner far wall away from it (about −1); a box's face, and a box behind
   it, are flat (about 0) (0: no such test).

An object standing close behind a wider one of the same height meets the first three
tests (and, when its box is about as deep as wide, the next two); how often that costs an
object is what the clutter benchmark's rule measures before this join is used. Without a
support plane there are no heights, and nothing joins.

The compiled scan (`_container_kernels.rim_links`) and the numpy reference here
(`rim_links_reference`) give the same links (in another order) and hence the same labels;
the bend's sums (`_container_kernels.plan_moments`, `plan_moments_reference`) are equal
bit for bit (both add up in raster order).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._container_kernels import plan_moments, rim_links
from rgbd_rbf.segmentation._occlusion import _merge

__all__ = [
    "MIN_LINKS",
    "container_pairs",
    "join_containers",
    "plan_axes",
    "plan_moments_reference",
    "rim_links_reference",
]

#: step links from a region to the one hiding it before the pair decides anything
MIN_LINKS = 5
#: share of B's columns by which A may reach past B's sides (a rim's side seen a few pixels
#: narrower than the inside's edge). Fixed, not tuned: set on the desk mug's frames of
#: ``benchmarks/bench_containers.py``, where insides reach up to a tenth past
SIDE_SLACK = 0.2
#: links the compiled scan first makes room for (more, and it runs again with room for all)
LINK_ROOM = 8192

#: the far pixel's offset (columns, rows) from the near one for the links' ``way`` codes −2
#: (above), −1 (left), 1 (right), 2 (below), at index ``way + 2`` (2 unused)
WAYS = np.array([[0, -1], [-1, 0], [0, 0], [1, 0], [0, 1]], np.float64)
#: a link shows A over B when its way lies within this angle of the image's up, degrees
ABOVE_ANGLE = 45.0

#: (far, near, step, rim height, way) per step link, then (R + 1, 5) float32 extents per
#: region: first and last column, least and greatest x, greatest height (metres)
Links = tuple[
    NDArray[np.int32], NDArray[np.int32], NDArray[np.float32], NDArray[np.float32],
    NDArray[np.int32], NDArray[np.float32],
]  # fmt: skip


def join_containers(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    max_gap: float,
    options: tuple[float, float, float, float, float, float, float],
    plane: NDArray[np.float32] | None,
    reference: bool = False,
) -> NDArray[np.int32]:
    """Join each region seen over another's rim to it (see the module docstring).

    Parameters
    ----------
    labels : (H, W) int32
        Regions 1..R in raster order of their first pixel, 0 = none.
    xyz : (H, W, 3) float32, metres
        The frame's points (NaN = none).
    max_gap : float
        Depths further apart than this, metres, make a step.
    options : (depth, width, share, rim, above, min_step, bend)
        The largest step from a rim to the inside it hides, metres (0 joins nothing), and
        as a multiple of the rim's region's width; the share of the steps hiding A that
        must lead to B within both; the rim's tolerance, metres; the share of those steps
        with A above B on the image (0: no test); the least median step as a multiple of
        B's width (0: no test); the least bend between B and A (0: no test).
    plane : (4,) float32 or None
        The support: unit normal facing the camera and offset (height = n · p + offset);
        None joins nothing.
    reference : bool, default False
        Find the links with whole-array numpy instead of the compiled scan.

    Returns
    -------
    labels : (H, W) int32
        The joined regions under their smallest label, raster order kept (``labels`` itself
        when none join).
    """
    pairs = container_pairs(labels, xyz, max_gap, options, plane, reference)
    return _merge(labels, pairs) if pairs else labels


def container_pairs(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    max_gap: float,
    options: tuple[float, float, float, float, float, float, float],
    plane: NDArray[np.float32] | None,
    reference: bool = False,
    count: int | None = None,
) -> list[tuple[int, int]]:
    """Return the (A, B) pairs `join_containers` joins, for a caller merging in place.

    The parameters are `join_containers`'; ``count``: the largest label, when known.
    """
    depth, width, share, rim, above, min_step, bend = options
    if depth <= 0 or plane is None:  # off: no pass over the labels
        return []
    n = int(labels.max(initial=0)) if count is None else count
    if n < 2:
        return []
    find = rim_links_reference if reference else _compiled_links
    links = find(labels, xyz, np.float32(max_gap), plane, n)
    limits = (np.float32(depth), np.float32(width), share, np.float32(rim))
    pairs = _container_pairs(links, n, limits)
    if pairs and (above > 0 or min_step > 0):
        pairs = _over_deep_rims(links, pairs, limits[:2], (above, min_step), plane)
    if pairs and bend > 0:
        pairs = _bent_apart(labels, xyz, pairs, (bend, plane, links[5]), reference)
    return pairs


def _container_pairs(
    links: Links, n: int, options: tuple[np.float32, np.float32, float, np.float32]
) -> list[tuple[int, int]]:
    """Return the (A, B) pairs of the first three tests, from the step links and extents."""
    far, near, step, rim, _, extents = links
    depth, width, share, level = options
    hidden = np.bincount(far, minlength=n + 1)
    wide = extents[:, 3] - extents[:, 2]  # float32, metres (−inf for an absent region)
    within = (step <= depth) & (step <= width * wide[near])
    keys, counts = np.unique(
        far[within].astype(np.int64) * (n + 1) + near[within], return_counts=True
    )
    # per A, the region that hides most of it (ties: the smaller label)
    order = np.lexsort((keys % (n + 1), -counts, keys // (n + 1)))
    keys, counts = keys[order], counts[order]
    first = np.ones(keys.size, bool)
    first[1:] = keys[1:] // (n + 1) != keys[:-1] // (n + 1)
    a, b, top = keys[first] // (n + 1), keys[first] % (n + 1), counts[first]
    good = (top >= MIN_LINKS) & (top >= share * hidden[a])
    a, b = a[good], b[good]
    slack = np.float32(SIDE_SLACK) * (extents[b, 1] - extents[b, 0] + 1)
    inside = (extents[b, 0] - slack <= extents[a, 0]) & (extents[a, 1] <= extents[b, 1] + slack)
    a, b = a[inside], b[inside]
    if a.size == 0:
        return []
    # the near rim's height of each pair: the median over its links (one sort for all)
    links_key = far[within].astype(np.int64) * (n + 1) + near[within]
    heights = group_medians(links_key, rim[within], a * (n + 1) + b)
    level_rim = np.abs(extents[a, 4] - heights) <= level
    return [(int(x), int(y)) for x, y in zip(a[level_rim], b[level_rim], strict=True)]


def group_medians(
    keys: NDArray[np.int64], values: NDArray[np.float32], wanted: NDArray[np.int64]
) -> NDArray[np.float32]:
    """``np.median(values[keys == k])`` for each ``k`` of ``wanted``, in one sort.

    ``keys`` (M,) int64 and ``values`` (M,) float32 pair up. Returns (K,) float32: the
    middle value, or the float32 mean of the two middle ones (as `numpy.median` computes
    it), NaN where the group holds a NaN or is empty (a key that does not occur). Equal to numpy's
    medians as numbers (a middle zero's sign may differ: no comparison sees it).

    Examples
    --------
    >>> keys = np.array([3, 1, 3, 1, 1, 3, 3])
    >>> values = np.array([4, 9, 1, 7, 8, 2, 3], np.float32)
    >>> group_medians(keys, values, np.array([3, 1])).tolist()
    [2.5, 8.0]
    """
    order = np.lexsort((values, keys))  # by key, then value (NaN last, as a sort puts it)
    sorted_keys, sorted_values = keys[order], values[order]
    lo = np.searchsorted(sorted_keys, wanted, side="left")
    hi = np.searchsorted(sorted_keys, wanted, side="right")
    size = hi - lo
    if not sorted_values.size:
        return np.full(wanted.shape, np.nan, np.float32)
    last = sorted_values.size - 1  # an absent key (size 0) reads in range, then is NaN
    upper = sorted_values[np.minimum(lo + size // 2, last)]
    lower = sorted_values[np.minimum(lo + (size - 1) // 2, last)]  # the same when odd
    middle: NDArray[np.float32] = np.where(
        size % 2 == 1, upper, (lower + upper) / np.float32(2)
    ).astype(np.float32, copy=False)
    middle[np.isnan(sorted_values[np.maximum(hi - 1, 0)]) | (size == 0)] = np.nan
    return middle


def _over_deep_rims(
    links: Links,
    pairs: list[tuple[int, int]],
    limits: tuple[np.float32, np.float32],
    options: tuple[float, float],
    plane: NDArray[np.float32],
) -> list[tuple[int, int]]:
    """Keep the pairs where A shows over B's rim and lies deep behind it (tests 4 and 5)."""
    far, near, step, _, way, extents = links
    depth, width = limits
    above, min_step = options
    wide = extents[:, 3] - extents[:, 2]
    up = np.array([plane[0], plane[1]], np.float64)  # the support's normal on the image
    least = np.cos(np.radians(ABOVE_ANGLE)) * np.hypot(*up)
    # the links of the pairs, within the first test's limits, picked in one pass
    size = extents.shape[0]
    key = far.astype(np.int64) * size + near
    wanted = np.array([a * size + b for a, b in pairs], np.int64)
    picked = np.isin(key, wanted) & (step <= depth) & (step <= width * wide[near])
    key, step = key[picked], step[picked]
    shows = WAYS[way[picked].astype(np.intp) + 2] @ up > least  # no up on the image: none
    # per pair: its links, those that show A over B, the median step (one sort for all)
    ranked = np.sort(wanted)  # the pairs' keys are distinct: each link's pair by its rank
    rank = np.searchsorted(ranked, key)
    counted = np.bincount(rank, minlength=wanted.size)
    showing = np.bincount(rank, weights=shows, minlength=wanted.size)
    at = np.searchsorted(ranked, wanted)
    deep = group_medians(key, step, wanted) >= np.float32(min_step) * wide[wanted % size]
    keep = (showing[at] >= above * counted[at]) & deep
    return [pair for pair, k in zip(pairs, keep.tolist(), strict=True) if k]


def _bent_apart(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    pairs: list[tuple[int, int]],
    test: tuple[float, NDArray[np.float32], NDArray[np.float32]],
    reference: bool,
) -> list[tuple[int, int]]:
    """Keep the pairs whose B bows towards the camera and A away, seen from above (test 6).

    ``test``: ``(bend, plane, extents)``. A parabola that cannot be fitted (a support seen
    edge-on, too few distinct points) keeps no pair.
    """
    bend, plane, extents = test
    axes = plan_axes(plane)
    if axes is None:
        return []
    wanted = sorted({r for pair in pairs for r in pair})
    slot = np.full(extents.shape[0], -1, np.int32)
    slot[wanted] = np.arange(len(wanted), dtype=np.int32)
    if reference:
        sums = plan_moments_reference(labels, xyz, axes, slot, len(wanted))
    else:  # the columns the pairs' regions span: nothing outside holds them
        span = (int(extents[wanted, 0].min()), int(extents[wanted, 1].max()))
        sums = _compiled_moments(labels, xyz, axes, slot, span)
    curve = _parabola(sums)
    wide = extents[:, 3] - extents[:, 2]
    return [
        (a, b) for a, b in pairs if (curve[slot[b]] - curve[slot[a]]) * wide[b] >= bend
    ]  # NaN (no fit) keeps nothing


def plan_axes(plane: NDArray[np.float32]) -> NDArray[np.float64] | None:
    """(2, 3) float64 unit axes in the support: u (the camera's x laid on it), v = n × u.

    v points away from the camera when the normal n faces it. None when the camera's x axis
    is (nearly) the normal: no plan to fit in.
    """
    normal = plane[:3].astype(np.float64)
    across = np.array([1.0, 0.0, 0.0]) - normal[0] * normal
    size = float(np.sqrt(across @ across))
    if size < 1e-6:
        return None
    across /= size
    (a0, a1, a2), (b0, b1, b2) = normal.tolist(), across.tolist()
    # n × u written out: np.cross's own products and differences (the same float64 values)
    # at a tenth of its cost on one pair of vectors
    return np.array([across.tolist(), [a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0]])


def _parabola(sums: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return the u² coefficient, 1/metres, of each least-squares parabola v(u) of the sums.

    ``sums`` (k, 8): 1, u, u², u³, u⁴, v, uv, u²v. Cramer's rule on the normal equations;
    NaN or ±inf where they are singular.
    """
    s0, s1, s2, s3, s4, t0, t1, t2 = sums.T
    system = np.stack([np.stack([s4, s3, s2], -1), np.stack([s3, s2, s1], -1),
                       np.stack([s2, s1, s0], -1)], 1)  # fmt: skip
    first = system.copy()
    first[:, :, 0] = np.stack([t2, t1, t0], -1)
    with np.errstate(divide="ignore", invalid="ignore"):
        curve: NDArray[np.float64] = np.linalg.det(first) / np.linalg.det(system)
    return curve


def _compiled_moments(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    axes: NDArray[np.float64],
    slot: NDArray[np.int32],
    span: tuple[int, int],
) -> NDArray[np.float64]:
    out = np.zeros((int(slot.max()) + 1, 8), np.float64)
    flat, pts = np.ascontiguousarray(labels).ravel(), np.ascontiguousarray(xyz).reshape(-1, 3)
    plan_moments(flat, pts, labels.shape[1], span[0], span[1], axes, slot, out)
    return out


def plan_moments_reference(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    axes: NDArray[np.float64],
    slot: NDArray[np.int32],
    k: int,
) -> NDArray[np.float64]:
    """`plan_moments` by whole-array numpy: (k, 8) float64, the same sums bit for bit."""
    which = slot[labels]
    pts = xyz.astype(np.float64)
    ok = (which >= 0) & np.isfinite(pts).all(axis=-1)
    x, y, z = pts[ok].T  # raster order, as the kernel adds them
    u = axes[0, 0] * x + axes[0, 1] * y + axes[0, 2] * z
    v = axes[1, 0] * x + axes[1, 1] * y + axes[1, 2] * z
    u2 = u * u
    terms = (np.ones_like(u), u, u2, u2 * u, u2 * u2, v, u * v, u2 * v)
    return np.stack([np.bincount(which[ok], weights=t, minlength=k) for t in terms], axis=1)


def _compiled_links(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    gap: np.float32,
    plane: NDArray[np.float32],
    n: int,
) -> Links:
    flat = np.ascontiguousarray(labels).ravel()
    pts = np.ascontiguousarray(xyz).reshape(-1, 3)
    extents = np.empty((n + 1, 5), np.float32)
    room = LINK_ROOM
    while True:
        far, near = np.empty(room, np.int32), np.empty(room, np.int32)
        step, rim = np.empty(room, np.float32), np.empty(room, np.float32)
        way = np.empty(room, np.int32)
        count = rim_links(
            flat, pts, labels.shape[1], gap, plane, far, near, step, rim, way, extents
        )
        if count <= room:
            return far[:count], near[:count], step[:count], rim[:count], way[:count], extents
        room = count


def rim_links_reference(
    labels: NDArray[np.int32],
    xyz: NDArray[np.float32],
    gap: np.float32,
    plane: NDArray[np.float32],
    n: int,
) -> Links:
    """`rim_links` by whole-array numpy: ``(far, near, step, rim, way, extents)``.

    The links come in another order than the scan's.
    """
    w = labels.shape[1]
    grid = xyz[..., 2]
    with np.errstate(invalid="ignore"):  # float32, in the kernel's order
        height = (plane[0] * xyz[..., 0] + plane[1] * xyz[..., 1] + plane[2] * xyz[..., 2]) + plane[
            3
        ]
    found = []
    for code, here, there, zh, zt, hh, ht in (
        (1, labels[:, :-1], labels[:, 1:], grid[:, :-1], grid[:, 1:], height[:, :-1],
         height[:, 1:]),
        (2, labels[:-1], labels[1:], grid[:-1], grid[1:], height[:-1], height[1:]),
    ):  # fmt: skip
        dz = zt - zh
        with np.errstate(invalid="ignore"):
            step = (here != 0) & (there != 0) & (here != there) & ((dz > gap) | (-dz > gap))
            behind = dz[step] > gap
        a, b = here[step], there[step]
        found.append((
            np.where(behind, b, a), np.where(behind, a, b), np.abs(dz[step]),
            np.where(behind, hh[step], ht[step]), np.where(behind, code, -code),
        ))  # fmt: skip
    rows, cols = np.nonzero(labels)
    which, x, h = labels[rows, cols], xyz[rows, cols, 0], height[rows, cols]
    extents = np.empty((n + 1, 5), np.float32)
    extents[:] = (w, -1, np.inf, -np.inf, -np.inf)
    np.minimum.at(extents[:, 0], which, cols.astype(np.float32))
    np.maximum.at(extents[:, 1], which, cols.astype(np.float32))
    seen = np.isfinite(x)  # only points count for the width and the height
    np.minimum.at(extents[:, 2], which[seen], x[seen])
    np.maximum.at(extents[:, 3], which[seen], x[seen])
    np.maximum.at(extents[:, 4], which[seen], h[seen])
    return (
        np.concatenate([f[0] for f in found]).astype(np.int32),
        np.concatenate([f[1] for f in found]).astype(np.int32),
        np.concatenate([f[2] for f in found]).astype(np.float32),
        np.concatenate([f[3] for f in found]).astype(np.float32),
        np.concatenate([f[4] for f in found]).astype(np.int32),
        extents,
    )
