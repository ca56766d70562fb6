"""Where a region's outline runs: along the frame's border, or into another region without a gap.

Two measurements of the background tests (`rgbd_rbf.features.background`), both about the
region's outline in the image.

Cut by the border (:func:`border_cut`)
    A window strip along the top of the image, the part of a laptop the frame leaves in
    view, the desk's edge running out of the picture: regions whose outline is, for a long
    stretch, the border of the frame itself. A whole object that only touches the border
    keeps a short stretch there. The share of the region's bounding-box side that lies on
    the border, on its most cut side:

    - the border is the camera's (`frame_bounds`): on each side the image's edge, or the
      first line holding a reading when it lies within :data:`BORDER_MARGIN` of the edge (a
      registered Kinect frame has a few columns without depth on one side); lines without
      readings farther in are not the camera's border but the scene's or a filter's (a cloud
      cropped to a table holds no reading beyond its far end), and a region ending there is
      not cut. The border is widened by a band of :data:`BORDER_BAND` of the frame's larger
      side (6 pixels on a 640 × 480 frame);
    - a region's *cut* along the top border is the number of image columns in which it has
      a pixel in that band, divided by its bounding box's width (the same for the bottom;
      rows and height for the left and right borders); its ``border_cut`` is the largest of
      the four, in ``[0, 1]``: 0 for a region away from the border, 1 for a strip along it.

    Cost: the four bands of the label image (a few thousand pixels) and the pixels of the
    regions that reach them. The measure is meant for whole camera frames: in a cloud
    cropped close around one object (readings up to within the margin of the edges) the
    object lies on the border and counts as cut.

Attached to other regions (:func:`attached_share`)
    An object standing on a table is parted from what is around it by depth gaps (or stands
    on the support, which is no region); a piece of a larger surface — a part of a laptop's
    screen, of a wall, a face split off a box — continues into its neighbours without a
    gap, parted only by a crease. The share of the region's outline (pairs of 4-neighbour
    pixels across it) whose other side is another region less than :data:`ATTACHED_GAP`
    nearer or farther.

:func:`outline_shares` gives both in one compiled pass over the frame (the recognizer's path;
the two numpy functions are its reference, and the tests check they agree).

Examples
--------
>>> import numpy as np
>>> labels = np.zeros((8, 8), np.int32)
>>> labels[0:2, 1:7] = 1  # a strip along the top
>>> labels[3:5, 3:5] = 2  # a blob in the middle
>>> pixels = np.flatnonzero(labels.ravel() == 1), np.flatnonzero(labels.ravel() == 2)
>>> starts = np.cumsum([0, pixels[0].size, pixels[1].size])
>>> border_cut(labels, np.concatenate(pixels), starts, band=1).tolist()
[1.0, 0.0]
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from rgbd_rbf.errors import InputError

__all__ = [
    "ATTACHED_GAP",
    "BORDER_BAND",
    "BORDER_MARGIN",
    "attached_share",
    "band_pixels",
    "border_cut",
    "frame_bounds",
    "margin_pixels",
    "outline_shares",
]

ATTACHED_GAP = 0.02
"""Metres: across an outline pixel pair closer than this in depth, the surface goes on
(twice the segmentation's default depth gap, so that sensor noise at 1–1.5 m is no gap)."""

BORDER_BAND = 0.01
"""Share of the frame's larger side, rounded down to whole pixels (6 on a 640 × 480 frame): a
region's pixel this close to the border of the readings lies on it (a Kinect frame's
outermost rows and columns hold few readings, so a region cut by the frame often stops a few
pixels short of the last one)."""


def band_pixels(shape: tuple[int, ...]) -> int:
    """Return the border band of a frame of this ``(H, W)`` shape, pixels.

    Examples
    --------
    >>> band_pixels((480, 640)), band_pixels((6, 6))
    (6, 0)
    """
    return int(BORDER_BAND * max(shape[:2]))


BORDER_MARGIN = 0.055
"""Share of the frame's larger side, rounded down to whole pixels (35 on a 640 × 480 frame):
the farthest from the image's edge that the first line with readings may lie and still be
the camera's border (`frame_bounds`).

Set from the sensor, not from any region: a Kinect-class structured-light camera's disparity
image leaves about 8 columns on one side without depth (its correlation window), and
registering depth onto the colour camera shifts it by ``f * b / z`` pixels (``f`` ≈ 525 px at
640 × 480, ``b`` ≈ 2.5 cm between the infrared and colour cameras): 26 px at the sensor's
near limit of 0.5 m. At most about 34 px of a side thus lack readings for the camera's sake;
a wider band without readings was removed by a filter (range, crop) or holds nothing the
sensor can measure, and the image's edge is the border there."""


def margin_pixels(shape: tuple[int, ...]) -> int:
    """Return the border margin of a frame of this ``(H, W)`` shape, pixels.

    Examples
    --------
    >>> margin_pixels((480, 640)), margin_pixels((6, 6))
    (35, 0)
    """
    return int(BORDER_MARGIN * max(shape[:2]))


_SCAN = 8  # lines looked at together when scanning for the first reading from an edge


def frame_bounds(depth: ArrayLike, *, margin: int | None = None) -> tuple[int, int, int, int]:
    """Return ``(top, bottom, left, right)``: the camera's border, the outermost rows and columns.

    On each side the first line (row or column, from that edge) holding a reading, when it
    lies at most ``margin`` lines inside the image; otherwise the image's edge (module
    docstring).

    Parameters
    ----------
    depth : (H, W) float, NaN = no reading
        The frame's depth (or the camera z of its organized cloud).
    margin : int, optional
        Lines (default: `margin_pixels`, 35 on a 640 × 480 frame).

    Returns
    -------
    tuple of int
        Inclusive bounds; a frame without any reading near an edge gives that edge, one
        without any reading ``(0, H - 1, 0, W - 1)``.

    Examples
    --------
    >>> z = np.full((10, 12), np.nan); z[1:, 0:9] = 1.0  # 1 empty row, 3 empty columns
    >>> frame_bounds(z, margin=2)  # the empty columns lie beyond the margin: the edge counts
    (1, 9, 0, 11)
    >>> frame_bounds(z, margin=3)
    (1, 9, 0, 8)
    """
    z = np.asarray(depth)
    if z.ndim != 2 or z.size == 0:
        raise InputError(f"depth must be a non-empty (H, W) array; got shape {z.shape}")
    h, w = z.shape
    m = max(margin_pixels(z.shape) if margin is None else int(margin), 0)
    top, bottom = _first_reading(z, m), _first_reading(z[::-1], m)
    left, right = _first_reading(z.T, m), _first_reading(z.T[::-1], m)
    return top, h - 1 - bottom, left, w - 1 - right


def _first_reading(lines: np.ndarray, margin: int) -> int:
    """Index of the first line (axis 0) holding a finite value if at most ``margin``; else 0."""
    stop = min(margin + 1, lines.shape[0])
    for lo in range(0, stop, _SCAN):
        hit = np.isfinite(lines[lo : min(lo + _SCAN, stop)]).any(axis=1)
        if hit.any():
            return lo + int(hit.argmax())
    return 0


def border_cut(
    labels: ArrayLike,
    pixels: ArrayLike,
    starts: ArrayLike,
    bounds: tuple[int, int, int, int] | None = None,
    *,
    band: int | None = None,
) -> np.ndarray:
    """Return ``(R,)`` float64: the share of each region's bounding-box side the border cuts.

    Parameters
    ----------
    labels : (H, W) int
        Region labels ``1..R``, 0 = no region.
    pixels : (M,) int
        Flat pixel indices (row-major) of the regions, region after region, as the pipeline
        sorts them.
    starts : (R + 1,) int
        Region *r* (label ``r + 1``) is ``pixels[starts[r]:starts[r + 1]]``.
    bounds : (top, bottom, left, right) or None
        The camera's border (`frame_bounds`); None: the image's edges.
    band : int, optional
        Pixels within this distance of a bound lie on the border (default: `band_pixels`).

    Returns
    -------
    (R,) float64
        In ``[0, 1]`` (module docstring).

    Examples
    --------
    >>> labels = np.zeros((5, 5), np.int32); labels[1:4, 0] = 1  # cut by the left border
    >>> border_cut(labels, np.flatnonzero(labels.ravel()), [0, 3], band=0).tolist()
    [1.0]
    """
    image = np.asarray(labels)
    if image.ndim != 2:
        raise InputError(f"labels must be an (H, W) array; got shape {image.shape}")
    flat = np.asarray(pixels, dtype=np.int64).reshape(-1)
    first = np.asarray(starts, dtype=np.int64).reshape(-1)
    n, (h, w) = first.size - 1, image.shape
    b = band_pixels(image.shape) if band is None else band
    cut = _cut_lengths(image, n, (0, h - 1, 0, w - 1) if bounds is None else bounds, b)
    out = np.zeros(n)
    reach = np.flatnonzero(cut.any(axis=1))
    if reach.size == 0:
        return out
    # the bounding boxes of the regions that reach the border, from their pixels only
    mine = np.concatenate([flat[first[r] : first[r + 1]] for r in reach])
    rows, cols = np.divmod(mine, w)
    seg = np.cumsum(np.r_[0, first[reach + 1] - first[reach]])[:-1]
    height = np.maximum.reduceat(rows, seg) - np.minimum.reduceat(rows, seg) + 1
    width = np.maximum.reduceat(cols, seg) - np.minimum.reduceat(cols, seg) + 1
    out[reach] = np.minimum(np.maximum(cut[reach, 0] / width, cut[reach, 1] / height), 1.0)
    return out


def _cut_lengths(
    image: np.ndarray, n: int, bounds: tuple[int, int, int, int], band: int
) -> np.ndarray:
    """Return ``(R, 2)``: each region's longest stretch on a row border and on a column border.

    A stretch is counted in lines (columns along the top and bottom borders, rows along the
    left and right ones) in which the region has a pixel of the border's band.
    """
    top, bottom, left, right = bounds
    b = max(int(band), 0)
    strips = (  # one border line per row of each strip
        image[top : top + b + 1].T,
        image[max(bottom - b, 0) : bottom + 1].T,
        image[:, left : left + b + 1],
        image[:, max(right - b, 0) : right + 1],
    )
    n_lines = max(image.shape)
    keys = []
    for side, strip in enumerate(strips):
        line, depth = np.nonzero(strip)
        keys.append((strip[line, depth].astype(np.int64) * 4 + side) * n_lines + line)
    pairs = np.unique(np.concatenate(keys))  # each (region, side, line) once
    region_side, length = np.unique(pairs // n_lines, return_counts=True)
    cut = np.zeros((n, 2))
    np.maximum.at(cut, (region_side // 4 - 1, region_side % 4 // 2), length)
    return cut


def attached_share(
    labels: ArrayLike,
    depth: ArrayLike,
    n_regions: int | None = None,
    *,
    gap: float = ATTACHED_GAP,
    out: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Return ``(R,)`` float64: the share of each region's outline attached to another region.

    Parameters
    ----------
    labels : (H, W) int
        Region labels ``1..R``, 0 = no region (the support, no reading).
    depth : (H, W) float, metres, NaN = no reading
        The frame's depth (camera z).
    n_regions : int, optional
        ``R`` (default: the largest label).
    gap : float, default :data:`ATTACHED_GAP`
        Metres: a pair of outline pixels closer than this in depth is attached.
    out : ((H, W - 1) bool, (H - 1, W) bool), optional
        Scratch for the two shifted comparisons (a stream reuses them frame after frame).

    Returns
    -------
    (R,) float64
        In ``[0, 1]``; 0 for a region without outline (it fills the image).

    Examples
    --------
    >>> labels = np.array([[1, 1, 2, 2, 0, 3]])
    >>> depth = np.array([[1.0, 1.0, 1.005, 1.0, 1.0, 1.0]])
    >>> attached_share(labels, depth).tolist()  # 1 and 2 meet without a gap; 3 stands apart
    [1.0, 0.5, 0.0]
    """
    image, z = np.asarray(labels), np.asarray(depth)
    if image.ndim != 2 or z.shape != image.shape:
        raise InputError(
            f"labels and depth must be (H, W) arrays of one shape; got {image.shape}, {z.shape}"
        )
    n = int(image.max(initial=0)) if n_regions is None else int(n_regions)
    first, second = _outline_pairs(image, out)
    flat, zflat = image.reshape(-1), z.reshape(-1)
    a, b = flat[first], flat[second]
    with np.errstate(invalid="ignore"):  # NaN depth: no reading, never attached
        joined = (a > 0) & (b > 0) & (np.abs(zflat[first] - zflat[second]) < gap)
    total = np.bincount(a, minlength=n + 1) + np.bincount(b, minlength=n + 1)
    attached = np.bincount(a[joined], minlength=n + 1) + np.bincount(b[joined], minlength=n + 1)
    share: np.ndarray = attached[1 : n + 1] / np.maximum(total[1 : n + 1], 1)
    return share


def _outline_pairs(
    image: np.ndarray, out: tuple[np.ndarray, np.ndarray] | None
) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the two pixels of every 4-neighbour pair whose labels differ."""
    h, w = image.shape
    if out is None or out[0].shape != (h, w - 1) or out[1].shape != (h - 1, w):
        out = (np.empty((h, w - 1), bool), np.empty((h - 1, w), bool))
    across, down = out
    np.not_equal(image[:, 1:], image[:, :-1], out=across)
    np.not_equal(image[1:], image[:-1], out=down)
    k = np.flatnonzero(across)
    left = k // (w - 1) * w + k % (w - 1)  # the pair's left pixel
    above = np.flatnonzero(down)  # a (H - 1, W) index is the upper pixel's own
    return np.concatenate([left, above]), np.concatenate([left + 1, above + w])


def outline_shares(
    labels: ArrayLike,
    xyz: ArrayLike,
    n_regions: int,
    *,
    band: int | None = None,
    gap: float = ATTACHED_GAP,
    margin: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Return ``(border_cut, attached_share)`` of every region, ``(R,)`` float64 each.

    One compiled pass over the label image and the border bands: the same figures as
    `border_cut` (with the bounds of `frame_bounds`) and `attached_share`.

    Parameters
    ----------
    labels : (H, W) int32
        Region labels ``1..R``, 0 = no region.
    xyz : (H, W, 3) float32, metres, NaN = no reading
        The organized cloud (its z is the depth).
    n_regions : int
        ``R``.
    band, gap
        As in `border_cut` and `attached_share`.
    margin : int, optional
        As in `frame_bounds`.

    Examples
    --------
    >>> labels = np.array([[1, 1, 2, 2, 0, 3]], np.int32)
    >>> xyz = np.zeros((1, 6, 3), np.float32); xyz[..., 2] = [1.0, 1.0, 1.005, 1.0, 1.0, 1.0]
    >>> cut, attached = outline_shares(labels, xyz, 3, band=0)
    >>> cut.tolist(), attached.tolist()
    ([1.0, 1.0, 1.0], [1.0, 0.5, 0.0])
    """
    from rgbd_rbf.features._outline_kernels import frame_bounds_z, outline_counts

    image = np.ascontiguousarray(labels, dtype=np.int32)
    points = np.ascontiguousarray(xyz, dtype=np.float32)
    if image.ndim != 2 or points.shape != (*image.shape, 3):
        raise InputError(
            f"labels must be (H, W) and xyz (H, W, 3) of the same frame; got {image.shape}, "
            f"{points.shape}"
        )
    n = int(n_regions)
    lines = margin_pixels(image.shape) if margin is None else int(margin)
    # `frame_bounds` in one kernel (the same bounds: tested); it needs a pixel
    top, bottom, left, right = (
        frame_bounds_z(points[..., 2], max(lines, 0))
        if image.size
        else frame_bounds(points[..., 2], margin=margin)
    )
    total, attached, box, cut = outline_counts(
        image,
        points,
        n,
        float(gap),
        top,
        bottom,
        left,
        right,
        max(band_pixels(image.shape) if band is None else int(band), 0),
    )
    mine = slice(1, n + 1)
    height = np.maximum(box[mine, 1] - box[mine, 0] + 1, 1)
    width = np.maximum(box[mine, 3] - box[mine, 2] + 1, 1)
    border = np.minimum(np.maximum(cut[mine, 0] / width, cut[mine, 1] / height), 1.0)
    share: np.ndarray = attached[mine] / np.maximum(total[mine], 1)
    return border, share
