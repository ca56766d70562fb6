"""Background regions: which regions of a frame are no object, decided before the classifier.

A frame of a cluttered room gives dozens of regions, most of them not objects a robot could
pick up: the wall, the window, the desk's far edge, papers and a keyboard lying flat, pieces
a few centimetres long. Handed to the classifier, each is a chance of a false label set. The
tests below look only at a region's geometry, in metres, and at the support surface it
stands on; each has a threshold, ``None`` turning it off, and the first test that holds
gives the region's reason (:data:`BACKGROUND_REASONS`, in that order):

``far``
    mean depth beyond ``max_depth``: out of the range where the signature is measured
    (the window, the far side of a room);
``large``
    longest side of the principal-axes box beyond ``max_extent``: a wall, a desk's edge,
    a laptop with its screen;
``flat``
    highest point less than ``min_height`` above the support: papers, a keyboard, what is
    left of the support itself;
``floating``
    lowest point more than ``max_base`` above the support: nothing stands on the table there
    (a shelf's edge, a monitor, the back wall seen above the desk);
``small``
    longest side below ``min_extent``: fragments;
``cut``
    more than ``max_cut`` of its bounding box's side on the frame's border (the share of
    `rgbd_rbf.features.outline.border_cut`): the frame cuts it, so it is no whole object
    seen (a window strip, the part of a laptop left in view); an object that only touches
    the border keeps a short stretch there;
``thin``
    shortest side of the principal-axes box below ``min_thickness`` times its longest: a
    plane (a sheet, a screen, a wall piece) rather than a solid;
``attached``
    more than ``max_attached`` of its outline running into other regions without a depth
    gap (`rgbd_rbf.features.outline.attached_share`): a piece of a larger surface parted
    from the rest by a crease (a part of a screen or a wall, a face split off a box), where
    an object is parted from its surroundings by depth gaps.

The two height tests need the support: the dominant plane removed by the segmentation when
it faces the camera's up direction (as `rgbd_rbf.segmentation.remove_support_planes` decides
``up``); without it they do not apply. The cost is a few passes over the regions' points
(sums, minima and maxima per region); the box sides (``large``, ``small``, ``thin``) come
from the signature, which is computed for every region anyway; ``cut`` reads the label image's
border bands and the pixels of the regions that reach them; ``attached`` two comparisons of
the label image with itself shifted by a pixel and a gather over the outlines.

:data:`DEFAULT_BACKGROUND_RULE` is the point chosen by ``benchmarks/bench_scenes.py`` (its
docstring holds the rule and the run).

Examples
--------
>>> import numpy as np
>>> points = np.array([[0, 0, 1.0], [0, -0.1, 1.0], [0, 0, 5.0], [0, 0, 5.1]], np.float32)
>>> geometry = region_geometry(points, np.array([0, 2, 4]), np.array([0.1, 0.1]))
>>> rule = BackgroundRule(max_depth=3.0)
>>> rule.reasons(geometry).tolist()
['', 'far']
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from rgbd_rbf.errors import InputError

__all__ = [
    "BACKGROUND_REASONS",
    "DEFAULT_BACKGROUND_RULE",
    "BackgroundRule",
    "RegionGeometry",
    "box_thickness",
    "region_geometry",
    "support_from_plane",
]

BACKGROUND_REASONS = ("far", "large", "flat", "floating", "small", "cut", "thin", "attached")
"""Reasons a region is background, in the order the tests are applied."""

_SHARES = ("max_cut", "min_thickness", "max_attached")  # thresholds that are shares, not metres

CAMERA_UP = np.array([0.0, -1.0, 0.0])
"""The camera's up direction in its own frame (x right, y down, z forward)."""

MAX_UP_ANGLE = 60.0
"""Degrees: a plane whose normal is further from the camera's up is no support to stand on
(the rule of `rgbd_rbf.segmentation.remove_support_planes`)."""


