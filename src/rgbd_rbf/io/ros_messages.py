"""``sensor_msgs`` messages → arrays: what the bag readers use, for messages read elsewhere.

The live node (`rgbd_rbf.ros.node`) receives these messages over DDS and decodes them with the
bag readers' own functions, so a frame decodes the same from a recording and from a camera.
Each takes a message as rosbags deserializes it (or any object with the same fields).

Examples
--------
>>> import numpy as np
>>> from types import SimpleNamespace
>>> msg = SimpleNamespace(height=1, width=2, encoding="16UC1", is_bigendian=0, step=4,
...                       data=np.array([232, 3, 0, 0], np.uint8))
>>> depth_metres(msg, 1000.0).tolist()
[[1.0, nan]]
"""

from __future__ import annotations

from ._compressed import COMPRESSED_IMAGE, compressed_color, compressed_depth
from ._rosmsg import (
    CAMERA_INFO,
    IMAGE,
    camera_field,
    color_rgb,
    depth_metres,
    intrinsics_from_camera_info,
)

__all__ = [
    "CAMERA_INFO",
    "COMPRESSED_IMAGE",
    "IMAGE",
    "camera_field",
    "color_rgb",
    "compressed_color",
    "compressed_depth",
    "depth_metres",
    "intrinsics_from_camera_info",
]
