"""Regions that part touching objects: depth gaps plus concave creases.

Two boxes that touch meet in a concave crease; a box's own edges are convex. This is the
idea of LCCP (locally convex connected patches, Stein et al., CVPR 2014) on the organized
grid, where the pixel neighbourhoods are the patches and no supervoxels are needed:

1. A normal per pixel from the cross product of the points ``normal_step`` pixels left/right
   and up/down (undefined next to holes, and where a stretch holds a gap of ``crease_gap``).
2. A pixel is on a *crease* when, across its row or its column, the two patches
   ``crease_reach`` pixels away on either side meet concavely, ``(n_a − n_b) · (x_a − x_b) <
   0`` (LCCP's convexity test), at more than ``crease_angle`` degrees (LCCP's concavity
   tolerance: flatter bends count as smooth), the stretch between them holding no gap of
   ``crease_gap`` (across a gap they are different objects anyway).
3. Seeds: depth-gap components (`segment_points`) of the pixels with a normal and off every
   crease; seeds under ``min_seed`` pixels are dropped.
   Each crease line is first widened by ``crease_width`` pixels, so that it reaches the
   silhouette where the pixels have no normal.
4. The seeds grow back, one ring per step, into the crease and edge pixels they reach
   without a depth gap. What no seed reached keeps its depth-gap regions (so frames or
   objects too small for a normal still segment as by the depth gap).
5. Touching regions whose boundary mostly meets convexly, or continues one smooth surface,
   are joined (``merge_share``; `_merge`), as LCCP joins supervoxels over convex edges; then
   regions under ``min_size`` pixels are dropped.
6. Regions that continue one surface behind an occluder are joined (``min_bridges``;
   `_occlusion`).
7. A region seen over another's rim (a container's inside behind its near rim) joins it
   (``container_depth``, ``container_width``, ``container_share``, ``container_rim``,
   ``container_above``, ``container_min_step``, ``container_bend``; `_containers`), when
   the support it stands on is given (``support``).
8. A small part floating within the height of the one region it touches (a mug's handle)
   joins it (``part_share``, ``part_lift``, ``part_rise``; `_parts`), on the same support.

A plain numpy reference (`_convexity_reference`) gives the same labels pixel for pixel.
"""

from __future__ import annotations

import inspect
from dataclasses import replace
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation import _components, _region_kernels
from rgbd_rbf.segmentation import _convexity_kernels as kernels
from rgbd_rbf.segmentation._containers import container_pairs
from rgbd_rbf.segmentation._convexity_buffers import ConvexityBuffers, CropArrays, usable_box
from rgbd_rbf.segmentation._convexity_options import SETTINGS, plane_of
from rgbd_rbf.segmentation._convexity_options import settings as settings_of
from rgbd_rbf.segmentation._merge import _compiled_links as boundary_links_into
from rgbd_rbf.segmentation._merge import convex_pairs, widen_listed_into
from rgbd_rbf.segmentation._occlusion import _compiled_bridges as bridges_into
from rgbd_rbf.segmentation._occlusion import _Tolerances, join_table, occluded_pairs
from rgbd_rbf.segmentation._parts import part_pairs
from rgbd_rbf.segmentation.regions import _check_cloud
from rgbd_rbf.segmentation.supports import SupportPlane

__all__ = ["segment_convex"]


