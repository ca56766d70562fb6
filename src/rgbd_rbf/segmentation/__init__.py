"""Depth-gap segmentation of organized clouds and support-plane removal (paper §III).

- `segment_points`: regions of grid neighbours closer than a gap (PCL-identical, numba).
- `remove_support_plane`: the floor or table, so it does not glue objects together.
- `segment_frame`: both, with the defaults a user should get; `FrameBuffers` the same
  into buffers reused frame after frame (streams).
- `region_indices`, `region_stats`: per-region pixels and summaries.
"""

from rgbd_rbf.segmentation.plane import (
    FrameBuffers,
    FrameSegmentation,
    remove_support_plane,
    segment_frame,
)
from rgbd_rbf.segmentation.regions import RegionStats, region_indices, region_stats, segment_points

__all__ = [
    "FrameBuffers",
    "FrameSegmentation",
    "RegionStats",
    "region_indices",
    "region_stats",
    "remove_support_plane",
    "segment_frame",
    "segment_points",
]
