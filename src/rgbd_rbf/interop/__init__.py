"""To and from Open3D and plain numpy arrays, without making Open3D a requirement.

Open3D is imported only inside the functions that build or read Open3D objects (``pip install
open3d``); everything else here is numpy. Conventions on both sides:

* rgbd-rbf: :class:`~rgbd_rbf.io.PointCloud` ``xyz`` float32 metres (NaN = no point, organized
  ``(H, W, 3)`` or ``(N, 3)``), ``rgb`` uint8; :class:`~rgbd_rbf.io.Frame` depth float32
  metres, NaN = no reading.
* Open3D: ``geometry.PointCloud`` points float64 ``(N, 3)`` (unorganized, no NaN), colours
  float64 in ``[0, 1]``; ``geometry.RGBDImage`` depth float32 metres with 0 = no reading,
  ``camera.PinholeCameraIntrinsic``.

uint8 colour → ``c / 255`` → ``round(c × 255)`` and float32 → float64 → float32 are exact, so
round trips give back the same arrays (NaN points are dropped on the way to Open3D: its clouds
are unorganized).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import CameraIntrinsics, Frame, PointCloud

__all__ = [
    "cloud_from_numpy",
    "cloud_to_numpy",
    "frame_from_open3d",
    "frame_to_open3d",
    "from_open3d",
    "to_open3d",
]


def _open3d() -> Any:
    try:
        import open3d
    except ImportError as err:
        raise ImportError(
            "converting to/from Open3D needs Open3D: pip install open3d (or open3d-cpu)"
        ) from err
    return open3d


def cloud_to_numpy(cloud: PointCloud) -> tuple[np.ndarray, np.ndarray | None]:
    """Return the finite points of a cloud and their colours as plain arrays.

    Parameters
    ----------
    cloud : PointCloud
        Organized ``(H, W, 3)`` or not ``(N, 3)``.

    Returns
    -------
    points : (n, 3) float32, metres
        Points with three finite coordinates, in raster / file order.
    colors : (n, 3) uint8 or None

    Examples
    --------
    >>> xyz = np.array([[0, 0, 1], [np.nan, 0, 0]], dtype=np.float32)
    >>> points, colors = cloud_to_numpy(PointCloud(xyz))
    >>> points.tolist(), colors
    ([[0.0, 0.0, 1.0]], None)
    """
    xyz = cloud.xyz.reshape(-1, 3)
    keep = np.isfinite(xyz).all(axis=1)
    colors = None if cloud.rgb is None else cloud.rgb.reshape(-1, 3)[keep]
    return xyz[keep].copy(), colors


def cloud_from_numpy(points: Any, colors: Any = None) -> PointCloud:
    """Build a :class:`~rgbd_rbf.io.PointCloud` from ``(N, 3)`` or ``(H, W, 3)`` arrays.

    Parameters
    ----------
    points : array-like, (N, 3) or (H, W, 3), metres
        Cast to float32 (NaN = no point).
    colors : array-like or None
        Same leading shape + (3,): uint8, or floats in ``[0, 1]`` (scaled by 255 and rounded).

    Raises
    ------
    InputError
        Bad shapes, or float colours outside ``[0, 1]``.

    Examples
    --------
    >>> cloud = cloud_from_numpy([[0.0, 0.0, 1.0]], [[1.0, 0.5, 0.0]])
    >>> cloud.rgb.tolist()
    [[255, 128, 0]]
    """
    xyz = np.asarray(points, dtype=np.float32)
    return PointCloud(xyz, None if colors is None else _uint8_colors(colors))


def _uint8_colors(colors: Any) -> np.ndarray:
    values = np.asarray(colors)
    if values.dtype == np.uint8:
        return values
    values = values.astype(np.float64)
    if values.size and not (np.nanmin(values) >= 0.0 and np.nanmax(values) <= 1.0):
        raise InputError(
            "colors must be uint8 or floats in [0, 1] (Open3D's convention); got values in "
            f"[{np.nanmin(values)}, {np.nanmax(values)}]"
        )
    colors_u8: np.ndarray = np.rint(np.nan_to_num(values) * 255.0).astype(np.uint8)
    return colors_u8


def to_open3d(cloud: PointCloud | Any, colors: Any = None) -> Any:
    """Return an ``open3d.geometry.PointCloud`` of a cloud (or of a points array).

    Parameters
    ----------
    cloud : PointCloud or array-like (N, 3) / (H, W, 3), metres
        Points that are not finite are left out (Open3D clouds are unorganized).
    colors : array-like or None
        Colours of an array ``cloud`` (uint8 or floats in ``[0, 1]``); ignored for a
        `PointCloud`, whose ``rgb`` is used.

    Returns
    -------
    open3d.geometry.PointCloud
        Points float64, colours float64 in ``[0, 1]`` (when the cloud has colour).

    Examples
    --------
    >>> pcd = to_open3d(np.array([[0.0, 0.0, 1.0]]))  # doctest: +SKIP
    >>> np.asarray(pcd.points).tolist()  # doctest: +SKIP
    [[0.0, 0.0, 1.0]]
    """
    o3d = _open3d()
    if not isinstance(cloud, PointCloud):
        cloud = cloud_from_numpy(cloud, colors)
    points, rgb = cloud_to_numpy(cloud)
    pcd = o3d.geometry.PointCloud()
    pcd.points = o3d.utility.Vector3dVector(points.astype(np.float64))
    if rgb is not None:
        pcd.colors = o3d.utility.Vector3dVector(rgb.astype(np.float64) / 255.0)
    return pcd


def from_open3d(pcd: Any) -> PointCloud:
    """Return a :class:`~rgbd_rbf.io.PointCloud` ``(N, 3)`` of an ``open3d.geometry.PointCloud``.

    Examples
    --------
    >>> cloud = from_open3d(to_open3d(np.array([[0.0, 0.0, 1.0]])))  # doctest: +SKIP
    >>> cloud.xyz.dtype  # doctest: +SKIP
    dtype('float32')
    """
    points = np.asarray(pcd.points)
    colors = np.asarray(pcd.colors) if len(np.asarray(pcd.colors)) else None
    return cloud_from_numpy(points.reshape(-1, 3), colors)


def frame_to_open3d(frame: Frame) -> tuple[Any, Any]:
    """Return ``(open3d.geometry.RGBDImage, open3d.camera.PinholeCameraIntrinsic)`` of a frame.

    Depth stays in metres (float32, NaN → 0, Open3D's "no reading"); a frame without colour
    gets a black image. Open3D can then make its cloud with
    ``PointCloud.create_from_rgbd_image(rgbd, intrinsic)``.

    Examples
    --------
    >>> from rgbd_rbf.io import KINECT_V1
    >>> frame = Frame(np.ones((480, 640), np.float32), None, KINECT_V1)
    >>> rgbd, intrinsic = frame_to_open3d(frame)  # doctest: +SKIP
    >>> intrinsic.width  # doctest: +SKIP
    640
    """
    if frame.xyz is not None:
        raise InputError(
            "frame_to_open3d takes a depth frame (read_frame of a depth image); a cloud "
            "frame's points go to Open3D with to_open3d"
        )
    o3d = _open3d()
    depth = np.nan_to_num(frame.z, nan=0.0).astype(np.float32)
    h, w = frame.shape
    color = frame.color if frame.color is not None else np.zeros((h, w, 3), np.uint8)
    rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
        o3d.geometry.Image(np.ascontiguousarray(color)),
        o3d.geometry.Image(np.ascontiguousarray(depth)),
        depth_scale=1.0,
        depth_trunc=float(np.finfo(np.float32).max),
        convert_rgb_to_intensity=False,
    )
    cam = frame.intrinsics
    assert cam is not None  # a depth frame always has intrinsics
    intrinsic = o3d.camera.PinholeCameraIntrinsic(w, h, cam.fx, cam.fy, cam.cx, cam.cy)
    return rgbd, intrinsic


def frame_from_open3d(rgbd: Any, intrinsic: Any) -> Frame:
    """Return the depth :class:`~rgbd_rbf.io.Frame` of an Open3D RGBD image and its intrinsics.

    ``rgbd.depth`` must be float32 metres (what ``create_from_color_and_depth`` makes); 0 and
    non-finite values become NaN. ``rgbd.color`` must be 8-bit RGB (not intensity).

    Raises
    ------
    InputError
        Intensity colour, or depth that is not float metres.

    Examples
    --------
    >>> frame = frame_from_open3d(*frame_to_open3d(some_frame))  # doctest: +SKIP
    """
    depth = np.asarray(rgbd.depth)
    color = np.asarray(rgbd.color)
    if depth.dtype.kind != "f":
        raise InputError(f"rgbd.depth must be float metres; got {depth.dtype}")
    if color.ndim != 3 or color.dtype != np.uint8:
        raise InputError(
            "rgbd.color must be (H, W, 3) uint8 RGB (create the image with "
            f"convert_rgb_to_intensity=False); got {color.dtype} {color.shape}"
        )
    depth = depth.astype(np.float32, copy=True)
    depth[~np.isfinite(depth) | (depth <= 0)] = np.nan
    (fx, fy), (cx, cy) = intrinsic.get_focal_length(), intrinsic.get_principal_point()
    cam = CameraIntrinsics(fx, fy, cx, cy, int(intrinsic.width), int(intrinsic.height))
    return Frame(depth, color.copy(), cam)