@dataclass(frozen=True, eq=False)
class RegionGeometry:
    """What the background tests read of each region, ``(R,)`` float64 arrays.

    Attributes
    ----------
    depth : (R,) float64
        Mean depth (camera z), metres.
    extent : (R,) float64
        Longest side of the principal-axes box, metres.
    top, base : (R,) float64
        Highest and lowest point above the support, metres (NaN without a support).
    border : (R,) float64 or None
        Share of the bounding box's side on the frame's border, in ``[0, 1]``
        (`rgbd_rbf.features.outline.border_cut`); None: not measured, ``cut`` never holds.
    thickness : (R,) float64 or None
        Shortest side of the principal-axes box over its longest (NaN for a box without
        sides); None: not measured, ``thin`` never holds.
    attached : (R,) float64 or None
        Share of the outline running into other regions without a depth gap, in ``[0, 1]``
        (`rgbd_rbf.features.outline.attached_share`); None: not measured, ``attached``
        never holds.

    Examples
    --------
    >>> g = RegionGeometry(np.array([1.2]), np.array([0.3]), np.array([0.02]), np.array([0.01]))
    >>> BackgroundRule(min_height=0.03).reasons(g).tolist()  # 2 cm high at most: flat
    ['flat']
    """

    depth: np.ndarray
    extent: np.ndarray
    top: np.ndarray
    base: np.ndarray
    border: np.ndarray | None = None
    thickness: np.ndarray | None = None
    attached: np.ndarray | None = None


def region_geometry(
    points: ArrayLike,
    starts: ArrayLike,
    extents: ArrayLike,
    support: tuple[np.ndarray, float] | None = None,
    *,
    out: np.ndarray | None = None,
    border: ArrayLike | None = None,
    thickness: ArrayLike | None = None,
    attached: ArrayLike | None = None,
) -> RegionGeometry:
    """Measure every region for the background tests.

    Parameters
    ----------
    points : (M, 3) float32 or float64, metres, camera frame
        The regions' points, region after region (as the pipeline gathers them).
    starts : (R + 1,) int
        Region *r* is ``points[starts[r]:starts[r + 1]]``; every region non-empty.
    extents : (R,) float
        Longest side of each region's principal-axes box, metres (the signature's
        ``size_1``, in SI units).
    support : (normal (3,), offset) or None
        The support plane ``normal · p + offset = 0``, the camera on its positive side, as
        `support_from_plane` returns; None: no height.
    out : (≥ M,) array of the points' dtype, optional
        Scratch for the points' heights (a stream reuses one buffer frame after frame).
    border, thickness, attached : (R,) float, optional
        Measured elsewhere and kept as given (`rgbd_rbf.features.outline.border_cut`,
        `box_thickness`, `rgbd_rbf.features.outline.attached_share`); left out, the
        ``cut``, ``thin`` and ``attached`` tests do not apply.

    Returns
    -------
    RegionGeometry

    Raises
    ------
    InputError
        Shapes that disagree, or an empty region.

    Examples
    --------
    >>> points = np.array([[0, 0.5, 1.0], [0, 0.4, 1.0], [0, 0.3, 2.0]], np.float32)
    >>> floor = (np.array([0.0, -1.0, 0.0]), 0.55)  # 55 cm below the camera
    >>> g = region_geometry(points, [0, 2, 3], [0.1, 0.01], floor)
    >>> g.depth.tolist(), g.top.round(2).tolist(), g.base.round(2).tolist()
    ([1.0, 2.0], [0.15, 0.25], [0.05, 0.25])
    """
    pts, bounds = _check_regions(points, starts)
    size = _per_region("extents", extents, bounds.size)
    given = {"border": border, "thickness": thickness, "attached": attached}
    shares = {k: None if v is None else _per_region(k, v, bounds.size) for k, v in given.items()}
    count = np.diff(np.append(bounds, pts.shape[0]))
    depth = np.add.reduceat(pts[:, 2], bounds, dtype=np.float64) / count
    if support is None:
        nan = np.full(bounds.size, np.nan)
        return RegionGeometry(depth, size, nan, nan.copy(), **shares)
    normal, offset = support
    if out is None or out.dtype != pts.dtype or out.shape[0] < pts.shape[0]:
        out = np.empty(pts.shape[0], dtype=pts.dtype)
    heights = out[: pts.shape[0]]
    np.dot(pts, np.asarray(normal, dtype=pts.dtype), out=heights)
    heights += pts.dtype.type(offset)
    top = np.maximum.reduceat(heights, bounds).astype(np.float64)
    base = np.minimum.reduceat(heights, bounds).astype(np.float64)
    return RegionGeometry(depth, size, top, base, **shares)


