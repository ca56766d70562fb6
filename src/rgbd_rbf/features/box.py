"""The 3-D box of a region in metres: its centroid and the box along its principal axes.

What a robot needs to act on a detected object (and what ``vision_msgs/BoundingBox3D``
carries): the centre, the orientation and the size of the box aligned with the region's PCA
axes (the box whose extents are the signature's size feature, paper §IV i).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.features.shape import centred_axes

__all__ = ["OrientedBox", "oriented_box"]


@dataclass(frozen=True, eq=False)
class OrientedBox:
    """A box aligned with a region's principal axes, in the frame of its points.

    Attributes
    ----------
    centroid : (3,) float64, metres
        Mean of the region's points (not the box centre: a half-seen object's points crowd on
        its visible side).
    center : (3,) float64, metres
        Centre of the box.
    axes : (3, 3) float64
        The box axes as columns, a right-handed rotation (``box2frame``): the principal axes
        by decreasing variance, each turned so that its largest component is positive.
    size : (3,) float64, metres
        Extents along the three axes.

    Examples
    --------
    >>> corners = np.array([[x, y, z] for x in (0, 3.0) for y in (0, 2.0) for z in (1, 2.0)])
    >>> box = oriented_box(corners)
    >>> box.center.round(6).tolist(), box.size.round(6).tolist()
    ([1.5, 1.0, 1.5], [3.0, 2.0, 1.0])
    """

    centroid: np.ndarray
    center: np.ndarray
    axes: np.ndarray
    size: np.ndarray

    def quaternion(self) -> np.ndarray:
        """Return the orientation of the box axes as a quaternion ``(4,) (x, y, z, w)``.

        Examples
        --------
        >>> corners = np.array([[x, y, z] for x in (0, 0.4) for y in (0, 0.2) for z in (1, 1.1)])
        >>> box = oriented_box(corners)
        >>> float(np.linalg.norm(box.quaternion()))
        1.0
        """
        from rgbd_rbf.geometry.quaternions import matrix_to_quaternion

        return matrix_to_quaternion(self.axes)

    def to_dict(self) -> dict[str, Any]:
        """JSON form, metres: ``center``, ``size``, ``orientation_xyzw``.

        Examples
        --------
        >>> corners = np.array([[x, y, z] for x in (0, 0.4) for y in (0, 0.2) for z in (1, 1.1)])
        >>> box = oriented_box(corners)
        >>> box.to_dict()["size"]
        [0.4, 0.2, 0.1]
        """
        return {
            "center": [round(float(v), 5) for v in self.center],
            "size": [round(float(v), 5) for v in self.size],
            "orientation_xyzw": [round(float(v), 6) for v in self.quaternion()],
        }


def oriented_box(points: np.ndarray) -> OrientedBox:
    """Return the `OrientedBox` of a region's points (rows with a NaN are left out).

    Parameters
    ----------
    points : (N, 3) float, metres
        The region's points; at least one finite row.

    Raises
    ------
    InputError
        If ``points`` is not ``(N, 3)`` or has no finite row.

    Examples
    --------
    >>> oriented_box(np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0]])).size.round(6).tolist()
    [0.2, 0.0, 0.0]
    """
    pts = _check_points(points)
    # the mean and the centred points of the PCA, reused: the same numbers as computing them
    # again, at a live node's rate of a dozen boxes a frame
    centroid, centred, _, axes = centred_axes(pts)
    for k in (0, 1):  # a fixed sign: the box does not flip between frames
        if axes[np.argmax(np.abs(axes[:, k])), k] < 0:
            axes[:, k] = -axes[:, k]
    axes[:, 2] = np.cross(axes[:, 0], axes[:, 1])  # right-handed
    lo, hi = _extents(centred @ axes)
    return OrientedBox(centroid, centroid + axes @ ((lo + hi) / 2), axes, hi - lo)


def _extents(projected: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``projected.min(axis=0), projected.max(axis=0)`` of ``(N, 3)`` points, bit for bit.

    Over the rows of the transposed copy numpy's reductions run along contiguous memory, ten
    times faster than down the columns of three. The extreme is the same number in any order,
    and the same bits unless it is a zero (the sign of zero depends on which one is met first)
    or a NaN: then the columns' own order decides, as it always did.
    """
    rows = np.ascontiguousarray(projected.T)
    lo, hi = rows.min(axis=1), rows.max(axis=1)
    if not (lo.all() and hi.all()) or np.isnan(lo).any() or np.isnan(hi).any():
        lo, hi = projected.min(axis=0), projected.max(axis=0)
    return lo, hi


def _check_points(points: np.ndarray) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError(f"points must have shape (N, 3) in metres; got shape {pts.shape}")
    # a region's points are all finite as a rule: then no row test nor copy, only the C order
    # a selection gives (the order numpy's column sums follow)
    finite = np.isfinite(pts)
    pts = np.ascontiguousarray(pts) if finite.all() else pts[finite.all(axis=1)]
    if not len(pts):
        raise InputError("points hold no finite row: a box needs at least one point")
    return pts