def segment_convex(
    xyz: ArrayLike,
    *,
    valid: ArrayLike | None = None,
    support: SupportPlane | None = None,
    max_gap: float = 0.01,
    normal_step: int = 4,
    crease_reach: int = 10,
    crease_angle: float = 20.0,
    crease_gap: float = 0.05,
    min_seed: int = 50,
    grow_iterations: int | None = None,
    min_size: int = 200,
    min_bridges: int = 10,
    bridge_angle: float = 10.0,
    bridge_gap: float = 0.01,
    crease_width: int = 1,
    merge_share: float = 0.65,
    container_depth: float = 0.2,
    container_width: float = 1.25,
    container_share: float = 0.7,
    container_rim: float = 0.02,
    container_above: float = 0.5,
    container_min_step: float = 0.5,
    container_bend: float = 0.5,
    part_share: float = 0.2,
    part_lift: float = 0.02,
    part_rise: float = 0.005,
) -> NDArray[np.int32]:
    """Label an organized cloud into regions parted by depth gaps and concave creases.

    Parameters
    ----------
    xyz : (H, W, 3) float, metres, camera frame
        Organized points; NaN = no point. Computed in float32.
    valid : (H, W) bool, optional
        Pixels allowed in regions (e.g. off every support plane), combined with finiteness.
    support : SupportPlane, optional
        The plane the objects stand on (`remove_support_planes`' dominant one): the
        container join measures heights above it, and joins nothing without it.
    max_gap : float, default 0.01
        Largest 3-D gap, metres, between grid neighbours of one region.
    normal_step : int, default 4
        Pixels between the points whose cross product gives a pixel's normal.
    crease_reach : int, default 10
        Pixels from a crease pixel to the two patches compared (more than ``normal_step``).
    crease_angle : float, default 20.0
        Concave bends flatter than this, degrees, do not part regions.
    crease_gap : float, default 0.05
        A stretch of grid (for a normal, or between two patches) holding a gap between
        neighbours this large, metres, or a pixel without a point, is not used.
    min_seed : int, default 50
        Seed regions with fewer pixels are dropped before growing.
    grow_iterations : int, optional
        Rings grown back into crease and edge pixels; default ``2 * crease_reach + 4``.
    min_size : int, default 200
        Final regions with fewer pixels get label 0.
    min_bridges : int, default 10
        Two regions that continue one surface behind an occluder (rows and columns crossing
        from one over a region in front to the other, the patches either side facing the
        same way, `_occlusion.join_occluded`) are joined when at least this many rows plus
        columns say so; 0 joins nothing.
    bridge_angle : float, default 10.0
        A bridge's patches face the same way, and the step between them lies in their
        plane, within this angle, degrees.
    bridge_gap : float, default 0.01
        Every point of a bridge's occluder lies at least this far in front of the surface
        it hides, metres.
    crease_width : int, default 1
        Seeds within this many pixels of a crease pixel are dropped (grown back later), so
        that a crease line reaches the silhouette where the pixels have no normal
        (`_merge.wider_creases`).
    merge_share : float, default 0.65
        Two touching regions join when at least this share (and three) of the links across
        their boundary meet convexly or continue one smooth surface, as LCCP joins over
        convex edges (`_merge.join_convex_neighbours`); 0 joins nothing.
    container_depth : float, default 0.2
        A region A lying behind a region B, across steps of at most this depth, metres,
        and at most ``container_width`` times B's width, joins B when B hides
        ``container_share`` of what hides A that way and A lies within B's columns: a mug's
        inside seen over its near rim (`_containers.join_containers`); 0 joins nothing.
    container_width : float, default 1.25
        The largest step from B to A as a multiple of B's width (x extent), > 0.
    container_share : float, default 0.7
        The share, in (0, 1], of the steps behind which A lies that must lead to B.
    container_rim : float, default 0.02
        A's highest point lies within this height, metres, of the near rim's (B's pixels at
        those steps, their median height above ``support``): the rim is level.
    container_above : float, default 0.5
        At least this share, in [0, 1], of those steps has A's pixel above B's on the image
        (within 45° of the support's normal as the image shows it): A shows over B's rim,
        not beside it, as a box standing half behind another does; 0: no such test.
    container_min_step : float, default 0.5
        The median of those steps is at least this multiple of B's width: an inside lies
        about its container's width behind the near rim, a box close behind a wide one
        much less; 0: no such test.
    container_bend : float, default 0.5
        Seen from above the support, B's points bow towards the camera and A's away by at
        least this much: the difference of the u² coefficients of parabolas fitted to each
        in the support's plane, times B's width. A cylinder's near outer wall and its inner
        far wall give about +1 and −1, the flat faces of a box and of one behind it about 0;
        0: no such test.
    part_share : float, default 0.2
        A region A joins the one region B it touches in 3-D (its points within ``max_gap``
        of B's over a few pixels) when A has at most this share of B's pixels and floats
        within B's height: a mug's handle, a piece of its inside (`_parts.join_parts`);
        0 joins nothing.
    part_lift : float, default 0.02
        A's lowest point lies at least this high above ``support``, metres.
    part_rise : float, default 0.005
        A's lowest point lies at least this much higher than B's, metres.

    Returns
    -------
    labels : (H, W) int32
        0 = no region; regions 1..R in raster order of their first pixel.

    Notes
    -----
    ``normal_step``, ``crease_reach``, ``crease_angle``, ``crease_gap`` (72 combinations),
    ``crease_width`` and ``merge_share`` (12), ``min_bridges``, ``bridge_angle`` and
    ``bridge_gap`` (46) are the choice of the first rotation of the rule in
    ``benchmarks/bench_clutter.py`` (most objects at IoU ≥ 0.8 on its 29 tuning frames of
    mOSD, every scene kind among them; run of 2026-12-20, ``benchmarks/bench_clutter.json``);
    The container join's seven options are the choice of the first rotation of the fourth
    container rule there (the third's choice, ``container_width`` to ``container_min_step``,
    with the bend test; both rotations chose the join, run of 2026-12-21). The part join's
    three options are the choice of the first rotation of the part rule in
    ``benchmarks/bench_clutter.py`` (``--parts``; both rotations chose the same point; run of
    2026-12-22).
    ``max_gap``, ``min_seed`` and ``min_size`` are the depth gap's defaults and were not
    tuned.

    Raises
    ------
    InputError
        When ``xyz`` is not an organized cloud, ``valid`` does not match it, or an option is
        out of range.

    Examples
    --------
    Two planks meeting in a concave V (a crease) come apart, though no gap separates them:

    >>> cols = np.arange(60)
    >>> xyz = np.zeros((40, 60, 3), np.float32)
    >>> xyz[..., 0] = (cols - 30) * 0.004
    >>> xyz[..., 1] = (np.arange(40)[:, None] - 20) * 0.004
    >>> xyz[..., 2] = 1.0 - np.abs(cols - 30) * 0.004  # the V opens towards the camera
    >>> labels = segment_convex(xyz, min_size=10)
    >>> int(labels.max()), bool(labels[20, 10] != labels[20, 50])
    (2, True)
    """
    points, mask = _check_cloud(xyz, valid)
    settings = settings_of(
        max_gap, normal_step, crease_reach, crease_angle, crease_gap, min_seed,
        grow_iterations, min_size, min_bridges, bridge_angle, bridge_gap, crease_width,
        merge_share, container_depth, container_width, container_share, container_rim,
        container_above, container_min_step, container_bend, part_share, part_lift, part_rise,
    )  # fmt: skip
    return _segment_checked(points, mask, *settings, plane=plane_of(support))


