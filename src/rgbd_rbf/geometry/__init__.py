"""Geometry: the camera model and rigid frames, on plain arrays in metres.

- `backproject` (compiled) and `backproject_reference` (numpy): a depth image to organized
  camera-frame points ``(H, W, 3)`` float32, NaN where there is no reading (`camera`).
- `transform_points`: ``(..., 3)`` points through a 4×4 rigid transform such as ``cam2robot``
  (`frames`).
- `matrix_to_quaternion`, `quaternion_to_matrix`, `pose_matrix`, `slerp`: rotations as unit
  quaternions ``(x, y, z, w)``, as ROS and /tf write them (`quaternions`).

Nothing here knows files or the stages above: `rgbd_rbf.io` builds on it (poses of /tf), and
the support plane (RANSAC, `PlaneFit`) lives in `rgbd_rbf.segmentation`. The names are
imported on first use, so the readers' quaternions do not load the compiled kernels.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.geometry import backproject
>>> from rgbd_rbf.io import KINECT_V1
>>> points_cam = backproject(np.full((480, 640), 2.0, np.float32), KINECT_V1)
>>> points_cam[0, 0].round(4)  # the top-left pixel's ray, 2 m away
array([-1.2171, -0.9124,  2.    ], dtype=float32)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below are imported on first use (``__getattr__``)
    from .camera import backproject, backproject_reference
    from .frames import transform_points
    from .quaternions import matrix_to_quaternion, pose_matrix, quaternion_to_matrix, slerp

# public name -> the submodule defining it
_EXPORTS = {
    "backproject": "camera",
    "backproject_reference": "camera",
    "transform_points": "frames",
    "matrix_to_quaternion": "quaternions",
    "pose_matrix": "quaternions",
    "quaternion_to_matrix": "quaternions",
    "slerp": "quaternions",
}

__all__ = [
    "backproject",
    "backproject_reference",
    "matrix_to_quaternion",
    "pose_matrix",
    "quaternion_to_matrix",
    "slerp",
    "transform_points",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
