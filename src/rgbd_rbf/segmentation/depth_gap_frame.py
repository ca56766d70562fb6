"""A whole frame segmented with the defaults a user should get, once or frame after frame.

`segment_frame` removes the support plane (`remove_support_plane`) and labels the depth-gap
regions of what is left (`segment_points`); `FrameBuffers` does the same into arrays
preallocated once for a stream.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from time import perf_counter

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation._components import label_components, label_components_ordered
from rgbd_rbf.segmentation._masks import finite_into
from rgbd_rbf.segmentation._ransac import DEFAULTS
from rgbd_rbf.segmentation.planes import PlaneFit, _remove_plane_into
from rgbd_rbf.segmentation.regions import _check_cloud, _check_options

__all__ = ["FrameBuffers", "FrameSegmentation", "segment_frame"]

# the defaults of `segment_frame` and `FrameBuffers.segment`, chosen on the mOSD learn frames
# (see `segment_frame`)
MAX_GAP = 0.01
PLANE_DISTANCE = 0.01
MIN_SIZE = 200


@dataclass(frozen=True)
class FrameSegmentation:
    """What `segment_frame` found.

    Attributes
    ----------
    labels : (H, W) int32
        0 = no region (no point, plane, or region outside the size limits); regions 1..R in
        raster order of their first pixel.
    plane : PlaneFit or None
        The support plane removed, or None (not asked, or none found).
    valid : (H, W) bool
        The pixels that were segmented (finite and off the plane).

    Examples
    --------
    >>> xyz = np.zeros((3, 3, 3), np.float32); xyz[..., 2] = 1.0
    >>> found = segment_frame(xyz, remove_plane=False, min_size=1)
    >>> int(found.labels.max()), found.plane, bool(found.valid.all())
    (1, None, True)
    """

    labels: np.ndarray
    plane: PlaneFit | None
    valid: np.ndarray


def segment_frame(
    xyz: ArrayLike,
    *,
    max_gap: float = MAX_GAP,
    remove_plane: bool = True,
    plane_distance: float = PLANE_DISTANCE,
    min_size: int = MIN_SIZE,
    max_size: int | None = None,
    connectivity: int = 4,
    mode: str = "euclidean",
    previous_plane: PlaneFit | None = None,
    random_state: int | np.random.Generator | None = 0,
) -> FrameSegmentation:
    """Segment a whole organized frame into candidate objects with sensible defaults.

    Support-plane removal (`remove_support_plane`, points on or below the plane), then
    `segment_points` on what is left. The defaults were chosen on the 29 mOSD *learn* frames
    (Kinect-class, objects 0.5–1.5 m away; max_gap 0.005–0.02 m, plane distance
    0.0075–0.02 m tried): max_gap 0.01–0.015 m matched the most objects (63 of 76 at
    IoU ≥ 0.8); the figures on the *test* frames are in `tests/evaluation`.

    Parameters
    ----------
    xyz : (H, W, 3) float, metres, camera frame
        Organized cloud; NaN = no point.
    max_gap : float, default 0.01
        Largest 3-D gap between grid neighbours inside one region, metres.
    remove_plane : bool, default True
        Remove the dominant plane first; when no dominant plane exists, nothing is removed.
    plane_distance : float, default 0.01
        Half-width of the plane's inlier band, metres. On the mOSD learn frames 0.0075 m
        matched the same objects (mean best IoU 0.901 vs 0.893: fewer object-bottom pixels
        lost) but left more table remnants; 0.01 m keeps a margin for noisier depth at range.
    min_size : int, default 200
        Regions with fewer pixels are dropped (flying pixels, plane remnants, edges); the
        smallest mOSD object has 879 points.
    max_size : int, optional
        Regions with more pixels are dropped (walls).
    connectivity, mode
        As in `segment_points`.
    previous_plane : PlaneFit, optional
        The previous frame's plane on a stream, reused while it still fits.
    random_state : int, Generator or None, default 0
        Seed of the RANSAC.

    Returns
    -------
    FrameSegmentation

    Examples
    --------
    >>> xyz = np.zeros((40, 40, 3), np.float32)
    >>> xyz[..., 0], xyz[..., 1] = np.meshgrid(np.linspace(-1, 1, 40), np.linspace(-1, 1, 40))
    >>> xyz[..., 2] = 1.0  # a wall-like plane ...
    >>> xyz[5:20, 5:20, 2] = 0.8  # ... and a box in front of it
    >>> xyz[5:20, 5:20, :2] *= 0.8 / 1.0  # (same rays, closer)
    >>> result = segment_frame(xyz, max_gap=0.05, min_size=10)
    >>> int(result.labels.max()), int((result.labels == 1).sum())
    (1, 225)
    """
    points, _ = _check_cloud(xyz, None)
    buffers = FrameBuffers(points.shape[:2])
    _, plane, _ = buffers.segment(
        points,
        max_gap=max_gap,
        remove_plane=remove_plane,
        plane_distance=plane_distance,
        min_size=min_size,
        max_size=max_size,
        connectivity=connectivity,
        mode=mode,
        previous_plane=previous_plane,
        random_state=random_state,
    )
    return FrameSegmentation(buffers.labels, plane, buffers.valid)


class FrameBuffers:
    """Preallocated per-pixel arrays for segmenting frames of one size, reused frame after frame.

    A stream makes one and calls `segment` on every frame: no allocation proportional to the
    pixels happens after construction. The arrays are overwritten by each call: copy what must
    outlive the next frame.

    Parameters
    ----------
    shape : (int, int)
        ``(H, W)`` of the frames.

    Attributes
    ----------
    labels : (H, W) int32
        The last frame's regions (as `segment_frame`).
    valid : (H, W) bool
        Pixels that were segmented (finite, off the plane).
    inliers : (H, W) bool
        The last plane's inlier pixels (``PlaneFit.inliers`` is this array).
    timings : dict of str to float
        Seconds of the last call's stages ``"plane"`` and ``"segmentation"``.

    Examples
    --------
    >>> xyz = np.zeros((4, 4, 3), np.float32); xyz[..., 2] = 1.0
    >>> buffers = FrameBuffers((4, 4))
    >>> buffers.segment(xyz, remove_plane=False, min_size=1)[0]
    1
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.labels = np.empty(self.shape, dtype=np.int32)
        self.valid = np.empty(self.shape, dtype=np.bool_)
        self.inliers = np.empty(self.shape, dtype=np.bool_)
        self.parent = np.empty(self.shape[0] * self.shape[1] + 1, dtype=np.int32)
        self.starts = np.zeros(1, dtype=np.int64)
        self.timings: dict[str, float] = {}

    def segment(
        self,
        points: NDArray[np.float32],
        *,
        max_gap: float = MAX_GAP,
        remove_plane: bool = True,
        plane_distance: float = PLANE_DISTANCE,
        min_size: int = MIN_SIZE,
        max_size: int | None = None,
        connectivity: int = 4,
        mode: str = "euclidean",
        previous_plane: PlaneFit | None = None,
        random_state: int | np.random.Generator | None = 0,
        order: np.ndarray | None = None,
    ) -> tuple[int, PlaneFit | None, bool]:
        """Segment checked ``(H, W, 3)`` float32 C-contiguous points into the buffers.

        Options as in `segment_frame`. Returns ``(R, plane or None, previous plane reused)``.
        With ``order`` (an int64 buffer of H·W slots) the labelled pixels are also sorted by
        region into it, in the same pass, and ``self.starts`` (R + 1,) delimits the regions.

        Examples
        --------
        >>> xyz = np.zeros((4, 4, 3), np.float32); xyz[..., 2] = 1.0
        >>> buffers, order = FrameBuffers((4, 4)), np.empty(16, np.int64)
        >>> buffers.segment(xyz, remove_plane=False, min_size=1, order=order)
        (1, None, False)
        >>> buffers.starts.tolist(), order[:3].tolist()
        ([0, 16], [0, 1, 2])
        """
        if points.shape[:2] != self.shape:
            raise InputError(f"frame is {points.shape[:2]} but the buffers are for {self.shape}")
        gap, depth_only, eight, lo, hi = _check_options(
            max_gap, connectivity, min_size, max_size, mode
        )
        t0 = perf_counter()
        plane, reused = None, False
        if remove_plane:
            plane, reused = _remove_plane_into(
                points,
                self.valid,
                self.inliers,
                settings=replace(DEFAULTS, distance=plane_distance),
                remove_below=True,
                previous_plane=previous_plane,
                require_plane=False,
                rng=np.random.default_rng(random_state),
            )
        else:
            finite_into(points, self.valid, self.inliers)
        t1 = perf_counter()
        args = (points, self.valid, True, gap, depth_only, eight, lo, hi, self.labels, self.parent)
        if order is None:
            n = label_components(*args)
        else:
            self.starts = label_components_ordered(*args, order)
            n = len(self.starts) - 1
        self.timings = {"plane": t1 - t0, "segmentation": perf_counter() - t1}
        return int(n), plane, reused
