"""The global signature of a region (paper §IV): size, variance of mass, mean colour, colour PCA.

Arrays in, arrays out. ``compute_signature`` is the one-region reference;
``compute_signatures`` and ``signatures_from_labels`` compute many regions in one pass (numba
kernel, with a numpy twin). ``clean_object_points`` / ``cleaned_points`` drop flying pixels
and background from an object's mask first (needed on the UW RGB-D Object crops).

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.features import SIGNATURE_NAMES, compute_signature
>>> sig = compute_signature(np.array([[0.0, 0.0, 1.0]]), np.array([[0, 0, 0]], np.uint8))
>>> dict(zip(SIGNATURE_NAMES, sig.tolist()))["size_1"]
0.0
"""

from rgbd_rbf.features.background import (
    BACKGROUND_REASONS,
    DEFAULT_BACKGROUND_RULE,
    BackgroundRule,
    RegionGeometry,
    box_thickness,
    region_geometry,
    support_from_plane,
)
from rgbd_rbf.features.box import OrientedBox, oriented_box
from rgbd_rbf.features.cleaning import clean_object_points, cleaned_points
from rgbd_rbf.features.colour import circular_mean_hue, hsv_to_cartesian, rgb_to_hsv
from rgbd_rbf.features.outline import attached_share, border_cut, frame_bounds, outline_shares
from rgbd_rbf.features.score import (
    DEFAULT_SCORE_FILE,
    SCORE_FEATURES,
    BackgroundScore,
    ScoreTransform,
    default_background_score,
    score_features,
)
from rgbd_rbf.features.shape import mass_variances, pca_box_extents, principal_axes
from rgbd_rbf.features.signature import (
    FEATURE_GROUPS,
    SIGNATURE_NAMES,
    compute_signature,
    compute_signatures,
    signatures_from_labels,
)
from rgbd_rbf.features.surface import SURFACE_CUE_NAMES, surface_cues, surface_cues_of_regions

__all__ = [
    "BACKGROUND_REASONS",
    "DEFAULT_BACKGROUND_RULE",
    "DEFAULT_SCORE_FILE",
    "FEATURE_GROUPS",
    "SCORE_FEATURES",
    "SIGNATURE_NAMES",
    "SURFACE_CUE_NAMES",
    "BackgroundRule",
    "BackgroundScore",
    "OrientedBox",
    "RegionGeometry",
    "ScoreTransform",
    "attached_share",
    "border_cut",
    "box_thickness",
    "circular_mean_hue",
    "clean_object_points",
    "cleaned_points",
    "compute_signature",
    "compute_signatures",
    "default_background_score",
    "frame_bounds",
    "hsv_to_cartesian",
    "mass_variances",
    "oriented_box",
    "outline_shares",
    "pca_box_extents",
    "principal_axes",
    "region_geometry",
    "rgb_to_hsv",
    "score_features",
    "signatures_from_labels",
    "support_from_plane",
    "surface_cues",
    "surface_cues_of_regions",
]
