"""Support-plane removal and depth-gap segmentation of organized clouds (paper §III).

- `planes`: the support plane — `fit_plane_ransac` (RANSAC on a subsample, least-squares
  refit) → `PlaneFit`, `refine_plane` (a stream reuses its previous plane), `plane_inliers`,
  `floor_mask` (a floor of known height instead), and `remove_support_plane`, so that the
  floor or table does not glue objects together.
- `regions`: `segment_points`, regions of grid neighbours closer than a gap (PCL-identical,
  compiled); `region_indices` / `region_order`, `region_stats`: per-region pixels and summaries.
- `depth_gap_frame`: `segment_frame`, both steps with the defaults a user should get;
  `FrameBuffers` the same into buffers reused frame after frame (streams).
- `supports`: `remove_support_planes`, every support surface facing up (floor, table, shelf,
  stool top) → `SupportSurfaces` of `SupportPlane`.
- `convexity`: `segment_convex`, regions parted by depth gaps and concave creases (the idea of
  LCCP on the organized grid), so that touching objects come apart.

The compiled kernels are private (`_components`, `_masks`, `_ransac`, `_convexity_kernels`,
`_region_kernels`, `_support_kernels`), each beside a plain
numpy reference (`_reference`, `_convexity_reference`) it is tested against.

Examples
--------
>>> import numpy as np
>>> xyz = np.zeros((1, 4, 3), np.float32)
>>> xyz[0, :, 2] = [1.0, 1.005, 1.5, np.nan]
>>> segment_points(xyz, max_gap=0.01)
array([[1, 1, 2, 0]], dtype=int32)
"""

from rgbd_rbf.segmentation.convexity import segment_convex
from rgbd_rbf.segmentation.depth_gap_frame import FrameBuffers, FrameSegmentation, segment_frame
from rgbd_rbf.segmentation.planes import (
    PlaneFit,
    fit_plane_ransac,
    floor_mask,
    plane_inliers,
    refine_plane,
    remove_support_plane,
)
from rgbd_rbf.segmentation.regions import (
    RegionStats,
    region_indices,
    region_order,
    region_stats,
    segment_points,
)
from rgbd_rbf.segmentation.supports import SupportPlane, SupportSurfaces, remove_support_planes

__all__ = [
    "FrameBuffers",
    "FrameSegmentation",
    "PlaneFit",
    "RegionStats",
    "SupportPlane",
    "SupportSurfaces",
    "fit_plane_ransac",
    "floor_mask",
    "plane_inliers",
    "refine_plane",
    "region_indices",
    "region_order",
    "region_stats",
    "remove_support_plane",
    "remove_support_planes",
    "segment_convex",
    "segment_frame",
    "segment_points",
]
