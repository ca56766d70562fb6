"""Every support surface out: the floor or table, and the smaller ones above it.

The dominant plane (RANSAC, as `remove_support_plane`) is removed first, with the points
below it. When it faces the camera's up direction it gives ``up``, the direction all other
supports face: a table stands on the floor, a stool top or shelf is parallel to both. Each
further support is then found without sampling: among the remaining pixels whose normal is
within ``max_tilt`` of ``up``, the heights ``-up · x`` pile up at one value per horizontal
surface; the fullest height bin is taken, its largest grid-connected patch refitted by least
squares, and its plane kept when the connected part of its inliers covers ``min_area``
square metres. Box tops face up too, but are smaller than a table; ``min_area`` is chosen
so that they stay (see ``benchmarks/bench_clutter.py``). Pieces of a further support that an
object's rim encloses (a bowl's flat inner bottom at the tray's height, joined to the tray
through a few pixels) are given back to the objects (`_enclosed.without_enclosed`).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation._convexity_buffers import usable_box
from rgbd_rbf.segmentation._enclosed import without_enclosed
from rgbd_rbf.segmentation._masks import finite_into
from rgbd_rbf.segmentation._ransac import DEFAULTS
from rgbd_rbf.segmentation._support_buffers import SupportBuffers
from rgbd_rbf.segmentation._support_heights import fullest_height_compiled
from rgbd_rbf.segmentation._support_kernels import (
    cell_areas,
    every_nth,
    facing_normals,
    gather_rows64,
    height_window,
    keep_listed,
    without_tried,
)
from rgbd_rbf.segmentation._support_patch import patch_plane
from rgbd_rbf.segmentation.planes import PlaneFit, _remove_plane_into
from rgbd_rbf.segmentation.regions import _check_cloud

__all__ = ["SupportPlane", "SupportSurfaces", "remove_support_planes"]

#: The camera's up direction in its own frame (x right, y down, z forward).
CAMERA_UP = np.array([0.0, -1.0, 0.0])


@dataclass(frozen=True, eq=False)
class SupportPlane:
    """One removed support surface ``normal · p + offset = 0``.

    Attributes
    ----------
    normal : (3,) float64
        Unit normal, facing the camera's side (the camera is on the positive side).
    offset : float
        Signed distance of the camera to the plane, metres.
    mask : (H, W) bool
        The pixels removed with it.
    area : float
        Area of its removed pixels, square metres (grid cells on the plane).
    dominant : bool
        True for the first plane (RANSAC, removed with everything below it).

    Examples
    --------
    >>> p = SupportPlane(np.array([0.0, -1.0, 0.0]), 0.5, np.ones((2, 2), bool), 0.01, True)
    >>> p.to_dict()["n_pixels"]
    4
    """

    normal: np.ndarray
    offset: float
    mask: np.ndarray
    area: float
    dominant: bool

    @property
    def n_pixels(self) -> int:
        """Pixels removed with this plane."""
        return int(self.mask.sum())

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON form (``regions.json``): normal, offset, pixels, area, dominant.

        Examples
        --------
        >>> p = SupportPlane(np.array([0.0, -1.0, 0.0]), 0.5, np.ones((2, 3), bool), 0.02, False)
        >>> p.to_dict()["normal"], p.to_dict()["n_pixels"], p.to_dict()["area_m2"]
        ([0.0, -1.0, 0.0], 6, 0.02)
        """
        return {
            "normal": [round(float(v), 6) for v in self.normal],
            "offset_m": round(float(self.offset), 6),
            "n_pixels": self.n_pixels,
            "area_m2": round(float(self.area), 6),
            "dominant": bool(self.dominant),
        }


