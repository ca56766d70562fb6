"""Geometry: the camera model and rigid frames, on plain arrays in metres.

- `backproject` (compiled) and `backproject_reference` (numpy): a depth image to organized
  camera-frame points ``(H, W, 3)`` float32, NaN where there is no reading (`camera`).
- `transform_points`: ``(..., 3)`` points through a 4×4 rigid transform such as ``cam2robot``
  (`frames`).

The support plane (RANSAC, `PlaneFit`, `refine_plane`, `floor_mask`, `plane_inliers`) lives
beside plane removal in `rgbd_rbf.segmentation`; importing those names from here still works
(for code written against earlier releases) but new code imports them from there.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.io import KINECT_V1
>>> points_cam = backproject(np.full((480, 640), 2.0, np.float32), KINECT_V1)
>>> points_cam[0, 0].round(4)  # the top-left pixel's ray, 2 m away
array([-1.2171, -0.9124,  2.    ], dtype=float32)
"""

from __future__ import annotations

from typing import Any

from rgbd_rbf.geometry.camera import backproject, backproject_reference
from rgbd_rbf.geometry.frames import transform_points

__all__ = ["backproject", "backproject_reference", "transform_points"]

# names that lived here before the plane fit moved to segmentation (resolved on first use, so
# that geometry does not import the stage above it)
_MOVED = ("PlaneFit", "fit_plane_ransac", "floor_mask", "plane_inliers", "refine_plane")


def __getattr__(name: str) -> Any:
    if name in _MOVED:
        from rgbd_rbf.segmentation import planes

        return getattr(planes, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
