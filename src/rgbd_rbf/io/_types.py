"""The containers that the readers return: :class:`PointCloud` and :class:`Frame`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .intrinsics import KINECT_V1, CameraIntrinsics

__all__ = [
    "Frame",
    "PointCloud",
    "RGBDFrame",
    "as_frame",
    "origin_as_missing",
    "pack_rgb",
    "unpack_rgb",
]


def origin_as_missing(xyz: np.ndarray) -> np.ndarray:
    """Mark the points of an organized cloud that lie exactly at (0, 0, 0) as NaN, in place.

    The readers of organized clouds call it on the arrays they have just made. Drivers that
    write no NaN (librealsense's point cloud, some exporters) put a pixel without a reading at
    the camera centre, where no surface is ever seen: kept as points, such pixels would form
    one region at the origin, and a frame of them would not be blank.

    Parameters
    ----------
    xyz : (H, W, 3) float array, metres
        Written in place.

    Returns
    -------
    (H, W, 3) float array
        ``xyz`` itself.

    Examples
    --------
    >>> xyz = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]], np.float32)
    >>> origin_as_missing(xyz).tolist()
    [[[nan, nan, nan], [0.0, 0.0, 1.0]]]
    """
    xyz[(xyz == 0).all(axis=-1)] = np.nan
    return xyz


def unpack_rgb(packed: np.ndarray) -> np.ndarray:
    """Split PCL's packed colour ``0x00RRGGBB`` into ``(..., 3)`` uint8 R, G, B.

    Parameters
    ----------
    packed : (...) uint32, int32 or float32 array
        Packed colours. A float32 ``rgb`` field is reinterpreted bit for bit, as PCL stores it.

    Examples
    --------
    >>> unpack_rgb(np.array([0x00FF8001], dtype=np.uint32)).tolist()
    [[255, 128, 1]]
    """
    bits = np.ascontiguousarray(packed)
    if bits.dtype.itemsize != 4:
        raise InputError(f"unpack_rgb: expected 4-byte packed colours, got dtype {bits.dtype}")
    bits = bits.view(np.uint32)
    rgb = np.empty((*bits.shape, 3), dtype=np.uint8)
    rgb[..., 0] = (bits >> 16) & 255
    rgb[..., 1] = (bits >> 8) & 255
    rgb[..., 2] = bits & 255
    return rgb


def pack_rgb(rgb: np.ndarray) -> np.ndarray:
    """Pack ``(..., 3)`` uint8 colours into PCL's uint32 ``0x00RRGGBB`` (inverse of unpack).

    Examples
    --------
    >>> hex(int(pack_rgb(np.array([255, 128, 1], dtype=np.uint8))))
    '0xff8001'
    """
    c = np.asarray(rgb).astype(np.uint32)
    return (c[..., 0] << 16) | (c[..., 1] << 8) | c[..., 2]


@dataclass(frozen=True, eq=False)
class PointCloud:
    """A point cloud as read from a PCD or PLY file.

    Parameters
    ----------
    xyz : (H, W, 3) or (N, 3) float32 array, metres
        Points; organized clouds keep the sensor's pixel grid (row ``v``, column ``u``).
        NaN marks a pixel without a point (the readers of organized clouds also turn a point
        at exactly (0, 0, 0) into NaN: `origin_as_missing`).
    rgb : same leading shape + (3,) uint8 array, or None
        Colour of each point (also where ``xyz`` is NaN when the file stores it).
    fields : dict of str to ndarray
        Every field of the file by name, in the file's dtype, with the same leading shape as
        ``xyz`` (a field with ``COUNT`` > 1 has one more, trailing axis). Padding fields
        (``_``) are left out.
    viewpoint : (7,) float64 array or None
        PCD ``VIEWPOINT`` (tx ty tz qw qx qy qz), when the file has one.

    Examples
    --------
    >>> xyz = np.array([[0.0, 0.0, 1.0], [np.nan, np.nan, np.nan]], dtype=np.float32)
    >>> cloud = PointCloud(xyz)
    >>> cloud.is_organized, cloud.width, cloud.height, cloud.n_valid
    (False, 2, 1, 1)
    """

    xyz: np.ndarray
    rgb: np.ndarray | None = None
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    viewpoint: np.ndarray | None = None

    def __post_init__(self) -> None:
        xyz = np.asarray(self.xyz)
        if xyz.ndim not in (2, 3) or xyz.shape[-1] != 3:
            raise InputError(f"PointCloud: xyz must be (N, 3) or (H, W, 3), got shape {xyz.shape}")
        object.__setattr__(self, "xyz", xyz.astype(np.float32, copy=False))
        lead = xyz.shape[:-1]
        if self.rgb is not None:
            rgb = np.asarray(self.rgb)
            if rgb.shape != (*lead, 3) or rgb.dtype != np.uint8:
                raise InputError(
                    f"PointCloud: rgb must be uint8 of shape {(*lead, 3)} like xyz, "
                    f"got {rgb.dtype} {rgb.shape}"
                )
        for name, values in self.fields.items():
            if np.shape(values)[: len(lead)] != lead:
                raise InputError(
                    f"PointCloud: field {name!r} has shape {np.shape(values)}, expected the "
                    f"leading shape {lead} of xyz"
                )

    @property
    def is_organized(self) -> bool:
        """True for a cloud on a pixel grid, ``xyz`` of shape ``(H, W, 3)``."""
        return self.xyz.ndim == 3

    @property
    def height(self) -> int:
        """Rows of the grid (1 for an unorganized cloud, as in PCD)."""
        return int(self.xyz.shape[0]) if self.is_organized else 1

    @property
    def width(self) -> int:
        """Columns of the grid, or the number of points of an unorganized cloud."""
        return int(self.xyz.shape[1]) if self.is_organized else int(self.xyz.shape[0])

    @property
    def n_points(self) -> int:
        """Points stored, valid or not (``width × height``)."""
        return self.width * self.height

    @property
    def valid(self) -> np.ndarray:
        """Boolean mask, leading shape of ``xyz``: True where x, y and z are all finite.

        Examples
        --------
        >>> PointCloud(np.array([[0, 0, 1], [0, np.nan, 1]], np.float32)).valid.tolist()
        [True, False]
        """
        finite: np.ndarray = np.isfinite(self.xyz).all(axis=-1)
        return finite

    @property
    def n_valid(self) -> int:
        """Number of points with finite x, y and z."""
        return int(self.valid.sum())


@dataclass(frozen=True, eq=False)
class Frame:
    """One organized RGB-D frame: a depth image with its camera, or an organized cloud.

    Both kinds of frame the sensors give are this one type; ``xyz`` tells them apart:

    * a **depth frame** (``Frame(depth, color, intrinsics)``, what :func:`read_frame` makes of a
      depth image and :func:`read_bag_frames` of a recording) holds ``depth`` and
      ``intrinsics``; ``xyz`` is None and the pipeline back-projects the depth when it needs
      points (into a reused buffer on a stream);
    * a **cloud frame** (``Frame(xyz=..., color=...)`` or :meth:`from_cloud`, what
      :func:`read_frame` makes of an organized PCD/PLY) holds ``xyz``; ``depth`` is None
      (its z channel is :attr:`z`) and ``intrinsics`` is the camera it came from when known.

    ``RGBDFrame`` is another name of this type (the one it had before point-cloud frames
    joined it).

    Parameters
    ----------
    depth : (H, W) float array, metres, or None
        Distance along the optical axis (z); NaN = no reading. Stored as float32.
    color : (H, W, 3) uint8 array or None
        RGB colour registered to the depth image (or to the cloud's pixel grid).
    intrinsics : CameraIntrinsics or None
        Pinhole model of the depth image; None gives a depth frame :data:`KINECT_V1` (the
        default camera everywhere in the package). When it states ``width``/``height`` they
        must match the image.
    xyz : (H, W, 3) float array, metres, or None (keyword only)
        The points of a cloud frame on the sensor's pixel grid (row ``v``, column ``u``),
        camera frame (x right, y down, z forward), NaN = no point. Stored as float32.

    Raises
    ------
    InputError
        Neither or both of ``depth`` and ``xyz``; wrong dtype or number of dimensions (an
        unorganized cloud is one object, not a frame); colour and depth of different sizes; or
        intrinsics of another image size.

    Examples
    --------
    >>> depth = np.full((480, 640), 1.5, dtype=np.float32)
    >>> Frame(depth, None, KINECT_V1).shape
    (480, 640)
    >>> cloud = Frame(xyz=np.zeros((2, 3, 3), np.float32))
    >>> cloud.shape, cloud.depth is None, cloud.z.shape
    ((2, 3), True, (2, 3))
    >>> Frame(depth, np.zeros((240, 320, 3), np.uint8), KINECT_V1)
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: Frame: colour image is (240, 320) (H, W) but depth is ...
    """

    depth: np.ndarray | None = None
    color: np.ndarray | None = None
    intrinsics: CameraIntrinsics | None = None
    xyz: np.ndarray | None = field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        if (self.depth is None) == (self.xyz is None):
            raise InputError(
                "Frame: give either depth (a depth image, with its intrinsics) or xyz (an "
                "organized cloud), not " + ("both" if self.xyz is not None else "neither")
            )
        shape = self._check_depth() if self.xyz is None else self._check_xyz()
        if self.color is not None:
            _check_color(np.asarray(self.color), shape)
        if self.intrinsics is not None:
            if not isinstance(self.intrinsics, CameraIntrinsics):
                raise InputError(
                    f"Frame: intrinsics must be a CameraIntrinsics, "
                    f"got {type(self.intrinsics).__name__}"
                )
            _check_intrinsics_size(self.intrinsics, shape)

    def _check_depth(self) -> tuple[int, ...]:
        depth = np.asarray(self.depth)
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise InputError(
                f"Frame: depth must be a (H, W) float array in metres, "
                f"got {depth.dtype} {depth.shape}"
            )
        object.__setattr__(self, "depth", depth.astype(np.float32, copy=False))
        if self.intrinsics is None:
            object.__setattr__(self, "intrinsics", KINECT_V1)
        return depth.shape

    def _check_xyz(self) -> tuple[int, ...]:
        xyz = np.asarray(self.xyz)
        if xyz.ndim != 3 or xyz.shape[-1] != 3:
            raise InputError(
                f"segmentation needs an organized cloud (H, W, 3); got points of shape "
                f"{xyz.shape} (an unorganized cloud is one object: classify it directly)"
            )
        object.__setattr__(self, "xyz", xyz.astype(np.float32, copy=False))
        return xyz.shape[:2]

    @classmethod
    def from_cloud(cls, cloud: PointCloud, intrinsics: CameraIntrinsics | None = None) -> Frame:
        """Return the cloud frame of an organized :class:`PointCloud` (its points and colour).

        The arrays are shared, not copied. ``intrinsics`` records the camera, when known.

        Raises
        ------
        InputError
            The cloud is not organized (an ``(N, 3)`` cloud is one object, not a frame).

        Examples
        --------
        >>> cloud = PointCloud(np.zeros((4, 6, 3), np.float32), np.zeros((4, 6, 3), np.uint8))
        >>> Frame.from_cloud(cloud).shape
        (4, 6)
        >>> Frame.from_cloud(PointCloud(np.zeros((5, 3), np.float32)))
        Traceback (most recent call last):
        ...
        rgbd_rbf.errors.InputError: segmentation needs an organized cloud (H, W, 3); ...
        """
        return cls(color=cloud.rgb, intrinsics=intrinsics, xyz=cloud.xyz)

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the frame's pixel grid.

        Examples
        --------
        >>> Frame(xyz=np.ones((2, 5, 3), np.float32)).shape
        (2, 5)
        """
        grid = self.depth if self.xyz is None else self.xyz
        assert grid is not None  # one of the two, checked on construction
        return (int(grid.shape[0]), int(grid.shape[1]))

    @property
    def z(self) -> np.ndarray:
        """``(H, W)`` float32 metres along the optical axis: the depth image or the cloud's z.

        NaN where there is no reading. For a cloud frame, a view of ``xyz``.

        Examples
        --------
        >>> Frame(xyz=np.full((1, 2, 3), 2.0, np.float32)).z.tolist()
        [[2.0, 2.0]]
        """
        if self.xyz is not None:
            return self.xyz[..., 2]
        assert self.depth is not None  # one of the two, checked on construction
        return self.depth


RGBDFrame = Frame
"""The name :class:`Frame` had when it held depth frames only (kept: same type)."""


def as_frame(frame: Frame | PointCloud) -> Frame:
    """Return ``frame`` as a :class:`Frame`: a Frame as it is, an organized PointCloud wrapped.

    The boundary check of every stage that takes a frame (``recognize``, ``segment``,
    ``run_stream``, ``watch``, the viewer): what :func:`read_pcd` returns is accepted too.

    Raises
    ------
    InputError
        ``frame`` is neither, or the cloud is not organized.

    Examples
    --------
    >>> as_frame(PointCloud(np.zeros((2, 2, 3), np.float32))).shape
    (2, 2)
    >>> as_frame(np.zeros((2, 2, 3)))
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: a frame must be a Frame (read_frame), an organized PointCloud ...
    """
    if isinstance(frame, Frame):
        return frame
    if isinstance(frame, PointCloud):
        return Frame.from_cloud(frame)
    raise InputError(
        "a frame must be a Frame (read_frame), an organized PointCloud (read_pcd) or an "
        f"RGBDFrame (read_rgbd); got {type(frame).__name__}"
    )


def _check_color(color: np.ndarray, depth_shape: tuple[int, ...]) -> None:
    if color.ndim != 3 or color.shape[2] != 3 or color.dtype != np.uint8:
        raise InputError(
            f"Frame: color must be (H, W, 3) uint8 RGB, got {color.dtype} {color.shape}"
        )
    if color.shape[:2] != depth_shape:
        raise InputError(
            f"Frame: colour image is {color.shape[:2]} (H, W) but depth is {depth_shape}; "
            "they must be registered images of the same size"
        )


def _check_intrinsics_size(cam: CameraIntrinsics, depth_shape: tuple[int, ...]) -> None:
    size = (cam.height, cam.width)
    if (cam.width is not None and cam.width != depth_shape[1]) or (
        cam.height is not None and cam.height != depth_shape[0]
    ):
        raise InputError(
            f"Frame: intrinsics are for (H, W) = {size} but depth is {depth_shape}; "
            "pass the intrinsics of this camera (or width=None, height=None)"
        )
