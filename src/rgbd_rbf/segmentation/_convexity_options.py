"""The options of `segment_convex` and its per-frame support, checked once (private).

`_settings` returns them in the order `convexity._segment_checked` takes them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation.supports import SupportPlane

__all__ = ["SETTINGS", "plane_of", "settings"]


def plane_of(support: SupportPlane | None) -> NDArray[np.float32] | None:
    """Return the support's (normal, offset) as (4,) float32, or None."""
    if support is None:
        return None
    if not isinstance(support, SupportPlane):
        raise InputError(
            "support must be a SupportPlane (one of remove_support_planes(...).planes) or "
            f"None; got {type(support).__name__}"
        )
    normal = np.asarray(support.normal, dtype=np.float64).reshape(-1)
    offset = float(support.offset)
    if normal.shape != (3,) or not np.isfinite(normal).all() or not np.isfinite(offset):
        raise InputError(
            "support must be a plane with a finite (3,) normal and offset; got normal "
            f"{support.normal!r}, offset {support.offset!r}"
        )
    return np.array([*normal, offset], dtype=np.float32)


#: the options of `segment_convex` that `settings` checks, in its order
SETTINGS = (
    "max_gap",
    "normal_step",
    "crease_reach",
    "crease_angle",
    "crease_gap",
    "min_seed",
    "grow_iterations",
    "min_size",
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
)


def settings(
    max_gap: float,
    normal_step: int,
    crease_reach: int,
    crease_angle: float,
    crease_gap: float,
    min_seed: int,
    grow_iterations: int | None,
    min_size: int,
    min_bridges: int,
    bridge_angle: float,
    bridge_gap: float,
    crease_width: int,
    merge_share: float,
    container_depth: float,
    container_width: float,
    container_share: float,
    container_rim: float,
    container_above: float,
    container_min_step: float,
    container_bend: float,
    part_share: float,
    part_lift: float,
    part_rise: float,
) -> tuple[
    float,
    int,
    int,
    float,
    float,
    int,
    int,
    int,
    int,
    float,
    float,
    int,
    float,
    float,
    float,
    float,
    float,
    float,
    float,
    float,
    float,
    float,
    float,
]:
    """Check the options; return them in the order of `_segment_checked` (after the mask)."""
    if grow_iterations is None:
        grow_iterations = 2 * crease_reach + 4
    opts = _check_convex_options(
        max_gap, normal_step, crease_reach, crease_angle, crease_gap, min_seed, grow_iterations
    )
    bridges = _check_bridges(min_bridges, bridge_angle, bridge_gap)
    regions = _check_region_stages(crease_width, merge_share)
    containers = _check_containers(
        container_depth, container_width, container_share, container_rim, container_above,
        container_min_step, container_bend,
    )  # fmt: skip
    parts = _check_parts(part_share, part_lift, part_rise)
    return (*opts, _check_count("min_size", min_size), *bridges, *regions, *containers, *parts)


def _check_parts(share: float, lift: float, rise: float) -> tuple[float, float, float]:
    if not 0 <= share <= 1:
        raise InputError(f"part_share must be a share in [0, 1] (0: off); got {share!r}")
    for name, value in (("part_lift", lift), ("part_rise", rise)):
        if not np.isfinite(value) or value < 0:
            raise InputError(f"{name} must be a height ≥ 0 in metres; got {value!r}")
    return float(share), float(lift), float(rise)


def _check_containers(
    depth: float, width: float, share: float, rim: float, above: float, min_step: float,
    bend: float,
) -> tuple[float, float, float, float, float, float, float]:  # fmt: skip
    if not np.isfinite(depth) or depth < 0:
        raise InputError(
            f"container_depth must be a distance ≥ 0 in metres (0: off); got {depth!r}"
        )
    if not np.isfinite(width) or width <= 0:
        raise InputError(f"container_width must be a positive multiple; got {width!r}")
    if not 0 < share <= 1:
        raise InputError(f"container_share must be a share in (0, 1]; got {share!r}")
    if not np.isfinite(rim) or rim < 0:
        raise InputError(f"container_rim must be a height ≥ 0 in metres; got {rim!r}")
    if not 0 <= above <= 1:
        raise InputError(f"container_above must be a share in [0, 1] (0: off); got {above!r}")
    if not np.isfinite(min_step) or min_step < 0:
        raise InputError(f"container_min_step must be a multiple ≥ 0 (0: off); got {min_step!r}")
    if not np.isfinite(bend) or bend < 0:
        raise InputError(f"container_bend must be a multiple ≥ 0 (0: off); got {bend!r}")
    return (
        float(depth), float(width), float(share), float(rim), float(above), float(min_step),
        float(bend),
    )  # fmt: skip


def _check_bridges(count: int, angle: float, gap: float) -> tuple[int, float, float]:
    if int(count) != count or count < 0:
        raise InputError(f"min_bridges must be an integer ≥ 0; got {count!r}")
    if not 0 < angle < 90:
        raise InputError(f"bridge_angle must be in (0, 90) degrees; got {angle!r}")
    if not np.isfinite(gap) or gap < 0:
        raise InputError(f"bridge_gap must be a distance ≥ 0 in metres; got {gap!r}")
    return int(count), float(angle), float(gap)


def _check_region_stages(width: int, share: float) -> tuple[int, float]:
    if int(width) != width or width < 0:
        raise InputError(f"crease_width must be an integer ≥ 0 (pixels); got {width!r}")
    if not 0 <= share <= 1:
        raise InputError(f"merge_share must be a share in [0, 1] (0: off); got {share!r}")
    return int(width), float(share)


def _check_count(name: str, value: int) -> int:
    if int(value) != value or value < 1:
        raise InputError(f"{name} must be an integer ≥ 1; got {value!r}")
    return int(value)


def _check_convex_options(
    max_gap: float,
    step: int,
    reach: int,
    angle: float,
    crease_gap: float,
    min_seed: int,
    iterations: int,
) -> tuple[float, int, int, float, float, int, int]:
    for name, dist in (("max_gap", max_gap), ("crease_gap", crease_gap)):
        if not np.isfinite(dist) or dist <= 0:
            raise InputError(f"{name} must be a positive distance in metres; got {dist!r}")
    if int(step) != step or step < 1:
        raise InputError(f"normal_step must be an integer ≥ 1; got {step!r}")
    if int(reach) != reach or reach <= step:
        raise InputError(f"crease_reach must be an integer > normal_step ({step}); got {reach!r}")
    if not 0 <= angle < 180:
        raise InputError(f"crease_angle must be in [0, 180) degrees; got {angle!r}")
    _check_count("min_seed", min_seed)
    if int(iterations) != iterations or iterations < 0:
        raise InputError(f"grow_iterations must be an integer ≥ 0; got {iterations!r}")
    return (
        float(max_gap),
        int(step),
        int(reach),
        float(angle),
        float(crease_gap),
        int(min_seed),
        int(iterations),
    )
