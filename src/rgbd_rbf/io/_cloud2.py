"""``sensor_msgs/PointCloud2`` → an organized `PointCloud` (what a depth camera driver publishes).

Fields ``x, y, z`` (FLOAT32 or FLOAT64, metres) and, when present, ``rgb`` / ``rgba`` (PCL's
packed ``0x00RRGGBB`` in a FLOAT32 or UINT32). Only organized clouds (``height > 1``: one point
per pixel) are frames: segmentation works on the pixel grid. NaN marks a pixel without a point,
as does a point at exactly (0, 0, 0) (librealsense's point cloud writes no NaN).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError
from ._types import PointCloud, origin_as_missing, unpack_rgb

__all__ = ["POINT_CLOUD2", "cloud_from_pointcloud2"]

POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"
_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}


def _fields(msg: Any) -> dict[str, tuple[int, str]]:
    return {str(f.name): (int(f.offset), _TYPES.get(int(f.datatype), "")) for f in msg.fields}


def cloud_from_pointcloud2(msg: Any, topic: str = "PointCloud2") -> PointCloud:
    """Return the organized `PointCloud` of a ``PointCloud2`` message.

    Raises
    ------
    InputError
        Not organized (``height`` 1), no float ``x, y, z`` fields, or fewer bytes than
        ``height × row_step``.
    """
    h, w, step, row = int(msg.height), int(msg.width), int(msg.point_step), int(msg.row_step)
    if h < 2:
        raise InputError(
            f"{topic}: the cloud is not organized (height {h}, width {w}); frames need one "
            "point per pixel (a depth camera's organized cloud, or its depth image)"
        )
    fields = _fields(msg)
    if any(fields.get(c, (0, ""))[1] not in ("f4", "f8") for c in "xyz"):
        raise InputError(f"{topic}: needs float fields x, y, z; has {sorted(fields)}")
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if step < 1 or row < w * step or data.size < h * row:
        raise InputError(f"{topic}: {data.size} bytes cannot hold {h} rows of {w} × {step}")
    order = ">" if msg.is_bigendian else "<"
    names = [c for c in ("x", "y", "z", "rgb", "rgba") if c in fields and fields[c][1]]
    dtype = np.dtype({"names": names, "formats": [order + fields[c][1] for c in names],
                      "offsets": [fields[c][0] for c in names], "itemsize": step})  # fmt: skip
    grid = np.ascontiguousarray(data[: h * row].reshape(h, row)[:, : w * step])
    points = grid.view(dtype).reshape(h, w)
    xyz = origin_as_missing(np.stack([points[c].astype(np.float32) for c in "xyz"], axis=-1))
    colour = next((c for c in ("rgb", "rgba") if c in names), None)
    rgb = None
    if colour is not None:
        packed = points[colour].astype(points[colour].dtype.newbyteorder("="))
        if packed.dtype.itemsize != 4:
            raise InputError(f"{topic}: field {colour} must be 4 bytes (PCL's packed colour)")
        rgb = unpack_rgb(packed)
    return PointCloud(xyz, rgb)
