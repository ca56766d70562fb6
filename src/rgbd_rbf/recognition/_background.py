"""How `FrameRecognizer` treats background regions: the modes, the rule, the support.

The tests themselves are `rgbd_rbf.features.background`'s; here is only what the recognizer
checks and hands them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.errors import InputError

if TYPE_CHECKING:
    from rgbd_rbf.features import BackgroundRule, BackgroundScore, RegionGeometry

__all__ = [
    "BACKGROUND_MODES",
    "BACKGROUND_OPTIONS",
    "check_background",
    "default_rule",
    "region_reasons",
    "support_of",
]

#: What ``recognize`` does with background regions (`rgbd_rbf.features.background`):
#: ``"mark"`` returns them unclassified, with their reason (the convexity mode's default);
#: ``"drop"`` leaves them out; ``"keep"`` classifies every region (the paper's pipeline, the
#: depth-gap mode's default).
BACKGROUND_MODES = ("mark", "drop", "keep")
BACKGROUND_OPTIONS = ("background", "background_rule")


def check_background(
    background: Any, rule: Any, mode: str, signature: dict[str, Any]
) -> tuple[str, BackgroundRule | BackgroundScore]:
    """Return the checked ``(background mode, rule or score)`` of `FrameRecognizer`.

    A `rgbd_rbf.features.BackgroundScore` reads the regions' signatures, so they must be in
    its units and colour (``signature``: the recognizer's signature options).
    """
    from rgbd_rbf.features import BackgroundRule, BackgroundScore

    if background is None:
        background = "mark" if mode == "convexity" else "keep"
    if background not in BACKGROUND_MODES:
        raise InputError(f"background must be one of {list(BACKGROUND_MODES)}; got {background!r}")
    if rule is None:
        rule = default_rule(mode, signature)
    if not isinstance(rule, BackgroundRule | BackgroundScore):
        raise InputError(
            "background_rule must be a rgbd_rbf.features.BackgroundRule or BackgroundScore; "
            f"got {type(rule).__name__}"
        )
    if isinstance(rule, BackgroundScore) and background != "keep":
        units, colour = signature.get("units", "si"), signature.get("colour", "cartesian")
        if (units, colour) != (rule.units, rule.colour):
            raise InputError(
                f"a BackgroundScore reads signatures in units={rule.units!r}, "
                f"colour={rule.colour!r}; this model's are units={units!r}, colour={colour!r}: "
                "pass a BackgroundRule as background_rule, or background='keep'"
            )
    return background, rule


def default_rule(mode: str, signature: dict[str, Any]) -> BackgroundRule | BackgroundScore:
    """Return the background test used when none is given.

    In the convexity mode it is the shipped score
    (`rgbd_rbf.features.default_background_score`) when there is one and the model's
    signatures are in its units and colour; otherwise, and in the depth-gap mode,
    `rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`.
    """
    from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE, default_background_score

    score = default_background_score() if mode == "convexity" else None
    wanted = (signature.get("units", "si"), signature.get("colour", "cartesian"))
    if score is not None and wanted == (score.units, score.colour):
        return score
    return DEFAULT_BACKGROUND_RULE


def region_reasons(
    rule: BackgroundRule | BackgroundScore,
    geometry: RegionGeometry,
    signatures: np.ndarray,
    starts: np.ndarray,
) -> np.ndarray:
    """``(R,)`` str: each region's background reason (``starts``: the regions' offsets)."""
    from rgbd_rbf.features import BackgroundRule

    if isinstance(rule, BackgroundRule):
        return rule.reasons(geometry)
    return rule.region_reasons(geometry, signatures, np.diff(starts))


def support_of(plane: Any) -> tuple[np.ndarray, float] | None:
    """Return the frame's dominant plane as a support to measure heights from, or None."""
    if plane is None:
        return None
    from rgbd_rbf.features import support_from_plane

    return support_from_plane(plane.normal, plane.offset)