@dataclass(frozen=True, eq=False)
class SupportSurfaces:
    """What `remove_support_planes` found.

    Attributes
    ----------
    valid : (H, W) bool
        Finite pixels on no support (nor below the dominant one).
    planes : tuple of SupportPlane
        The removed surfaces, the dominant one first.
    up : (3,) float64
        The up direction used, camera frame.
    dominant : PlaneFit or None
        The dominant plane's fit (pass it as ``previous_plane`` on the next frame of a stream).
    reused : bool
        Whether the dominant plane is ``previous_plane``, still holding.

    Examples
    --------
    >>> xyz = np.zeros((40, 40, 3), np.float32)
    >>> xyz[..., 0], xyz[..., 2] = np.meshgrid(np.linspace(-0.2, 0.2, 40), np.linspace(1, 1.4, 40))
    >>> xyz[..., 1] = 0.5  # a floor half a metre below the camera
    >>> found = remove_support_planes(xyz, min_area=0.01)
    >>> len(found.planes), found.planes[0].dominant, int(found.valid.sum()), found.reused
    (1, True, 0, False)
    """

    valid: np.ndarray
    planes: tuple[SupportPlane, ...]
    up: np.ndarray
    dominant: PlaneFit | None = None
    reused: bool = False


def remove_support_planes(
    xyz: ArrayLike,
    *,
    distance: float = 0.01,
    max_planes: int = 4,
    min_area: float = 0.04,
    max_tilt: float = 10.0,
    max_up_angle: float = 60.0,
    normal_step: int = 6,
    previous_plane: PlaneFit | None = None,
    random_state: int | np.random.Generator | None = 0,
    enclosed: float = 0.9,
    neck: int = 2,
) -> SupportSurfaces:
    """Remove the dominant plane and every further support surface facing up.

    Parameters
    ----------
    xyz : (H, W, 3) float, metres, camera frame
        Organized cloud; NaN = no point.
    distance : float, default 0.01
        Half-width of a plane's inlier band, metres.
    max_planes : int, default 4
        Most surfaces removed, the dominant one included (0 removes none).
    min_area : float, default 0.04
        Smallest support after the dominant one, square metres of removed pixels. Chosen by
        the rule of ``benchmarks/bench_clutter.py`` among 0.02–0.12 m² (most objects at
        IoU ≥ 0.8 on its mOSD tuning frames, where box tops face up too, then mean IoU, then
        the smaller; runs of 2026-12-15 and, over two rotations, 2026-12-20). It is tested on
        a further support's band as found;
        the removed pixels' area may be smaller (YCB 000003: the tablet's band is 0.041 m²,
        0.033 m² once the bowl's inner bottom is given back).
    max_tilt : float, default 10.0
        Largest angle, degrees, between a further support's normal and ``up``.
    max_up_angle : float, default 60.0
        The dominant plane gives ``up`` when its normal is within this angle, degrees, of
        the camera's up (−y); otherwise ``up`` is the camera's up.
    normal_step : int, default 6
        Pixels between the points whose cross product gives a pixel's normal (3 gave
        normals 12° off a flat table on the YCB camera's 1 mm pixels).
    previous_plane : PlaneFit, optional
        The previous frame's dominant plane on a stream, kept while it still fits
        (`rgbd_rbf.segmentation.refine_plane`).
    random_state : int, Generator or None, default 0
        Seed of the dominant plane's RANSAC.
    enclosed : float, default 0.9
        A piece of a further support joined to the rest only through necks (see ``neck``)
        is given back to the objects when at least this share of the points around it lie
        above the plane (a bowl's flat inner bottom, its wall rising all around); above 1
        gives nothing back. Kept by the rule of ``benchmarks/bench_clutter.py`` (both
        rotations of 2026-12-20, among 0.8–0.95 and off, with ``neck`` 1–3).
    neck : int, default 2
        Pieces joined through strips narrower than ``2 * neck + 1`` pixels are tested.

    Returns
    -------
    SupportSurfaces

    Raises
    ------
    InputError
        When ``xyz`` is not an organized cloud or an option is out of range.

    Examples
    --------
    >>> xyz = np.zeros((60, 80, 3), np.float32)
    >>> xyz[..., 0] = np.linspace(-0.2, 0.2, 80)
    >>> xyz[..., 2] = np.linspace(1.2, 0.9, 60)[:, None]
    >>> xyz[..., 1] = 0.5  # a floor half a metre below the camera ...
    >>> xyz[10:40, 10:70, 1] = 0.2  # ... and a table top above it
    >>> found = remove_support_planes(xyz, min_area=0.01)
    >>> len(found.planes), int(found.valid.sum())
    (2, 0)
    """
    points, _ = _check_cloud(xyz, None)
    return _remove_into(
        SupportBuffers(points.shape[:2]), points, distance, max_planes, min_area, max_tilt,
        max_up_angle, normal_step, previous_plane, random_state, enclosed, neck,
    )  # fmt: skip


