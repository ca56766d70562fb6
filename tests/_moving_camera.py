"""Test helper: a moving camera made from one real frame (z-buffered re-projection).

The real organized cloud of a frame is the world; a virtual camera with the same intrinsics
orbits a pivot on the optical axis and renders each pose by projecting every point into it,
nearest point winning each pixel (a 2×2 splat, so the rendering has no one-pixel cracks).
The poses are known exactly, and are what the recording's ``/tf`` says.
"""

from __future__ import annotations

import numpy as np

from _bag_writer import UW_K, RawFrame


def _points(depth_mm: np.ndarray, k=UW_K) -> tuple[np.ndarray, np.ndarray]:
    fx, fy, cx, cy = k
    rows, cols = np.nonzero(depth_mm)
    z = depth_mm[rows, cols].astype(np.float64) / 1000.0
    xyz = np.stack([(cols - cx) * z / fx, (rows - cy) * z / fy, z], axis=1)
    return xyz, np.stack([rows, cols], axis=1)


def orbit_pose(angle_deg: float, pivot_z: float) -> np.ndarray:
    """``cam_k2cam_0 (4, 4)``: a turn of the camera about the vertical (optical y) axis
    through the point ``(0, 0, pivot_z)`` of the first camera."""
    a = np.deg2rad(angle_deg)
    turn = np.eye(4)
    turn[[0, 0, 2, 2], [0, 2, 0, 2]] = [np.cos(a), np.sin(a), -np.sin(a), np.cos(a)]
    to_pivot, back = np.eye(4), np.eye(4)
    to_pivot[2, 3], back[2, 3] = pivot_z, -pivot_z
    return to_pivot @ turn @ back


def render(raw: RawFrame, cam2cam0: np.ndarray, k=UW_K) -> tuple[np.ndarray, np.ndarray]:
    """Depth (mm uint16) and colour of ``raw``'s cloud seen from the pose ``cam2cam0``."""
    fx, fy, cx, cy = k
    h, w = raw.depth_mm.shape
    xyz0, pix = _points(raw.depth_mm, k)
    colour = raw.rgb[pix[:, 0], pix[:, 1]]
    cam0_2cam = np.linalg.inv(cam2cam0)
    xyz = xyz0 @ cam0_2cam[:3, :3].T + cam0_2cam[:3, 3]
    front = xyz[:, 2] > 0.1
    xyz, colour = xyz[front], colour[front]
    u = np.floor(fx * xyz[:, 0] / xyz[:, 2] + cx).astype(np.int64)
    v = np.floor(fy * xyz[:, 1] / xyz[:, 2] + cy).astype(np.int64)
    z_mm = np.round(xyz[:, 2] * 1000).astype(np.int64)
    order = np.argsort(-z_mm, kind="stable")  # far first: the nearest is written last
    depth = np.zeros((h, w), np.uint16)
    rgb = np.zeros((h, w, 3), np.uint8)
    for du in (0, 1):
        for dv in (0, 1):
            uu, vv = u[order] + du, v[order] + dv
            inside = (uu >= 0) & (uu < w) & (vv >= 0) & (vv < h)
            z_new = z_mm[order][inside]
            cur = depth[vv[inside], uu[inside]].astype(np.int64)
            keep = (cur == 0) | (z_new <= cur)
            depth[vv[inside][keep], uu[inside][keep]] = z_new[keep]
            rgb[vv[inside][keep], uu[inside][keep]] = colour[order][inside][keep]
    return depth, rgb


def orbit(raw: RawFrame, n: int, step_deg: float, period_ns: int = 33_333_333, pivot_z=None):
    """``n`` rendered frames of an orbit and each camera's pose in the first camera's frame.

    ``pivot_z`` 0 turns the camera about its own centre (`render_turned`); otherwise (default:
    the median depth) it orbits that point, rendered with the z-buffer (`render`).
    """
    if pivot_z is None:  # the scene's median depth
        pivot_z = float(np.median(raw.depth_mm[raw.depth_mm > 0])) / 1000.0
    frames, poses = [], []
    for i in range(n):
        pose = orbit_pose(i * step_deg, pivot_z)
        depth, rgb = render_turned(raw, pose) if pivot_z == 0 else render(raw, pose)
        frames.append(RawFrame(raw.stamp_ns + i * period_ns, depth, rgb))
        poses.append(pose)
    return frames, poses


def render_turned(raw: RawFrame, cam2cam0: np.ndarray, k=UW_K) -> tuple[np.ndarray, np.ndarray]:
    """Like `render` for a camera turned about its own centre (no translation, no parallax):
    every pixel of the new view looks up the first view's pixel its ray hits (nearest), so the
    rendering has neither cracks nor the splat's dilation."""
    fx, fy, cx, cy = k
    h, w = raw.depth_mm.shape
    rows, cols = np.mgrid[0:h, 0:w]
    rays = np.stack([(cols - cx) / fx, (rows - cy) / fy, np.ones((h, w))], axis=-1)
    rays0 = rays @ cam2cam0[:3, :3].T  # the same rays in the first camera
    u0 = np.round(fx * rays0[..., 0] / rays0[..., 2] + cx).astype(np.int64)
    v0 = np.round(fy * rays0[..., 1] / rays0[..., 2] + cy).astype(np.int64)
    inside = (rays0[..., 2] > 0) & (u0 >= 0) & (u0 < w) & (v0 >= 0) & (v0 < h)
    z0 = np.zeros((h, w))
    z0[inside] = raw.depth_mm[v0[inside], u0[inside]] / 1000.0
    # the point at depth z0 on camera 0's ray of that pixel, seen from the new camera
    pix0 = np.stack([(u0 - cx) / fx, (v0 - cy) / fy, np.ones((h, w))], axis=-1) * z0[..., None]
    z = (pix0 @ np.linalg.inv(cam2cam0)[:3, :3].T)[..., 2]
    depth = np.where(inside & (z0 > 0), np.round(z * 1000), 0).astype(np.uint16)
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[inside] = raw.rgb[v0[inside], u0[inside]]
    return depth, rgb
