"""Colour in the HSV cylinder (paper §IV): RGB → HSV, the Cartesian form, the circular mean hue.

The paper works in HSV and insists that "the Cylindrical Coordinate System of HSV colorspace must
be taken to account". Hue is an angle: averaging it as a number puts a red object that straddles
0° anywhere between 2° and 354°, and the hue of a grey pixel is undefined. Mapping each colour to
the Cartesian point ``(s·cos h, s·sin h, v)`` of the cylinder makes near colours near, gives grey
its natural place on the axis, and lets means and covariances be taken plainly.
"""

from __future__ import annotations

import numpy as np

__all__ = ["circular_mean_hue", "hsv_to_cartesian", "rgb_to_hsv", "wrap_angle"]

ANGLE_SNAP = 1e-12
"""Radians: angles closer than this to 0 (mod 2π) are reported as exactly 0."""

HUE_UNDEFINED_TOL = 1e-9
"""Below this length of the mean unit hue vector the mean hue is undefined (reported as 0)."""


def rgb_to_hsv(rgb: np.ndarray) -> np.ndarray:
    """Convert uint8 RGB to HSV, vectorised.

    Parameters
    ----------
    rgb : (..., 3) uint8
        RGB, 0–255.

    Returns
    -------
    (..., 3) float64
        Hue in radians in [0, 2π) (0 where the colour is grey, i.e. max = min), saturation and
        value in [0, 1] — the hexcone model of Smith (1978), as in ``colorsys``.

    Examples
    --------
    >>> import numpy as np
    >>> rgb_to_hsv(np.array([[255, 0, 0], [0, 0, 255], [128, 128, 128]], np.uint8)).round(3)
    array([[0.   , 1.   , 1.   ],
           [4.189, 1.   , 1.   ],
           [0.   , 0.   , 0.502]])
    """
    c = np.asarray(rgb, dtype=np.float64) / 255.0
    r, g, b = c[..., 0], c[..., 1], c[..., 2]
    v = c.max(axis=-1)
    chroma = v - c.min(axis=-1)
    safe = np.where(chroma > 0, chroma, 1.0)
    # Sector of the hexcone, in units of 60° (Smith's formula), chosen by the largest channel.
    sector = np.where(
        v == r, ((g - b) / safe) % 6.0, np.where(v == g, (b - r) / safe + 2.0, (r - g) / safe + 4.0)
    )
    hue = np.where(chroma > 0, sector * (np.pi / 3.0), 0.0)
    sat = np.where(v > 0, chroma / np.where(v > 0, v, 1.0), 0.0)
    return np.stack([hue % (2.0 * np.pi), sat, v], axis=-1)


def hsv_to_cartesian(hsv: np.ndarray) -> np.ndarray:
    """Map HSV (hue in radians) to the cylinder's Cartesian form ``(s·cos h, s·sin h, v)``.

    Parameters
    ----------
    hsv : (..., 3) float
        Hue in radians, saturation and value in [0, 1].

    Returns
    -------
    (..., 3) float64
        Each component in [-1, 1] (the third in [0, 1]); unitless.

    Examples
    --------
    >>> import numpy as np
    >>> hsv_to_cartesian(np.array([np.pi / 2, 0.5, 0.8])).round(3).tolist()
    [0.0, 0.5, 0.8]
    """
    hsv = np.asarray(hsv, dtype=np.float64)
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    return np.stack([s * np.cos(h), s * np.sin(h), v], axis=-1)


def circular_mean_hue(hue: np.ndarray, saturation: np.ndarray) -> tuple[float, bool]:
    """Mean hue as an angle (paper §IV, "average color", hue on the HSV cylinder).

    The circular mean of the unit vectors ``(cos h, sin h)`` of the pixels whose hue is defined
    (saturation > 0), unweighted, so that 350° and 10° average to 0°. Grey and black pixels have
    no hue and do not vote.

    Parameters
    ----------
    hue : (N,) float
        Radians.
    saturation : (N,) float
        In [0, 1]; pixels with 0 are ignored.

    Returns
    -------
    mean : float
        Radians in [0, 2π); 0.0 when undefined.
    defined : bool
        False when no pixel has a hue (an all-grey or all-black region) or the hue vectors
        cancel (resultant length below ``HUE_UNDEFINED_TOL``).

    Examples
    --------
    >>> import numpy as np
    >>> mean, defined = circular_mean_hue(np.deg2rad([350.0, 10.0]), np.array([1.0, 1.0]))
    >>> round(float(np.rad2deg(mean)) % 360.0, 6), defined
    (0.0, True)
    >>> circular_mean_hue(np.zeros(3), np.zeros(3))
    (0.0, False)
    """
    hue = np.asarray(hue, dtype=np.float64)
    has_hue = np.asarray(saturation) > 0
    count = int(has_hue.sum())
    if count == 0:
        return 0.0, False
    cos_mean = float(np.cos(hue[has_hue]).sum()) / count
    sin_mean = float(np.sin(hue[has_hue]).sum()) / count
    if np.hypot(cos_mean, sin_mean) < HUE_UNDEFINED_TOL:
        return 0.0, False
    return wrap_angle(float(np.arctan2(sin_mean, cos_mean))), True


def wrap_angle(angle: float) -> float:
    """Wrap radians into [0, 2π), snapping rounding residue around 0 to exactly 0.

    Angles within ``ANGLE_SNAP`` of a multiple of 2π become 0 — so the mean of 350° and 10°
    is 0°, not 359.99999999999994° (uint8 colours resolve hue to about 1e-3 rad anyway).

    Examples
    --------
    >>> wrap_angle(-1e-17), round(wrap_angle(-np.pi / 2), 6)
    (0.0, 4.712389)
    """
    wrapped = float(angle) % (2.0 * np.pi)
    if wrapped < ANGLE_SNAP or wrapped > 2.0 * np.pi - ANGLE_SNAP:
        return 0.0
    return wrapped