class ConvexSegmenter:
    """`segment_convex` with its options checked once and its buffers kept (a stream's).

    Parameters
    ----------
    size : int
        Pixels of the frames it will see (the buffers' size).
    **options
        Keyword options of `segment_convex` other than ``valid``.

    Examples
    --------
    >>> xyz = np.zeros((4, 5, 3), np.float32); xyz[..., 2] = 1.0
    >>> run = ConvexSegmenter(20, min_size=1)
    >>> out = np.empty((4, 5), np.int32)
    >>> int(run(xyz, None, out).max()), np.array_equal(out, segment_convex(xyz, min_size=1))
    (1, True)
    """

    def __init__(self, size: int, **options: Any) -> None:
        try:
            bound = inspect.signature(segment_convex).bind(None, **options)
        except TypeError as err:
            raise InputError(f"segment_convex options: {err}") from None
        bound.apply_defaults()
        self.settings = settings_of(*(bound.arguments[name] for name in SETTINGS))
        self.buffers = ConvexityBuffers(size)
        #: the last frame's rows ``(r0, r1)`` outside which every label is 0, and its regions
        self.rows, self.count = (0, 0), 0

    def __call__(
        self,
        xyz: ArrayLike,
        valid: ArrayLike | None,
        out: NDArray[np.int32],
        support: SupportPlane | None = None,
    ) -> NDArray[np.int32]:
        """Label ``xyz`` (H, W, 3) into ``out`` (H, W) int32, as `segment_convex`; return it."""
        points, mask = _check_cloud(xyz, valid)
        labels, self.rows, self.count = _segment_band(
            points, mask, *self.settings, plane=plane_of(support), buffers=self.buffers, out=out
        )
        return labels