def _per_region(name: str, values: ArrayLike, n: int) -> np.ndarray:
    """Return ``(R,)`` float64 ``values``, checked to hold one value per region."""
    out = np.asarray(values, dtype=np.float64).reshape(-1)
    if out.shape != (n,):
        raise InputError(f"{name} must hold one value per region ({n}); got {out.size}")
    return out


def box_thickness(sizes: ArrayLike) -> np.ndarray:
    """Return ``(R,)`` float64: each box's shortest side over its longest (NaN: no sides).

    Parameters
    ----------
    sizes : (R, 3) float
        The principal-axes box's sides, longest first (the signature's ``size_1..3``, any
        unit).

    Examples
    --------
    >>> box_thickness([[0.30, 0.20, 0.003], [0.1, 0.1, 0.1], [0.0, 0.0, 0.0]]).round(2).tolist()
    [0.01, 1.0, nan]
    """
    s = np.asarray(sizes, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 3:
        raise InputError(f"sizes must be an (R, 3) array of box sides; got shape {s.shape}")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(s[:, 0] > 0, s[:, 2] / np.where(s[:, 0] > 0, s[:, 0], 1.0), np.nan)


def _check_regions(points: ArrayLike, starts: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(points (M, 3), the first index of each region (R,))``, checked."""
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.issubdtype(pts.dtype, np.floating):
        raise InputError(f"points must be a (M, 3) float array; got {pts.dtype} {pts.shape}")
    bounds = np.asarray(starts, dtype=np.int64).reshape(-1)
    if bounds.size < 1 or bounds[0] != 0 or bounds[-1] != pts.shape[0]:
        raise InputError(
            f"starts must run from 0 to the number of points ({pts.shape[0]}); got "
            f"{bounds[:1].tolist()} … {bounds[-1:].tolist()}"
        )
    if np.any(np.diff(bounds) <= 0):
        raise InputError("every region must hold at least one point (starts strictly rising)")
    return pts, bounds[:-1]


def support_from_plane(normal: ArrayLike, offset: float) -> tuple[np.ndarray, float] | None:
    """Return the plane as a support ``(normal, offset)``, camera side positive, or None.

    None when the plane does not face the camera's up direction within
    :data:`MAX_UP_ANGLE` (a wall, or a camera looking straight down: heights would mean
    nothing).

    Examples
    --------
    >>> support_from_plane([0.0, 1.0, 0.0], -0.5)  # a floor, its normal pointing away
    (array([-0., -1., -0.]), 0.5)
    >>> support_from_plane([0.0, 0.0, -1.0], 2.0) is None  # a wall in front of the camera
    True
    """
    n = np.asarray(normal, dtype=np.float64).reshape(3)
    d = float(offset)
    if d < 0:  # the camera (the origin) on the positive side
        n, d = -n, -d
    if float(n @ CAMERA_UP) < np.cos(np.radians(MAX_UP_ANGLE)):
        return None
    return n, d


@dataclass(frozen=True)
class BackgroundRule:
    """Thresholds of the background tests, metres; ``None`` turns a test off.

    Parameters
    ----------
    max_depth : float or None
        ``far`` beyond this mean depth.
    max_extent : float or None
        ``large`` beyond this longest box side.
    min_height : float or None
        ``flat`` when the highest point is less than this above the support.
    max_base : float or None
        ``floating`` when the lowest point is more than this above the support.
    min_extent : float or None
        ``small`` below this longest box side.
    max_cut : float in (0, 1] or None
        ``cut`` when more than this share of the bounding box's side lies on the frame's
        border.
    min_thickness : float in (0, 1] or None
        ``thin`` when the box's shortest side is below this share of its longest.
    max_attached : float in (0, 1] or None
        ``attached`` when more than this share of the outline runs into other regions
        without a depth gap.

    Examples
    --------
    >>> BackgroundRule(min_height=0.03).active()
    ('flat',)
    """

    max_depth: float | None = None
    max_extent: float | None = None
    min_height: float | None = None
    max_base: float | None = None
    min_extent: float | None = None
    max_cut: float | None = None
    min_thickness: float | None = None
    max_attached: float | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            share = f.name in _SHARES
            if value is None or (number and 0 < value <= (1 if share else np.inf)):
                continue
            what = "a share in (0, 1]" if share else "a positive number of metres"
            raise InputError(f"BackgroundRule.{f.name} must be {what} or None; got {value!r}")

    def active(self) -> tuple[str, ...]:
        """Return the reasons whose test is on, in order.

        Examples
        --------
        >>> BackgroundRule(min_extent=0.05, max_depth=3.0).active()
        ('far', 'small')
        """
        on = [getattr(self, f.name) is not None for f in fields(self)]
        return tuple(r for r, flag in zip(BACKGROUND_REASONS, on, strict=True) if flag)

    def reasons(self, geometry: RegionGeometry) -> np.ndarray:
        """Return ``(R,)`` str: each region's reason, ``""`` for an object-like region.

        Examples
        --------
        >>> g = RegionGeometry(np.array([1.0, 1.0]), np.array([0.1, 0.02]),
        ...                    np.array([0.1, 0.1]), np.array([0.0, 0.0]))
        >>> BackgroundRule(min_extent=0.05).reasons(g).tolist()
        ['', 'small']
        """
        out = np.full(geometry.depth.shape, "", dtype=object)
        for reason, holds in zip(BACKGROUND_REASONS, self.tests(geometry), strict=True):
            if holds is not None:
                out[(out == "") & holds] = reason
        return out

    def tests(self, geometry: RegionGeometry) -> tuple[np.ndarray | None, ...]:
        """Return each test's ``(R,)`` bool outcome in the order of the reasons; None = off.

        A test whose measurement is missing (no support, no border or thickness given)
        holds for no region.

        Examples
        --------
        >>> g = RegionGeometry(np.array([1.0, 4.0]), np.array([0.1, 0.1]),
        ...                    np.array([0.1, 0.1]), np.array([0.0, 0.0]))
        >>> [None if t is None else t.tolist() for t in BackgroundRule(max_depth=3.0).tests(g)]
        [[False, True], None, None, None, None, None, None, None]
        """
        g, never = geometry, np.full(geometry.depth.shape, np.nan)
        measured = (
            (self.max_depth, g.depth, np.greater),
            (self.max_extent, g.extent, np.greater),
            (self.min_height, g.top, np.less),
            (self.max_base, g.base, np.greater),
            (self.min_extent, g.extent, np.less),
            (self.max_cut, never if g.border is None else g.border, np.greater),
            (self.min_thickness, never if g.thickness is None else g.thickness, np.less),
            (self.max_attached, never if g.attached is None else g.attached, np.greater),
        )
        with np.errstate(invalid="ignore"):  # NaN (not measured): never true
            return tuple(None if t is None else compare(v, t) for t, v, compare in measured)


DEFAULT_BACKGROUND_RULE = BackgroundRule(
    max_depth=1.5,
    max_extent=0.4,
    min_height=0.05,
    max_base=0.25,
    min_extent=None,
    max_cut=0.85,
    min_thickness=0.08,
    max_attached=0.5,
)
"""The default tests: what ``benchmarks/bench_scenes.py``'s fourth rule chose (rotation A), on its
tuning frames (mOSD and UW desk_1), under the constraint that no training class loses more than
2 % of its objects to the tests its training rows can be measured by (so ``small`` is off: a
ball is 5–7 cm). Run again (2026-12-21) once the desk boxes' training views stopped running into
the desk behind them (``benchmarks/select_box_crops.py``): the 0.5 m soda-can view that had kept
``thin`` off is gone, and the same rule chose ``thin`` at 0.08, ``max_extent`` 0.4,
``min_height`` 0.04, ``max_cut`` 0.95 and ``max_attached`` 0.4. Run again (2026-12-21) once the
default segmentation joined a container's inside to its outside: the same rule chose
``min_height`` 0.05, ``max_cut`` 0.85 and ``max_attached`` 0.5 (the rest as before). On the
tuning side it lost 1.7 % of the objects; on the report side 4.0 % (mOSD 4.0 %, desk 4 %), above
the 2 % aimed at.
``thin`` marks a region whose depth relief is below 8 % of its length: the benchmark's objects
show two faces or a curved side, but an object seen as one flat face (a book lying flat under a
camera looking straight down, a box face seen square-on) is marked too; such a robot passes a
rule without it (``min_thickness=None``). The benchmark's labelled objects all lie within 1.2 m
of the camera, so nothing was measured beyond: a robot that looks at objects farther than 1.5 m
passes its own rule, e.g. ``BackgroundRule(max_extent=0.4, min_height=0.05, max_base=0.25,
max_cut=0.85, min_thickness=0.08, max_attached=0.5)``, or ``background="keep"``."""
