"""Files in, arrays out: frames, PCD and PLY point clouds, depth + colour images, intrinsics.

Every reader returns plain numpy arrays in metres (float32, NaN where the sensor gave nothing)
and uint8 RGB colour, inside small frozen dataclasses; every damaged or inconsistent file
raises :class:`~rgbd_rbf.errors.FileFormatError` naming the file. A frame of a sensor is a
:class:`Frame` (a depth image with its camera, or an organized cloud) and :func:`read_frame`
reads one from any of the files it can come in.
"""

from __future__ import annotations

from ._files import atomic_write, same_file
from ._types import Frame, PointCloud, RGBDFrame, as_frame
from .bags import BagTopics, bag_topics, read_bag_frames, read_bag_stamped
from .frame import read_frame
from .images import DEPTH_ENCODINGS, read_color, read_depth, read_rgbd
from .intrinsics import (
    INTRINSICS_PRESETS,
    KINECT_V1,
    UW_KINECT,
    CameraIntrinsics,
    read_intrinsics,
    resolve_intrinsics,
    write_intrinsics,
)
from .pcd import read_pcd, write_pcd
from .ply import read_ply, write_ply
from .tf import BagPoses, TransformBuffer
from .uw import UWCrop, read_uw_crop

__all__ = [
    "DEPTH_ENCODINGS",
    "INTRINSICS_PRESETS",
    "KINECT_V1",
    "UW_KINECT",
    "BagPoses",
    "BagTopics",
    "CameraIntrinsics",
    "Frame",
    "PointCloud",
    "RGBDFrame",
    "TransformBuffer",
    "UWCrop",
    "as_frame",
    "atomic_write",
    "bag_topics",
    "read_bag_frames",
    "read_bag_stamped",
    "read_color",
    "read_depth",
    "read_frame",
    "read_intrinsics",
    "read_pcd",
    "read_ply",
    "read_rgbd",
    "read_uw_crop",
    "resolve_intrinsics",
    "same_file",
    "write_intrinsics",
    "write_pcd",
    "write_ply",
]
