"""The 12-number global signature of a region (paper §IV) and its batched versions.

Order (``SIGNATURE_NAMES``), in four groups of three (``FEATURE_GROUPS``), one RBF network per
group in the classifier:

==========  ============================================================================
size        extents of the principal-axes box, descending (§IV i)
mass        PCA eigenvalues of the positions ("variance of mass"), descending (§IV ii)
colour_mean mean colour (§IV iii): ``colour="cartesian"`` (default) the mean of
            ``(s·cos h, s·sin h, v)``; ``colour="degrees"`` the paper's (H, S, V) with H the
            circular mean hue in **degrees** (whatever ``units``), S and V plain means
colour_var  PCA eigenvalues of the colours in the Cartesian HSV cylinder, descending (§IV iv)
==========  ============================================================================

Units: ``units="si"`` (default) gives metres and m², as everywhere inside the library;
``units="paper"`` gives millimetres and mm², the units of the paper's Table II (its σ values only
make sense there). Colour components are unitless in [0, 1] (Cartesian ones in [−1, 1]) in both.

Why Cartesian by default: the mean hue of a red apple is 2° in one turntable pass and
346–354° in the others, and grey objects have hues spread over the whole circle; in the
Cartesian form near colours are near and grey sits on the axis at ``(0, 0, v)``.
Undefined hue in ``colour="degrees"`` (an all-grey/black region, or hues that cancel exactly) is
reported as 0°; :func:`rgbd_rbf.features.colour.circular_mean_hue` returns the flag.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import _grouped, _ordered
from rgbd_rbf.features.colour import circular_mean_hue, hsv_to_cartesian, rgb_to_hsv
from rgbd_rbf.features.shape import mass_variances, pca_box_extents, principal_axes
from rgbd_rbf.segmentation import region_order

__all__ = [
    "FEATURE_GROUPS",
    "SIGNATURE_NAMES",
    "compute_signature",
    "compute_signatures",
    "gather_regions",
    "signatures_from_labels",
    "signatures_from_order",
]

SIGNATURE_NAMES: tuple[str, ...] = (
    "size_1",
    "size_2",
    "size_3",
    "mass_1",
    "mass_2",
    "mass_3",
    "colour_mean_1",
    "colour_mean_2",
    "colour_mean_3",
    "colour_var_1",
    "colour_var_2",
    "colour_var_3",
)
"""Names of the 12 signature entries, in order. ``colour_mean_1..3`` are ``(s·cos h, s·sin h,
v)`` with ``colour="cartesian"`` and ``(H°, S, V)`` with ``colour="degrees"``."""

FEATURE_GROUPS: dict[str, tuple[int, int, int]] = {
    "size": (0, 1, 2),
    "mass": (3, 4, 5),
    "colour_mean": (6, 7, 8),
    "colour_var": (9, 10, 11),
}
"""Column indices of each feature group (one RBF network per group)."""

_SCALE = {"si": (1.0, 1.0), "paper": (1e3, 1e6)}  # (length, length²) per unit system


def compute_signature(
    points: np.ndarray,
    colors: np.ndarray,
    *,
    units: Literal["si", "paper"] = "si",
    colour: Literal["cartesian", "degrees"] = "cartesian",
) -> np.ndarray:
    """Compute the 12-number signature of one region (paper §IV).

    Parameters
    ----------
    points : (N, 3) float
        Metres, finite, N ≥ 1 (any frame: entries 1, 2 and 4 do not depend on it).
    colors : (N, 3) uint8
        RGB of the same points.
    units : {"si", "paper"}
        ``"si"``: metres and m²; ``"paper"``: millimetres and mm² (Table II).
    colour : {"cartesian", "degrees"}
        Form of the mean colour (entries 7–9), see the module docstring.

    Returns
    -------
    (12,) float64
        In the order of ``SIGNATURE_NAMES``.

    Raises
    ------
    InputError
        Empty region, wrong shapes, lengths that differ, NaN/inf points, colours outside uint8,
        unknown ``units`` or ``colour``.

    Examples
    --------
    >>> import numpy as np
    >>> points = np.array([[0.0, 0, 1], [0.2, 0, 1], [0, 0.1, 1], [0.2, 0.1, 1]])
    >>> colors = np.full((4, 3), [255, 0, 0], np.uint8)
    >>> compute_signature(points, colors, units="paper").round(3).tolist()
    [200.0, 100.0, 0.0, 10000.0, 2500.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    """
    points, colors = _check_region(points, colors)
    length, area = _check_options(units, colour)
    hsv = rgb_to_hsv(colors)
    cart = hsv_to_cartesian(hsv)
    colour_var = principal_axes(cart)[0]
    if colour == "cartesian":
        colour_mean = cart.mean(axis=0)
    else:
        hue, _ = circular_mean_hue(hsv[:, 0], hsv[:, 1])
        colour_mean = np.array([np.rad2deg(hue), hsv[:, 1].mean(), hsv[:, 2].mean()])
    shape = [pca_box_extents(points) * length, mass_variances(points) * area]
    return np.concatenate([*shape, colour_mean, colour_var])


def compute_signatures(
    points_list: Sequence[np.ndarray],
    colors_list: Sequence[np.ndarray],
    *,
    units: Literal["si", "paper"] = "si",
    colour: Literal["cartesian", "degrees"] = "cartesian",
    engine: Literal["numba", "numpy"] = "numba",
) -> np.ndarray:
    """Signatures of many regions given as lists of point and colour arrays, in one pass.

    Parameters
    ----------
    points_list : sequence of (N_i, 3) float
        Metres, one array per region, each N_i ≥ 1 and finite.
    colors_list : sequence of (N_i, 3) uint8
        RGB, same lengths.
    units, colour
        As in :func:`compute_signature`.
    engine : {"numba", "numpy"}
        The compiled per-region moment kernel, or the plain numpy version (same numbers).

    Returns
    -------
    (R, 12) float64
        Row i is ``compute_signature(points_list[i], colors_list[i])`` (to rounding).

    Examples
    --------
    >>> import numpy as np
    >>> pts = [np.array([[0.0, 0, 1]]), np.array([[0.0, 0, 1], [0.1, 0, 1]])]
    >>> cols = [np.zeros((1, 3), np.uint8), np.zeros((2, 3), np.uint8)]
    >>> compute_signatures(pts, cols)[:, 0].round(6).tolist()
    [0.0, 0.1]
    """
    if len(points_list) != len(colors_list):
        raise InputError(
            f"points_list and colors_list must have one entry per region; got "
            f"{len(points_list)} and {len(colors_list)}"
        )
    if len(points_list) == 0:
        return np.empty((0, 12))
    checked = [_check_region(p, c) for p, c in zip(points_list, colors_list, strict=True)]
    sizes = [len(p) for p, _ in checked]
    group = np.repeat(np.arange(len(sizes)), sizes)
    points = np.concatenate([p for p, _ in checked])
    colors = np.concatenate([c for _, c in checked])
    return _signatures_grouped(points, colors, group, len(sizes), units, colour, engine)


def signatures_from_labels(
    xyz: np.ndarray,
    rgb: np.ndarray,
    labels: np.ndarray,
    *,
    units: Literal["si", "paper"] = "si",
    colour: Literal["cartesian", "degrees"] = "cartesian",
    engine: Literal["numba", "numpy"] = "numba",
) -> np.ndarray:
    """Signatures of every region of a label image, computed in one pass over the pixels.

    Parameters
    ----------
    xyz : (H, W, 3) float
        Organized points, metres; must be finite wherever ``labels > 0``.
    rgb : (H, W, 3) uint8
        Colour image.
    labels : (H, W) int
        0 = no region, 1..R regions (as from ``rgbd_rbf.segmentation.segment_points``).
    units, colour
        As in :func:`compute_signature`.
    engine : {"numba", "numpy"}
        The compiled per-region moment kernel, or the plain numpy version (same numbers).

    Returns
    -------
    (R, 12) float64
        Row r − 1 is the signature of label r, R = ``labels.max()``; a label with no pixel gets a
        row of NaN.

    Examples
    --------
    >>> import numpy as np
    >>> xyz = np.zeros((2, 2, 3)); xyz[..., 0] = [[0.0, 0.1], [0.0, 0.3]]
    >>> labels = np.array([[1, 1], [2, 0]])
    >>> rgb = np.zeros((2, 2, 3), np.uint8)
    >>> signatures_from_labels(xyz, rgb, labels)[:, 0].round(6).tolist()
    [0.1, 0.0]
    """
    labels, rgb = _check_labels(xyz, rgb, labels)
    if engine == "numba" and colour == "cartesian":
        return _signatures_frame_numba(xyz, rgb, labels, units)
    flat = labels.ravel()
    inside = flat > 0
    points = np.asarray(xyz, dtype=np.float64).reshape(-1, 3)[inside]
    if not np.isfinite(points).all():
        raise InputError("xyz must be finite wherever labels > 0; got NaN or inf in a region")
    colors = np.asarray(rgb).reshape(-1, 3)[inside]
    n_regions = int(flat.max(initial=0))
    group = flat[inside].astype(np.intp) - 1
    return _signatures_grouped(points, colors, group, n_regions, units, colour, engine)


def _signatures_frame_numba(
    xyz: np.ndarray, rgb: np.ndarray, labels: np.ndarray, units: str
) -> np.ndarray:
    """Fast path of ``signatures_from_labels``: a counting sort, then kernels per region."""
    order, starts = region_order(labels)
    points = np.ascontiguousarray(xyz)
    if points.dtype not in (np.float32, np.float64):
        points = points.astype(np.float64)
    return signatures_from_order(points.reshape(-1, 3), rgb.reshape(-1, 3), order, starts, units)


def signatures_from_order(
    points: np.ndarray,
    colours: np.ndarray,
    order: np.ndarray,
    starts: np.ndarray,
    units: str = "si",
    cart: np.ndarray | None = None,
) -> np.ndarray:
    """Cartesian-colour signatures of regions given as runs of flat pixel indices.

    The whole-frame pipeline's path: ``order``/``starts`` come from the counting sort of the
    label image (`rgbd_rbf.segmentation.region_order`, or `FrameBuffers.segment` with
    ``order=``), so no region scans
    the image.

    Parameters
    ----------
    points : (N, 3) float32 or float64, metres
        Flat organized points, finite at the pixels of ``order``.
    colours : (N, 3) uint8
    order : (M,) int64
        Region ``k`` (0-based) is ``order[starts[k] : starts[k + 1]]``.
    starts : (R + 1,) int64
    units : {"si", "paper"}
    cart : (≥ M, 3) float64, optional
        Reused scratch.

    Returns
    -------
    (R, 12) float64
        An empty region gets a row of NaN.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0.0, 0, 1], [0.1, 0, 1]], np.float32)
    >>> sig = signatures_from_order(pts, np.zeros((2, 3), np.uint8), np.array([0, 1]),
    ...                             np.array([0, 2]))
    >>> sig.shape, round(float(sig[0, 0]), 6)
    ((1, 12), 0.1)
    """
    length, area = _check_options(units, "cartesian")
    moments = _ordered.ordered_shape_colour(points, colours, order, starts, cart)
    extents, mass, colour_mean, colour_var, counts = moments
    out = np.concatenate([extents * length, mass * area, colour_mean, colour_var], axis=1)
    out[counts == 0] = np.nan
    return out


def gather_regions(
    points: np.ndarray,
    colours: np.ndarray,
    order: np.ndarray,
    points_out: np.ndarray | None = None,
    colours_out: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Lay the regions' pixels out contiguously: ``points[order]``, ``colours[order]``.

    One compiled pass (the objects' own arrays, and sequential reads for the moment kernels
    of `signatures_from_order`, which then takes ``order = arange(M)``).

    Parameters
    ----------
    points : (N, 3) float32, metres
        Flat organized points.
    colours : (N, 3) uint8
        Flat RGB.
    order : (M,) int64
        Pixel indices, region after region (from `rgbd_rbf.segmentation.region_order`).
    points_out : (≥ M, 3) float32, optional
        Written in place (a stream reuses its buffers); default a new array.
    colours_out : (≥ M, 3) uint8, optional
        Written in place; default a new array.

    Returns
    -------
    points_out, colours_out
        Rows ``k < M`` hold pixel ``order[k]``.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.arange(15, dtype=np.float32).reshape(5, 3)
    >>> rgb = np.arange(15, dtype=np.uint8).reshape(5, 3)
    >>> p, c = gather_regions(pts, rgb, np.array([4, 0]))
    >>> p[:, 0].tolist(), c[:, 0].tolist()
    ([12.0, 0.0], [12, 0])
    """
    m = order.shape[0]
    if points_out is None:
        points_out = np.empty((m, 3), dtype=points.dtype)
    if colours_out is None:
        colours_out = np.empty((m, 3), dtype=colours.dtype)
    _ordered.gather_regions(points, colours, order, points_out, colours_out)
    return points_out, colours_out


