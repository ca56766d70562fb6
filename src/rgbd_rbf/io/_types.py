"""The containers that the readers return: :class:`PointCloud` and :class:`RGBDFrame`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from .intrinsics import KINECT_V1, CameraIntrinsics

__all__ = ["PointCloud", "RGBDFrame", "pack_rgb", "unpack_rgb"]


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
        NaN marks a pixel without a point.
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
        """Boolean mask, leading shape of ``xyz``: True where x, y and z are all finite."""
        return np.isfinite(self.xyz).all(axis=-1)

    @property
    def n_valid(self) -> int:
        """Number of points with finite x, y and z."""
        return int(self.valid.sum())


@dataclass(frozen=True, eq=False)
class RGBDFrame:
    """One registered depth + colour capture.

    Parameters
    ----------
    depth : (H, W) float32 array, metres
        Distance along the optical axis (z); NaN = no reading.
    color : (H, W, 3) uint8 array or None
        RGB colour registered to ``depth``.
    intrinsics : CameraIntrinsics
        Pinhole model of the depth image. When it states ``width``/``height`` they must match
        the depth image.

    Raises
    ------
    InputError
        Wrong dtype or number of dimensions, colour and depth of different sizes, or intrinsics
        of another image size.

    Examples
    --------
    >>> depth = np.full((480, 640), 1.5, dtype=np.float32)
    >>> RGBDFrame(depth, None, KINECT_V1).shape
    (480, 640)
    >>> RGBDFrame(depth, np.zeros((240, 320, 3), np.uint8), KINECT_V1)
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: RGBDFrame: colour image is (240, 320) (H, W) but depth is ...
    """

    depth: np.ndarray
    color: np.ndarray | None = None
    intrinsics: CameraIntrinsics = KINECT_V1

    def __post_init__(self) -> None:
        depth = np.asarray(self.depth)
        if depth.ndim != 2 or not np.issubdtype(depth.dtype, np.floating):
            raise InputError(
                f"RGBDFrame: depth must be a (H, W) float array in metres, "
                f"got {depth.dtype} {depth.shape}"
            )
        object.__setattr__(self, "depth", depth.astype(np.float32, copy=False))
        if self.color is not None:
            _check_color(np.asarray(self.color), depth.shape)
        if not isinstance(self.intrinsics, CameraIntrinsics):
            raise InputError(
                f"RGBDFrame: intrinsics must be a CameraIntrinsics, "
                f"got {type(self.intrinsics).__name__}"
            )
        _check_intrinsics_size(self.intrinsics, depth.shape)

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)`` of the images."""
        return (int(self.depth.shape[0]), int(self.depth.shape[1]))


def _check_color(color: np.ndarray, depth_shape: tuple[int, ...]) -> None:
    if color.ndim != 3 or color.shape[2] != 3 or color.dtype != np.uint8:
        raise InputError(
            f"RGBDFrame: color must be (H, W, 3) uint8 RGB, got {color.dtype} {color.shape}"
        )
    if color.shape[:2] != depth_shape:
        raise InputError(
            f"RGBDFrame: colour image is {color.shape[:2]} (H, W) but depth is {depth_shape}; "
            "they must be registered images of the same size"
        )


def _check_intrinsics_size(cam: CameraIntrinsics, depth_shape: tuple[int, ...]) -> None:
    size = (cam.height, cam.width)
    if (cam.width is not None and cam.width != depth_shape[1]) or (
        cam.height is not None and cam.height != depth_shape[0]
    ):
        raise InputError(
            f"RGBDFrame: intrinsics are for (H, W) = {size} but depth is {depth_shape}; "
            "pass the intrinsics of this camera (or width=None, height=None)"
        )