def _segment_checked(
    points: NDArray[np.float32], mask: NDArray[np.bool_] | None, *settings: Any, **kept: Any
) -> NDArray[np.int32]:
    """`segment_convex` on checked float32 points and an optional (H, W) pixel mask."""
    labels: NDArray[np.int32] = _segment_band(points, mask, *settings, **kept)[0]
    return labels


def _segment_band(
    points: NDArray[np.float32],
    mask: NDArray[np.bool_] | None,
    max_gap: float,
    step: int,
    reach: int,
    angle: float,
    crease_gap: float,
    min_seed: int,
    iterations: int,
    min_size: int,
    min_bridges: int = 0,
    bridge_angle: float = 10.0,
    bridge_gap: float = 0.01,
    crease_width: int = 0,
    merge_share: float = 0.0,
    container_depth: float = 0.0,
    container_width: float = 1.25,
    container_share: float = 0.9,
    container_rim: float = 0.01,
    container_above: float = 0.0,
    container_min_step: float = 0.0,
    container_bend: float = 0.0,
    part_share: float = 0.0,
    part_lift: float = 0.02,
    part_rise: float = 0.005,
    plane: NDArray[np.float32] | None = None,
    buffers: ConvexityBuffers | None = None,
    out: NDArray[np.int32] | None = None,
) -> tuple[NDArray[np.int32], tuple[int, int], int]:
    """`_segment_checked`, also returning the rows ``(r0, r1)`` and the count of regions.

    The work runs on the box of rows and columns that holds every usable pixel (outside it
    no pixel can be in a region, have a normal or part one): the labels are the same as on
    the whole grid, where every stretch reaching out of the box is broken. ``buffers``
    (reused by a stream) hold the box's arrays; ``out`` (H, W) int32 receives the labels.
    Every label outside rows ``r0 ≤ r < r1`` is 0 (a caller may scan those rows only).
    """
    h, w = points.shape[:2]
    labels = np.zeros((h, w), dtype=np.int32) if out is None else out
    box = usable_box(points, mask)
    if box is None:
        labels[:] = 0
        return labels, (0, 0), 0
    r0, r1, c0, c1 = box
    crop = (buffers or ConvexityBuffers((r1 - r0) * (c1 - c0))).crop(r1 - r0, c1 - c0)
    if (c0, c1) == (0, w):  # whole rows: views of the frame's arrays, nothing copied
        crop = replace(
            crop,
            points=points[r0:r1],
            mask=crop.mask if mask is None else mask[r0:r1],
            labels=labels[r0:r1],
        )
    else:
        np.copyto(crop.points, points[r0:r1, c0:c1])
        if mask is not None:
            np.copyto(crop.mask, mask[r0:r1, c0:c1])
    found, count = _segment_crop(
        crop, mask is not None, max_gap, step, reach, angle, crease_gap, min_seed,
        iterations, min_size, (min_bridges, bridge_angle, bridge_gap),
        (crease_width, merge_share),
        (container_depth, container_width, container_share, container_rim, container_above,
         container_min_step, container_bend), (part_share, part_lift, part_rise), plane,
    )  # fmt: skip
    if out is not None:  # a new array is zero already
        labels[:r0] = 0
        labels[r1:] = 0
        labels[r0:r1, :c0] = 0
        labels[r0:r1, c1:] = 0
    np.copyto(labels[r0:r1, c0:c1], found)
    return labels, (r0, r1), count


