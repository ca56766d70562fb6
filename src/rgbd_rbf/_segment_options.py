"""How the convexity mode's options split between its two steps (supports, regions).

Private; used by `rgbd_rbf.pipeline` and `rgbd_rbf._scratch`.
"""

from __future__ import annotations

from typing import Any

#: option of ``segment`` / ``recognize`` → keyword of `remove_support_planes`
SUPPORT_KEYS = {
    "max_planes": "max_planes",
    "min_area": "min_area",
    "max_tilt": "max_tilt",
    "plane_distance": "distance",
    "random_state": "random_state",
}


def supports(xyz: Any, options: dict[str, Any], previous_plane: Any = None) -> tuple:
    """Remove the supports: ``(SupportSurfaces, the options left for segment_convex)``."""
    from rgbd_rbf.segmentation import remove_support_planes

    opts = dict(options)
    support = {key: opts.pop(name) for name, key in SUPPORT_KEYS.items() if name in opts}
    if not opts.pop("remove_plane", True):
        support["max_planes"] = 0
    found = remove_support_planes(xyz, previous_plane=previous_plane, **support)
    return found, opts
