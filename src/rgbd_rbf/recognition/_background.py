"""How `FrameRecognizer` treats background regions: the modes, the rule, the support.

The tests themselves are `rgbd_rbf.features.background`'s; here is only what the recognizer
checks and hands them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.errors import InputError

if TYPE_CHECKING:
    from rgbd_rbf.features import BackgroundRule

__all__ = ["BACKGROUND_MODES", "BACKGROUND_OPTIONS", "check_background", "support_of"]

#: What ``recognize`` does with background regions (`rgbd_rbf.features.background`):
#: ``"mark"`` returns them unclassified, with their reason (the convexity mode's default);
#: ``"drop"`` leaves them out; ``"keep"`` classifies every region (the paper's pipeline, the
#: depth-gap mode's default).
BACKGROUND_MODES = ("mark", "drop", "keep")
BACKGROUND_OPTIONS = ("background", "background_rule")


def check_background(background: Any, rule: Any, mode: str) -> tuple[str, BackgroundRule]:
    """Return the checked ``(background mode, BackgroundRule)`` of `FrameRecognizer`."""
    from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE, BackgroundRule

    if background is None:
        background = "mark" if mode == "convexity" else "keep"
    if background not in BACKGROUND_MODES:
        raise InputError(f"background must be one of {list(BACKGROUND_MODES)}; got {background!r}")
    if rule is None:
        rule = DEFAULT_BACKGROUND_RULE
    if not isinstance(rule, BackgroundRule):
        raise InputError(
            f"background_rule must be a rgbd_rbf.features.BackgroundRule; got {type(rule).__name__}"
        )
    return background, rule


def support_of(plane: Any) -> tuple[np.ndarray, float] | None:
    """Return the frame's dominant plane as a support to measure heights from, or None."""
    if plane is None:
        return None
    from rgbd_rbf.features import support_from_plane

    return support_from_plane(plane.normal, plane.offset)