def _segment_crop(
    crop: CropArrays,
    use_mask: bool,
    max_gap: float,
    step: int,
    reach: int,
    angle: float,
    crease_gap: float,
    min_seed: int,
    iterations: int,
    min_size: int,
    bridges: tuple[int, float, float],
    regions: tuple[int, float],
    containers: tuple[float, float, float, float, float, float, float],
    parts: tuple[float, float, float],
    plane: NDArray[np.float32] | None,
) -> tuple[NDArray[np.int32], int]:
    """Label one crop's points into convexity regions: ``(labels 1..R, R)``.

    Its arrays are written in place. ``bridges``: ``(min_bridges, bridge_angle,
    bridge_gap)``; ``regions``: ``(crease_width, merge_share)``; ``containers``:
    ``(container_depth, container_width, container_share, container_rim, container_above,
    container_min_step, container_bend)``; ``parts``: ``(part_share, part_lift, part_rise)``;
    ``plane`` (4,)
    float32 the support's normal and offset, or None.
    """
    points = crop.points
    h, w = points.shape[:2]
    flat = points.reshape(-1, 3)
    okf = crop.ok.ravel()
    gap = np.float32(max_gap)
    link = np.float32(crease_gap)
    mask_flat = crop.mask.ravel() if use_mask else okf
    # the usable pixels and the broken-link counts in one pass over the frame
    kernels.usable_gap_prefix(flat, mask_flat, use_mask, link * link, okf, crop.rows, crop.cols)
    normals, has_normal = crop.normals, crop.has_normal
    kernels.point_normals(flat, crop.rows, crop.cols, step, normals, has_normal)
    cos_max = np.float32(np.cos(np.radians(angle)))
    # seeds: usable pixels with a normal and on no crease (a pixel with a normal is usable).
    # Pixels without a normal (next to silhouettes, holes, depth gaps) are no seeds: there a
    # crease cannot be seen, and two touching objects would stay joined around its end
    # the crease pixels are listed in the queue (only the leftovers' walks use it, later)
    n_creases = kernels.seed_mask(
        flat, normals, has_normal, crop.rows, crop.cols, reach, cos_max, crop.seeds, crop.queue
    )
    widen_listed_into(crop.seeds, crop.queue, n_creases, regions[0])
    labels = crop.labels
    lab = labels.ravel()
    queue = crop.queue  # free again: the leftovers' walks reuse it
    # seed components under min_seed pixels get 0, the others 1..n (their numbers do not
    # matter: growing compares labels only, and `finish_regions` renumbers); a two-pass
    # union-find, which on frames full of seeds beat walks from each (1.6× on the desk)
    n = _components.label_components(
        points, crop.seeds, True, gap, False, False, min_seed, -1, labels, crop.parent
    )
    # the pixels left to grow into are listed in the union-find's buffer (done with)
    listed = kernels.grow_regions(
        lab, flat, okf, w, gap * gap, iterations, crop.parent, queue, crop.todo, crop.taken
    )[1]
    # what no seed reached (small frames, objects without a normal anywhere) keeps its
    # depth-gap regions: where geometry cannot tell, the depth gap decides alone
    n_left = _region_kernels.label_leftovers_listed(
        points.reshape(-1), okf, lab, w, gap, n, queue, crop.parent, listed
    )
    # labels 1..count, each present: the seeds' components numbered densely, then the
    # leftovers' (growing adds no label and removes none); the joins relabel in place and
    # list their links in the crop's kept room
    links = (crop.links_a, crop.links_b, crop.links_join)
    stage = (reach, max_gap, angle, regions[1])
    prefix = (crop.rows, crop.cols)
    pairs = convex_pairs(
        labels, points, normals, has_normal, prefix, stage, n + n_left,
        partial(boundary_links_into, room=links), crop.keys,
    )  # fmt: skip
    if pairs:  # the join's relabelling done by the size filter's own passes
        table = join_table(pairs, n + n_left)
        kept = _region_kernels.finish_joined_regions(lab, table, min_size)
    else:
        kept = _region_kernels.finish_regions(lab, n + n_left, min_size)
    min_bridges, bridge_angle, bridge_gap = bridges
    tests = (reach, min_bridges, _Tolerances(bridge_angle, bridge_gap))
    pairs = occluded_pairs(
        labels, points, normals.reshape(h, w, 3), has_normal, tests, kept,
        partial(bridges_into, room=links[:2]),
    )  # fmt: skip
    kept = _merged_in_place(labels, pairs, kept)
    pairs = container_pairs(labels, points, max_gap, containers, plane, count=kept)
    kept = _merged_in_place(labels, pairs, kept)
    pairs = part_pairs(labels, points, max_gap, parts, plane, count=kept)
    return labels, _merged_in_place(labels, pairs, kept)


def _merged_in_place(labels: NDArray[np.int32], pairs: list[tuple[int, int]], count: int) -> int:
    """Join the pairs of ``labels`` (1..``count``) in place; return the largest label after."""
    if not pairs:
        return count
    # renumbered 1..R' by the join; the relabelling pass also finds the largest label
    flat = labels.reshape(-1)
    largest: int = _region_kernels.relabel(flat, join_table(pairs, count), flat)
    return largest
