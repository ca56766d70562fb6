"""Depth-gap segmentation of organized clouds and support-plane removal (paper §III)."""

from rgbd_rbf.segmentation.regions import RegionStats, region_indices, region_stats, segment_points

__all__ = ["RegionStats", "region_indices", "region_stats", "segment_points"]
