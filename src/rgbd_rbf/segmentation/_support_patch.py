"""A further support's plane from its largest patch (private, used by `supports`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._support_buffers import SupportBuffers
from rgbd_rbf.segmentation._support_kernels import (
    band_touching,
    gather_centred,
    largest_patch,
    set_between,
)

__all__ = ["patch_plane", "refit_patch", "refit_patch_into"]


def patch_plane(
    points: NDArray[np.float32],
    valid: NDArray[np.bool_],
    near: NDArray[np.int64],
    distance: float,
    up: NDArray[np.float64],
    max_tilt: float,
    buffers: SupportBuffers,
    out: NDArray[np.bool_],
) -> tuple[NDArray[np.float64] | None, float, NDArray[np.bool_], NDArray[np.bool_]]:
    """Refit the largest patch of ``near``: (normal, offset, the support's pixels, patch).

    ``near`` (M,) ascending flat pixels, all with a point (M ≥ 1: a height window holds
    area); the walks use ``buffers``' scratch, the patch is ``buffers.patch`` (its pixels
    listed in ``buffers.patch_index``, their points widened in ``buffers.normals64``) and the
    support's pixels are written to ``out`` (H, W) bool. ``normal`` is None when the refit
    tilts past ``max_tilt`` (then the pixels are the patch's, so the caller moves on).
    """
    flat = points.reshape(-1)
    width = valid.shape[1]
    gap = np.float32(distance)
    queue, members, patch = buffers.queue, buffers.members, buffers.patch
    members[near] = True
    start, size = largest_patch(flat, members, near, width, gap, queue)  # clears them again
    patch.fill(False)
    walked = queue[start : start + size]
    patch[walked] = True  # the walk reaches each pixel once
    # raster order, as a boolean index gives (no sort): np.flatnonzero(patch), kept, over
    # the walk's span only
    patch_idx = buffers.patch_index[:size]
    set_between(patch, int(walked.min()), int(walked.max()) + 1, patch_idx)
    normal, offset = refit_patch_into(points.reshape(-1, 3), patch_idx, buffers.normals64[:size])
    if float(normal @ up) < np.cos(np.radians(max_tilt)):
        return None, 0.0, patch.reshape(valid.shape), patch.reshape(valid.shape)
    # the connected part of the plane's band that holds most of the patch
    vf = valid.ravel()
    start, size = band_touching(
        flat, vf, normal, offset, distance, patch, patch_idx, width, gap, queue, buffers.seen
    )
    support = buffers.support
    support.fill(False)
    support[queue[start : start + size]] = True
    pixels = out.reshape(-1)
    np.logical_or(support, patch, out=pixels)
    np.logical_and(pixels, vf, out=pixels)
    return normal, offset, out, patch.reshape(valid.shape)


def refit_patch(patch_points: NDArray[np.float32]) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane through points, oriented with the camera on the positive side."""
    pts = patch_points.astype(np.float64)
    centroid = pts.mean(axis=0)
    normal = np.linalg.svd(pts - centroid, full_matrices=False)[2][-1]
    offset = float(-normal @ centroid)
    if offset < 0:
        normal, offset = -normal, -offset
    return normal, offset


def refit_patch_into(
    flat: NDArray[np.float32], idx: NDArray[np.int64], room: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float]:
    """`refit_patch` of ``flat[idx]`` ((N, 3) float32 points, (M,) pixels, M ≥ 1), in ``room``.

    ``room`` (M, 3) float64 receives the points' offsets from their centroid: the same
    arithmetic as `refit_patch` (the widening, numpy's mean and subtraction, in one
    compiled gather, `gather_centred`), with no copy of the points made.
    """
    centroid = np.empty(3)
    gather_centred(flat, idx, room, centroid)
    normal = np.linalg.svd(room, full_matrices=False)[2][-1]
    offset = float(-normal @ centroid)
    if offset < 0:
        normal, offset = -normal, -offset
    return normal, offset
