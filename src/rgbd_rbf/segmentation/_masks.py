"""The full-frame passes of plane removal: one compiled loop over the points each.

Private to `rgbd_rbf.segmentation` (the public side is `remove_support_plane`,
`plane_inliers` and `FrameBuffers`): these write caller-owned buffers, so that a stream
allocates nothing per frame. Arithmetic is float32, with no NaN shortcuts (no fastmath).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["finite_into", "plane_masks", "signed_distance32"]


def plane_masks(
    pts: NDArray[np.float32],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    remove_below: bool,
    inliers: NDArray[np.bool_],
    keep: NDArray[np.bool_],
    removed: NDArray[np.bool_] | None = None,
) -> tuple[int, int]:
    """Fill the plane's inlier mask and the off-plane mask in one pass; return the counts.

    ``inliers``: finite points with ``|s| ≤ distance``; ``keep``: finite points with
    ``s > distance`` (and ``s < −distance`` when not ``remove_below``), ``s`` the signed
    distance in float32. Both have the leading shape of ``pts`` and are written in place;
    so is ``removed`` when given: the finite points not kept (the same pass, so that the
    points are not read again for it).

    Returns
    -------
    (n_finite, n_inliers) : (int, int)

    Examples
    --------
    >>> pts = np.array([[0, 0, 1.0], [0, 0, 0.5], [np.nan] * 3], np.float32)
    >>> inl, keep = np.empty(3, bool), np.empty(3, bool)
    >>> plane_masks(pts, np.array([0, 0, -1.0]), 1.0, 0.01, True, inl, keep)
    (2, 1)
    >>> inl.tolist(), keep.tolist()
    ([True, False, False], [False, True, False])
    """
    n32 = np.asarray(normal, dtype=np.float32)
    n_finite, n_in = _plane_masks_kernel(
        pts.reshape(-1),
        n32,
        np.float32(offset),
        np.float32(distance),
        remove_below,
        inliers.reshape(-1),
        keep.reshape(-1),
        keep.reshape(-1) if removed is None else removed.reshape(-1),  # not written if None
        removed is not None,
    )
    return int(n_finite), int(n_in)


@kernel("f4[::1], f4[::1], f4, f4, b1, b1[::1], b1[::1], b1[::1], b1")
def _plane_masks_kernel(
    flat: NDArray[np.float32],
    normal: NDArray[np.float32],
    offset: np.float32,
    distance: np.float32,
    remove_below: bool,
    inliers: NDArray[np.bool_],
    keep: NDArray[np.bool_],
    removed: NDArray[np.bool_],
    with_removed: bool,
) -> tuple[int, int]:
    """Run the full pass of plane removal: float32 arithmetic, no NaN shortcuts (no fastmath).

    ``removed`` is written only ``with_removed`` (else it may be any array of the size).
    """
    a, b, c = normal[0], normal[1], normal[2]
    n_finite = 0
    n_in = 0
    for i in range(inliers.size):
        x, y, z = flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            inliers[i] = False
            keep[i] = False
            if with_removed:
                removed[i] = False
            continue
        n_finite += 1
        s = a * x + b * y + c * z + offset
        on = abs(s) <= distance
        inliers[i] = on
        n_in += on
        kept = s > distance or (not remove_below and s < -distance)
        keep[i] = kept
        if with_removed:
            removed[i] = not kept
    return n_finite, n_in


def signed_distance32(
    points: NDArray[np.number], normal: NDArray[np.floating], offset: float
) -> NDArray[np.float32]:
    """Compute ``normal · p + offset`` in float32 for ``(..., 3)`` points in one compiled pass.

    NaN points give NaN. ``points @ normal`` in numpy costs several times more on a VGA
    frame (strided (N, 3) × (3,) product).

    Examples
    --------
    >>> signed_distance32(np.array([[0.0, 0.0, 2.0]], np.float32), np.array([0, 0, -1.0]), 1.0)
    array([-1.], dtype=float32)
    """
    pts = np.ascontiguousarray(points, dtype=np.float32)
    n32 = np.asarray(normal, dtype=np.float32)
    out = np.empty(pts.shape[:-1], dtype=np.float32)
    _signed_distance_kernel(pts.reshape(-1), n32, np.float32(offset), out.reshape(-1))
    return out


@kernel("f4[::1], f4[::1], f4, f4[::1]")
def _signed_distance_kernel(
    flat: NDArray[np.float32],
    normal: NDArray[np.float32],
    offset: np.float32,
    out: NDArray[np.float32],
) -> None:
    """``out[i] = normal · flat[3i : 3i + 3] + offset`` in float32."""
    a, b, c = normal[0], normal[1], normal[2]
    for i in range(out.size):
        out[i] = a * flat[3 * i] + b * flat[3 * i + 1] + c * flat[3 * i + 2] + offset


def finite_into(points: NDArray[np.float32], finite: np.ndarray, scratch: np.ndarray) -> None:
    """``finite`` ← points with three finite coordinates (``scratch`` is overwritten).

    Examples
    --------
    >>> finite, scratch = np.empty(2, bool), np.empty(2, bool)
    >>> finite_into(np.array([[0, 0, 1.0], [np.nan] * 3], np.float32), finite, scratch)
    >>> finite.tolist()
    [True, False]
    """
    # the plane 0·p + 1 = 0 is at infinity: every finite point is off it, on the camera side
    plane_masks(points, np.zeros(3), 1.0, 0.0, True, scratch, finite)
