"""Multi-view fusion: several observations of one physical object → one label set.

:mod:`~rgbd_rbf.fusion.association` groups observations into objects by position in a shared
frame; :mod:`~rgbd_rbf.fusion.rules` fuses the label sets or analog scores of each group.
"""

from rgbd_rbf.fusion.association import associate, centroids_to_world, points_in_boxes
from rgbd_rbf.fusion.rules import (
    FALLBACKS,
    SCORE_RULES,
    fuse_groups,
    fuse_scores,
    fuse_sets_intersection,
)

__all__ = [
    "FALLBACKS",
    "SCORE_RULES",
    "associate",
    "centroids_to_world",
    "fuse_groups",
    "fuse_scores",
    "fuse_sets_intersection",
    "points_in_boxes",
]
