"""How the convexity mode's options split between its two steps (supports, regions).

Private; used by `rgbd_rbf.recognition.pipeline` (which exports the constants) and
`rgbd_rbf.recognition._scratch`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError

#: The segmentations ``segment`` / ``recognize`` offer: ``"convexity"`` (the default; supports
#: out, `rgbd_rbf.segmentation.segment_convex`) and ``"depth-gap"`` (the dominant plane out,
#: `rgbd_rbf.segmentation.segment_frame`, pixel-identical to PCL).
MODES = ("convexity", "depth-gap")
#: Options of the convexity mode only (`segment_convex`, then `remove_support_planes`).
CONVEXITY_OPTIONS = (
    "normal_step",
    "crease_reach",
    "crease_angle",
    "crease_gap",
    "min_seed",
    "grow_iterations",
    "min_bridges",
    "bridge_angle",
    "bridge_gap",
    "crease_width",
    "merge_share",
    "container_depth",
    "container_width",
    "container_share",
    "container_rim",
    "container_above",
    "container_min_step",
    "container_bend",
    "part_share",
    "part_lift",
    "part_rise",
    "max_planes",
    "min_area",
    "max_tilt",
    "enclosed",
    "neck",
)
#: Options of the depth-gap mode only (``mode`` may also name its comparator directly:
#: ``"euclidean"``, the default, or ``"depth"``).
DEPTH_GAP_OPTIONS = ("max_size", "connectivity")
#: option of ``segment`` / ``recognize`` → keyword of `remove_support_planes`
SUPPORT_KEYS = {
    "max_planes": "max_planes",
    "min_area": "min_area",
    "max_tilt": "max_tilt",
    "enclosed": "enclosed",
    "neck": "neck",
    "plane_distance": "distance",
    "random_state": "random_state",
}


def supports(
    xyz: Any, options: dict[str, Any], previous_plane: Any = None, buffers: Any = None
) -> tuple[Any, ...]:
    """Remove the supports: ``(SupportSurfaces, the options left for segment_convex)``.

    With ``buffers`` (a `SupportBuffers` of the frame's size, kept by a stream) the masks
    are written there instead of new arrays.
    """
    from rgbd_rbf.segmentation import remove_support_planes
    from rgbd_rbf.segmentation.supports import remove_support_planes_into

    opts = dict(options)
    support = {key: opts.pop(name) for name, key in SUPPORT_KEYS.items() if name in opts}
    if not opts.pop("remove_plane", True):
        support["max_planes"] = 0
    if buffers is not None:
        found = remove_support_planes_into(buffers, xyz, previous_plane=previous_plane, **support)
    else:
        found = remove_support_planes(xyz, previous_plane=previous_plane, **support)
    return found, opts


def split_mode(options: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    """Return ``(mode, the options of that mode)``; raise on an option of the other mode."""
    opts = dict(options)
    mode = opts.pop("mode", "convexity")
    if mode in ("euclidean", "depth"):  # the depth gap's comparator, named directly
        opts["mode"] = mode
        mode = "depth-gap"
    if mode not in MODES:
        raise InputError(
            f"mode must be one of {list(MODES)} (or the depth-gap comparators 'euclidean', "
            f"'depth'); got {mode!r}"
        )
    other = CONVEXITY_OPTIONS if mode == "depth-gap" else DEPTH_GAP_OPTIONS
    wrong = sorted(set(opts) & set(other))
    if wrong:
        raise InputError(
            f"option(s) {wrong} do not apply to mode={mode!r}; "
            f"{'convexity' if mode == 'depth-gap' else 'depth-gap'} options"
        )
    return mode, opts


def segment_convex_mode(
    xyz: np.ndarray, options: dict[str, Any]
) -> tuple[np.ndarray, tuple[Any, ...]]:
    """Supports out, then convexity regions: ``(labels (H, W) int32, planes)``."""
    from rgbd_rbf.segmentation import segment_convex

    opts = dict(options)
    found, opts = supports(xyz, opts, opts.pop("previous_plane", None))
    labels = segment_convex(xyz, valid=found.valid, support=dominant(found.planes), **opts)
    return labels, found.planes


def dominant(planes: tuple[Any, ...]) -> Any:
    """Return the dominant support plane (the one objects stand on), or None."""
    return next((p for p in planes if p.dominant), None)


def removed_planes(planes: tuple[Any, ...]) -> np.ndarray | None:
    """Union of the planes' masks, or None when none was removed."""
    if not planes:
        return None
    removed: np.ndarray = np.logical_or.reduce([p.mask for p in planes])
    return removed