def support_buffers(shape: tuple[int, int]) -> SupportBuffers:
    """Return the per-pixel buffers `remove_support_planes_into` writes, for (H, W) frames."""
    return SupportBuffers(shape)


def remove_support_planes_into(
    buffers: SupportBuffers, xyz: ArrayLike, **options: Any
) -> SupportSurfaces:
    """`remove_support_planes` into kept ``buffers`` of the cloud's (H, W) (a stream's).

    The same surfaces; ``valid`` and the planes' masks are views of ``buffers``, overwritten
    by the next call (copy them to keep them), so no frame-sized array is made per call.
    """
    points, _ = _check_cloud(xyz, None)
    if not options.keys() <= _DEFAULTS.keys():  # the signature's own TypeError
        _OPTIONS.bind(points, **options)
    # the defaults updated by the options, in the signature's order (as binding gives them,
    # at a tenth of its cost per frame)
    return _remove_into(buffers, points, *{**_DEFAULTS, **options}.values())


def _remove_into(
    buffers: SupportBuffers,
    points: NDArray[np.float32],
    distance: float,
    max_planes: int,
    min_area: float,
    max_tilt: float,
    max_up_angle: float,
    normal_step: int,
    previous_plane: PlaneFit | None,
    random_state: int | np.random.Generator | None,
    enclosed: float,
    neck: int,
) -> SupportSurfaces:
    """`remove_support_planes` on checked points, into ``buffers``."""
    _check_support_options(distance, max_planes, min_area, max_tilt, max_up_angle, normal_step)
    enclosure = _check_enclosure(enclosed, neck)
    valid, inliers = buffers.valid, buffers.inliers
    if max_planes == 0:
        finite_into(points, valid, inliers)
        return SupportSurfaces(valid, (), CAMERA_UP.copy())
    removed = buffers.removed  # finite and not valid: the plane's pixels
    fit, reused = _remove_plane_into(
        points,
        valid,
        inliers,
        settings=replace(DEFAULTS, distance=distance),
        remove_below=True,
        previous_plane=previous_plane,
        require_plane=False,
        rng=np.random.default_rng(random_state),
        removed=removed,
    )
    if fit is None:
        return SupportSurfaces(valid, (), CAMERA_UP.copy())
    first = SupportPlane(fit.normal, fit.offset, removed, _area(points, removed), True)
    up = _up_direction(fit.normal, max_up_angle)
    more = _further_supports(
        points, valid, up, distance, max_planes - 1, min_area, max_tilt, normal_step, enclosure,
        buffers,
    )  # fmt: skip
    return SupportSurfaces(valid, (first, *more), up, fit, reused)


_OPTIONS = inspect.signature(remove_support_planes)
#: every keyword option of `remove_support_planes` and its default, in the signature's order
_DEFAULTS = {name: p.default for name, p in _OPTIONS.parameters.items() if name != "xyz"}