def _signatures_grouped(
    points: np.ndarray,
    colors: np.ndarray,
    group: np.ndarray,
    n_groups: int,
    units: str,
    colour: str,
    engine: str,
) -> np.ndarray:
    """Assemble (n_groups, 12) signatures from the grouped moments of ``_grouped``."""
    length, area = _check_options(units, colour)
    if engine not in ("numba", "numpy"):
        raise InputError(f"engine must be 'numba' or 'numpy'; got {engine!r}")
    hsv = rgb_to_hsv(colors)
    cart = hsv_to_cartesian(hsv)
    moments = _grouped.grouped_shape_colour(points, cart, group, n_groups, engine=engine)
    extents, mass, colour_mean, colour_var, counts = moments
    if colour == "degrees":
        colour_mean = _grouped.grouped_hsv_means(hsv, group, n_groups)
    out = np.concatenate([extents * length, mass * area, colour_mean, colour_var], axis=1)
    out[counts == 0] = np.nan
    return out


def _check_options(units: str, colour: str) -> tuple[float, float]:
    """Validate ``units`` and ``colour``; return the (length, area) scale factors."""
    if units not in _SCALE:
        raise InputError(f"units must be 'si' or 'paper'; got {units!r}")
    if colour not in ("cartesian", "degrees"):
        raise InputError(f"colour must be 'cartesian' or 'degrees'; got {colour!r}")
    return _SCALE[units]


