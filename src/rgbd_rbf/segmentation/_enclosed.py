"""A support's pieces that an object's rim encloses, given back to the object (private).

Used by `rgbd_rbf.segmentation.supports` on every further support it removes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["ENCLOSED", "NECK", "without_enclosed"]


#: Pixels of a neck: pieces of a support joined to the rest only through strips narrower
#: than ``2 * NECK + 1`` pixels are tested for being enclosed (`without_enclosed`); the
#: default of `remove_support_planes`' ``neck``.
NECK = 2
#: A piece is enclosed when at least this share of the points around it lie more than
#: ``distance`` above its plane: an object's wall or rim rises all around it (the default
#: of ``enclosed``).
ENCLOSED = 0.9


def without_enclosed(
    points: NDArray[np.float32],
    pixels: NDArray[np.bool_],
    patch: NDArray[np.bool_],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    enclosed_share: float = ENCLOSED,
    neck: int = NECK,
    *,
    in_place: bool = False,
) -> NDArray[np.bool_]:
    """Return the support's pixels without the pieces an object's rim encloses.

    A bowl standing on a tray shows its flat inner bottom at the tray's height: the plane's
    band takes it, joined to the tray through a few pixels of the bowl's foot. Pieces of the
    support behind such necks (cores left by an erosion of ``neck`` pixels, other than the
    core of the refitted patch, grown back) are dropped from it when at least
    ``enclosed_share`` of the points around them lie above the plane: they belong to the
    object standing there.

    ``pixels`` and ``patch`` are (H, W) bool; the result is a new (H, W) bool mask, or
    ``pixels`` itself, changed in place, with ``in_place`` (nothing frame-sized is made).
    """
    from scipy import ndimage

    rows, cols = np.nonzero(pixels)
    if rows.size == 0:
        return pixels
    r0, r1 = max(rows.min() - neck - 1, 0), rows.max() + neck + 2
    c0, c1 = max(cols.min() - neck - 1, 0), cols.max() + neck + 2
    sub = pixels[r0:r1, c0:c1]
    box = np.ones((2 * neck + 1, 2 * neck + 1), dtype=bool)
    cores, n = ndimage.label(ndimage.binary_erosion(sub, box))
    if n < 2:
        return pixels
    overlap = np.bincount(cores[patch[r0:r1, c0:c1]], minlength=n + 1)
    overlap[0] = 0
    main = cores == int(np.argmax(overlap))
    others = np.where(main, 0, cores)
    # each other core grown back over the support's pixels that the main core's zone lacks
    pieces = np.where(
        sub & ~ndimage.binary_dilation(main, box), ndimage.maximum_filter(others, 2 * neck + 1), 0
    )
    ring = ndimage.maximum_filter(pieces, 3) * ~sub
    pts = points[r0:r1, c0:c1].astype(np.float64)
    height = pts @ normal + offset
    # pixels without a point (steep walls often have none) neither enclose nor open a piece
    around = np.bincount(ring[np.isfinite(height)], minlength=n + 1)
    with np.errstate(invalid="ignore"):
        above = height > distance
    high = np.bincount(ring[above], minlength=n + 1)
    enclosed = (around > 0) & (high >= enclosed_share * around)
    enclosed[0] = False
    out: NDArray[np.bool_] = pixels if in_place else pixels.copy()
    out[r0:r1, c0:c1] &= ~enclosed[pieces]
    return out
