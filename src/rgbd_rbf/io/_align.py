"""Colour registered to depth through a recording's extrinsics (depth camera → colour camera).

A RealSense (or any RGB-D rig with two cameras) records colour from its own camera: the same
scene point lands on different pixels of the two images. For each depth pixel the point is
back-projected with the depth intrinsics, moved into the colour camera (``p_color = R @ p_depth
+ t``), projected with the colour intrinsics and given the colour of that pixel — unless another
depth pixel lands there nearer to the colour camera (it hides this one: z-buffer, 1 cm slack).
Depth pixels with no colour (outside the colour image, hidden, or no depth) get black.
"""

from __future__ import annotations

import numpy as np

from .intrinsics import CameraIntrinsics

__all__ = ["align_color_to_depth"]

_OCCLUSION_SLACK = 0.01  # metres: a depth pixel this much behind the nearest one is hidden


def _project(points: np.ndarray, cam: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    z = points[:, 2]
    u = np.round(cam.fx * points[:, 0] / z + cam.cx).astype(np.int64)
    v = np.round(cam.fy * points[:, 1] / z + cam.cy).astype(np.int64)
    return u, v


def align_color_to_depth(
    depth: np.ndarray,
    depth_cam: CameraIntrinsics,
    color: np.ndarray,
    color_cam: CameraIntrinsics,
    depth2color: np.ndarray,
) -> np.ndarray:
    """Return the colour image resampled on the depth pixels, ``(H, W, 3)`` uint8 (depth's size).

    Parameters
    ----------
    depth : (H, W) float32, metres, NaN = no reading
    depth_cam, color_cam : CameraIntrinsics
        Of the depth and the colour image (no distortion).
    color : (h, w, 3) uint8 RGB
    depth2color : (4, 4) float
        ``p_color = depth2color @ p_depth`` (metres).

    Examples
    --------
    >>> cam = CameraIntrinsics(100.0, 100.0, 1.0, 1.0)
    >>> depth = np.full((3, 3), 1.0, np.float32)
    >>> color = np.arange(27, dtype=np.uint8).reshape(3, 3, 3)
    >>> bool((align_color_to_depth(depth, cam, color, cam, np.eye(4)) == color).all())
    True
    """
    h, w = depth.shape
    rows, cols = np.nonzero(np.isfinite(depth) & (depth > 0))
    z = depth[rows, cols].astype(np.float64)
    points = np.stack([(cols - depth_cam.cx) * z / depth_cam.fx,
                       (rows - depth_cam.cy) * z / depth_cam.fy, z], axis=1)  # fmt: skip
    in_color = points @ depth2color[:3, :3].T + depth2color[:3, 3]
    u, v = _project(in_color, color_cam)
    ch, cw = color.shape[:2]
    seen = (in_color[:, 2] > 0) & (u >= 0) & (u < cw) & (v >= 0) & (v < ch)
    flat = v[seen] * cw + u[seen]
    nearest = np.full(ch * cw, np.inf)
    np.minimum.at(nearest, flat, in_color[seen, 2])
    visible = in_color[seen, 2] <= nearest[flat] + _OCCLUSION_SLACK
    out = np.zeros((h, w, 3), np.uint8)
    keep_rows, keep_cols = rows[seen][visible], cols[seen][visible]
    out[keep_rows, keep_cols] = color.reshape(-1, 3)[flat[visible]]
    return out