def _check_region(points: np.ndarray, colors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return (points float64 (N, 3), colors uint8 (N, 3)) or raise InputError."""
    points = np.asarray(points, dtype=np.float64)
    colors = np.asarray(colors)
    if points.ndim != 2 or points.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3); got {points.shape}")
    if len(points) == 0:
        raise InputError("points is empty: a region needs at least one point")
    if not np.isfinite(points).all():
        raise InputError("points must be finite; got NaN or inf (drop pixels without depth)")
    if colors.shape != points.shape:
        raise InputError(f"colors must have the shape of points {points.shape}; got {colors.shape}")
    return points, _check_uint8(colors, "colors")


def _check_uint8(colors: np.ndarray, name: str) -> np.ndarray:
    """Accept uint8, or integers within 0–255; anything else is an InputError."""
    if colors.dtype == np.uint8:
        return colors
    if np.issubdtype(colors.dtype, np.integer) and (
        colors.size == 0 or (colors.min() >= 0 and colors.max() <= 255)
    ):
        return colors.astype(np.uint8)
    raise InputError(f"{name} must be uint8 RGB (0–255); got dtype {colors.dtype}")


def _check_labels(
    xyz: np.ndarray, rgb: np.ndarray, labels: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Check an organized cloud, its colours and labels; return (labels, rgb as uint8)."""
    xyz = np.asarray(xyz)
    labels = np.asarray(labels)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise InputError(f"xyz must have shape (H, W, 3); got {xyz.shape}")
    if np.shape(rgb) != xyz.shape:
        raise InputError(f"rgb must have the shape of xyz {xyz.shape}; got {np.shape(rgb)}")
    rgb = _check_uint8(np.asarray(rgb), "rgb")
    if labels.shape != xyz.shape[:2] or not np.issubdtype(labels.dtype, np.integer):
        raise InputError(
            f"labels must be integers of shape {xyz.shape[:2]}; got {labels.dtype} {labels.shape}"
        )
    if labels.size and labels.min() < 0:
        raise InputError(f"labels must be ≥ 0 (0 = no region); got {labels.min()}")
    return labels, rgb
