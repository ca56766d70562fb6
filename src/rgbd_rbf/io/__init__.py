"""Files in, arrays out: PCD and PLY point clouds, depth + colour images, intrinsics.

Every reader returns plain numpy arrays in metres (float32, NaN where the sensor gave nothing)
and uint8 RGB colour, inside small frozen dataclasses; every damaged or inconsistent file
raises :class:`~rgbd_rbf.errors.FileFormatError` naming the file.
"""

from __future__ import annotations

from ._types import PointCloud, RGBDFrame
from .bags import BagTopics, bag_topics, read_bag_frames
from .images import DEPTH_ENCODINGS, read_color, read_depth, read_rgbd
from .intrinsics import KINECT_V1, CameraIntrinsics, read_intrinsics, write_intrinsics
from .pcd import read_pcd, write_pcd
from .ply import read_ply, write_ply
from .uw import UWCrop, read_uw_crop

__all__ = [
    "DEPTH_ENCODINGS",
    "KINECT_V1",
    "BagTopics",
    "CameraIntrinsics",
    "PointCloud",
    "RGBDFrame",
    "UWCrop",
    "bag_topics",
    "read_bag_frames",
    "read_color",
    "read_depth",
    "read_intrinsics",
    "read_pcd",
    "read_ply",
    "read_rgbd",
    "read_uw_crop",
    "write_intrinsics",
    "write_pcd",
    "write_ply",
]
