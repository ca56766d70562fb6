"""What a frame's region signatures hold: the model's signature settings and the surface cues.

Private to `rgbd_rbf.recognition.pipeline`: which options name the signature
(`SIGNATURE_OPTIONS`), the options a trained model brings (`signature_options`), the check that
a model reads as many numbers as the signatures have (`check_width`), and the surface cues
appended for the regions classified (`with_surface_cues`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["SIGNATURE_OPTIONS", "check_width", "signature_options", "with_surface_cues"]

SIGNATURE_OPTIONS = ("units", "colour", "surface")


def signature_options(model: Any, options: dict[str, Any]) -> dict[str, Any]:
    """Pop the signature options from ``options``; a trained model's own fill the rest.

    A `rgbd_rbf.TrainedModel` carries the settings of its training signatures
    (``signature_options``): an option that contradicts them is refused, since the networks
    would then be asked about a signature they never saw.
    """
    given = {k: options.pop(k) for k in SIGNATURE_OPTIONS if k in options}
    own: dict[str, Any] = dict(getattr(model, "signature_options", None) or {})
    for key, value in given.items():
        if key in own and own[key] != value:
            raise InputError(
                f"{key}={value!r}: the model was trained on signatures with {key}="
                f"{own[key]!r}; leave {key} out (the model brings its own)"
            )
    return {**own, **given}


def check_width(model: Any, surface: bool) -> None:
    """Refuse a model that reads another number of columns than the regions' signatures."""
    width = getattr(model, "n_features_in_", None)
    if width is None:
        width = getattr(getattr(model, "estimator", None), "n_features_in_", None)
    given = 17 if surface else 12
    if width is None or int(width) == given:
        return
    hint = " (a model trained with the surface cues: pass surface=True)" if width == 17 else ""
    raise InputError(
        f"the model reads {int(width)} numbers per object, but the regions' signatures have "
        f"{given}{hint}"
    )


def with_surface_cues(
    points: np.ndarray, starts: np.ndarray, sigs: np.ndarray, reasons: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(R, 17)`` signatures with the surface cues of the object-like regions (NaN elsewhere).

    One pass of `rgbd_rbf.features.surface_cues_of_regions` over the wanted regions. A region
    too small for the cues (fewer finite points than a normal's neighbourhood needs) is not
    classified: its reason becomes ``"small"``.
    """
    from rgbd_rbf.features.surface import surface_cues_of_regions

    cues = surface_cues_of_regions(points, starts, reasons == "")
    unmeasured = (reasons == "") & np.isnan(cues[:, 0])
    if unmeasured.any():
        reasons = reasons.copy()
        reasons[unmeasured] = "small"
    return np.hstack([sigs, cues]), reasons