def _check_support_options(
    distance: float,
    max_planes: int,
    min_area: float,
    max_tilt: float,
    max_up_angle: float,
    step: int,
) -> None:
    if not np.isfinite(distance) or distance <= 0:
        raise InputError(f"distance must be a positive distance in metres; got {distance!r}")
    if int(max_planes) != max_planes or max_planes < 0:
        raise InputError(f"max_planes must be an integer ≥ 0; got {max_planes!r}")
    if not np.isfinite(min_area) or min_area < 0:
        raise InputError(f"min_area must be ≥ 0 square metres; got {min_area!r}")
    for name, angle in (("max_tilt", max_tilt), ("max_up_angle", max_up_angle)):
        if not 0 <= angle <= 90:
            raise InputError(f"{name} must be an angle in [0, 90] degrees; got {angle!r}")
    if int(step) != step or step < 1:
        raise InputError(f"normal_step must be an integer ≥ 1; got {step!r}")


def _check_enclosure(enclosed: float, neck: int) -> tuple[float, int]:
    if not np.isfinite(enclosed) or enclosed < 0:
        raise InputError(f"enclosed must be a share ≥ 0 (above 1: off); got {enclosed!r}")
    if int(neck) != neck or neck < 1:
        raise InputError(f"neck must be an integer ≥ 1 (pixels); got {neck!r}")
    return float(enclosed), int(neck)


def _up_direction(normal: NDArray[np.float64], max_up_angle: float) -> NDArray[np.float64]:
    """Return the dominant plane's normal when it faces up enough, else the camera's up."""
    if float(normal @ CAMERA_UP) >= np.cos(np.radians(max_up_angle)):
        return np.asarray(normal, dtype=np.float64)
    camera_up: NDArray[np.float64] = CAMERA_UP.copy()
    return camera_up


