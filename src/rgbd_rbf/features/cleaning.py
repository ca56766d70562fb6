"""Drop flying pixels and far background from an object's mask before its signature.

The UW RGB-D Object masks hold 1–8 % of pixels that are not the object: table and wall seen
through gaps, and "flying" pixels on depth edges, up to 3 m away. A few of them swamp the size
and the variance of mass (banana: median largest extent 2.4 m with them, 0.18 m without).

Rule: on the organized crop grid, two 4-neighbouring pixels of the mask are connected when both
have depth and their depths differ by less than ``max_gap`` (default 1 cm: above the Kinect's
depth step at 0.7–1 m, about 2–3 mm, and well below the jumps to the background). The object is
the largest connected component; everything else is dropped. This is the paper's own
segmentation idea (§III: points connected without a gap make a region), applied inside the mask.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["clean_object_points", "cleaned_points"]


def clean_object_points(
    xyz: np.ndarray,
    mask: np.ndarray | None = None,
    *,
    max_gap: float = 0.01,
) -> np.ndarray:
    """Keep the largest depth-connected part of a masked object on its organized grid.

    Parameters
    ----------
    xyz : (h, w, 3) float
        Organized points, metres, NaN where there is no depth (e.g. a UW crop's grid).
    mask : (h, w) bool, optional
        Pixels that may belong to the object; default every pixel with depth.
    max_gap : float
        Metres: 4-neighbours are connected when ``|Δz| < max_gap``.

    Returns
    -------
    (h, w) bool
        The kept pixels: inside ``mask``, with depth, in the largest component (ties: the one
        whose first pixel comes first in raster order). All False when no pixel qualifies.

    Examples
    --------
    >>> import numpy as np
    >>> xyz = np.zeros((1, 5, 3)); xyz[0, :, 2] = [0.70, 0.701, 0.702, 2.5, 0.70]
    >>> clean_object_points(xyz).astype(int).tolist()
    [[1, 1, 1, 0, 0]]
    """
    z, valid = _check_grid(xyz, mask, max_gap)
    if not valid.any():
        return valid
    h, w = valid.shape
    index = np.arange(h * w).reshape(h, w)
    rows, cols = [], []
    for a, b in (  # right and down neighbours: the two halves of 4-connectivity
        ((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
        ((slice(0, -1), slice(None)), (slice(1, None), slice(None))),
    ):
        linked = valid[a] & valid[b] & (np.abs(z[a] - z[b]) < max_gap)
        rows.append(index[a][linked])
        cols.append(index[b][linked])
    from scipy.sparse import coo_matrix  # here: reading a frame or a cloud needs no SciPy
    from scipy.sparse.csgraph import connected_components

    i, j = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(i), np.int8), (i, j)), shape=(h * w, h * w))
    _, component = connected_components(graph, directed=False)
    component = component.reshape(h, w)
    largest = np.bincount(component[valid]).argmax()  # argmax: first of equal sizes
    kept: np.ndarray = valid & (component == largest)
    return kept


def cleaned_points(
    xyz: np.ndarray, color: np.ndarray, mask: np.ndarray | None = None, *, max_gap: float = 0.01
) -> tuple[np.ndarray, np.ndarray]:
    """Return an organized object's points and colours, cleaned by :func:`clean_object_points`.

    Parameters
    ----------
    xyz : (h, w, 3) float
        Organized points, metres, NaN where there is no depth.
    color : (h, w, 3) uint8
        RGB of every pixel of the grid.
    mask : (h, w) bool, optional
        Pixels that may belong to the object, as in :func:`clean_object_points`.
    max_gap : float
        Metres, as in :func:`clean_object_points`.

    Returns
    -------
    points : (N, 3)
        The kept pixels' points, in raster order, same dtype as ``xyz``.
    colors : (N, 3) uint8

    Examples
    --------
    >>> import numpy as np
    >>> xyz = np.zeros((1, 4, 3)); xyz[0, :, 2] = [0.70, 0.701, 2.5, 0.70]
    >>> points, colors = cleaned_points(xyz, np.zeros((1, 4, 3), np.uint8))
    >>> points[:, 2].tolist()
    [0.7, 0.701]
    """
    keep = clean_object_points(xyz, mask, max_gap=max_gap)
    return xyz[keep], color[keep]


def _check_grid(
    xyz: np.ndarray, mask: np.ndarray | None, max_gap: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return (depth z (h, w), valid mask (h, w)) or raise InputError."""
    xyz = np.asarray(xyz, dtype=np.float64)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise InputError(f"xyz must be organized points of shape (h, w, 3); got {xyz.shape}")
    if not (np.isfinite(max_gap) and max_gap > 0):
        raise InputError(f"max_gap must be a positive number of metres; got {max_gap!r}")
    valid = np.isfinite(xyz).all(axis=2)
    if mask is not None:
        mask = np.asarray(mask)
        if mask.shape != xyz.shape[:2] or mask.dtype != bool:
            raise InputError(
                f"mask must be bool of shape {xyz.shape[:2]}; got {mask.dtype} {mask.shape}"
            )
        valid &= mask
    return xyz[..., 2], valid