def _area(points: NDArray[np.float32], mask: NDArray[np.bool_]) -> float:
    """Square metres of the masked grid cells: pixels × their median cell.

    The median is over every k-th masked pixel in raster order (at most ~2000 of them);
    cells with a missing corner do not count. No frame-sized index is built.
    """
    flat = mask.ravel()
    count = int(np.count_nonzero(flat))
    if count == 0:
        return 0.0
    step = max(1, count // 2000)
    sample = np.empty(-(-count // step), dtype=np.int64)
    first = int(np.argmax(flat))  # the scan starts at the first masked pixel (and stops
    every_nth(flat[first:], step, sample)  # at the last taken): a small support's span
    sample += first
    cells = _cell_areas(points, sample)
    known = cells[np.isfinite(cells)]
    if known.size == 0:
        return 0.0
    # the median cell: cells spanning a depth edge or a hole would count the gap as area
    return float(np.median(known) * count)


def _cell_areas(
    points: NDArray[np.float32], idx: NDArray[np.int64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """Each listed pixel's grid cell, m² (NaN where a corner is missing): (M,) float64."""
    h, w = points.shape[:2]
    if out is None:
        out = np.empty(idx.size, dtype=np.float64)
    cell_areas(points.reshape(-1, 3), idx, w, h, out)
    return out


def _further_supports(
    points: NDArray[np.float32],
    valid: NDArray[np.bool_],
    up: NDArray[np.float64],
    distance: float,
    budget: int,
    min_area: float,
    max_tilt: float,
    step: int,
    enclosure: tuple[float, int] = (0.9, 2),
    buffers: SupportBuffers | None = None,
) -> list[SupportPlane]:
    """Remove up to ``budget`` more supports from ``valid`` (in place); return them.

    Their masks are ``buffers.mask(k)`` (new buffers when none are given).
    """
    if budget <= 0:
        return []
    kept = SupportBuffers(valid.shape) if buffers is None else buffers
    cand = _facing_up(points, valid, up, distance, step, max_tilt, kept)  # a view of kept.index
    n = cand.size
    # each horizontal surface: one height (the points widened into the normals' kept buffer,
    # free again once the facing pixels are listed; the heights into the dot products')
    heights, cells = kept.dots[:n], kept.cells[:n]
    np.matmul(_gathered64(points.reshape(-1, 3), cand, kept.normals64[:n]), up, out=heights)
    np.negative(heights, out=heights)
    np.nan_to_num(_cell_areas(points, cand, cells), copy=False)
    found: list[SupportPlane] = []
    while len(found) < budget and n:
        window = fullest_height_compiled(heights[:n], cells[:n], distance, min_area)
        if window is None:
            break
        inside = kept.facing[:n]
        near = kept.near[: height_window(cand[:n], heights[:n], *window, inside, kept.near)]
        plane = patch_plane(
            points, valid, near, distance, up, max_tilt, kept, kept.mask(len(found))
        )
        # the window's pixels and the plane's are never tried again
        n = without_tried(cand[:n], heights[:n], cells[:n], plane[2].ravel(), inside)
        if plane[0] is None:
            continue
        # the band as found qualifies it (what an object's rim encloses lies at the
        # support's height, the object covering the support there); then those pieces go
        if _area(points, plane[2]) >= min_area:
            pixels = without_enclosed(
                points, plane[2], plane[3], plane[0], plane[1], distance, *enclosure,
                in_place=True,
            )  # fmt: skip
            np.greater(valid, pixels, out=valid)  # valid &= ~pixels, with no temporary
            found.append(SupportPlane(plane[0], plane[1], pixels, _area(points, pixels), False))
    return found


#: How far below ``cos(max_tilt)`` the compiled pass still lists a normal (its float64 dot
#: product may round apart from the exact test's by a few units in the last place).
FACING_SLACK = 1e-9


def _facing_up(
    points: NDArray[np.float32],
    valid: NDArray[np.bool_],
    up: NDArray[np.float64],
    distance: float,
    step: int,
    max_tilt: float,
    buffers: SupportBuffers | None = None,
) -> NDArray[np.int64]:
    """Return the pixels of ``valid`` whose normal is within ``max_tilt`` of ``up``.

    (M,) int64 ascending flat indices. A normal needs the stretches ``step`` pixels either
    way unbroken (no gap of ``distance``, every pixel valid); the normals are those of the
    whole grid. The compiled pass (`facing_normals`) lists the pixels whose normal is within
    `FACING_SLACK` of the angle, walking only their stretches; the angle is then tested
    exactly on those, as ``normals @ up`` of every pixel with a normal would. Only the box
    of rows and columns holding the valid pixels is scanned; the listed pixels and normals
    go to ``buffers`` (new ones sized to the valid pixels when none are given), and then the
    pixels returned are a view of ``buffers.index``.
    """
    box = usable_box(points, valid)
    if box is None:
        return np.empty(0, dtype=np.int64)
    r0, r1, c0, c1 = box
    if buffers is None:
        size = np.count_nonzero(valid)
        index, normals = np.empty(size, dtype=np.int64), np.empty((size, 3), dtype=np.float32)
    else:
        index, normals = buffers.index, buffers.normals
    cos_tilt = np.cos(np.radians(max_tilt))
    toward = np.ascontiguousarray(up, dtype=np.float64)
    gap2 = np.float32(distance) ** 2
    m = facing_normals(
        points.reshape(-1, 3), valid.ravel(), valid.shape[1], r0, r1, c0, c1, gap2, step,
        toward, float(cos_tilt - FACING_SLACK), index, normals,
    )  # fmt: skip
    if buffers is None:
        facing: NDArray[np.int64] = index[:m][normals[:m].astype(np.float64) @ up >= cos_tilt]
        return facing
    # the same float64 products, in kept buffers
    wide, dots, keep = buffers.normals64[:m], buffers.dots[:m], buffers.facing[:m]
    np.copyto(wide, normals[:m])
    np.matmul(wide, up, out=dots)
    np.greater_equal(dots, cos_tilt, out=keep)
    return index[: keep_listed(keep, index[:m])]  # index[:m][keep], in place


def _gathered64(
    flat: NDArray[np.float32], idx: NDArray[np.int64], out: NDArray[np.float64] | None = None
) -> NDArray[np.float64]:
    """``flat[idx].astype(np.float64)`` in one compiled pass: (M, 3) float64 (into ``out``)."""
    if out is None:
        out = np.empty((idx.size, 3), dtype=np.float64)
    gather_rows64(flat, idx, out)
    return out
