"""Association: find which observations are the same physical object.

Each observation (a segmented region in one view) has a centroid in its camera frame; with the
view's pose ``cam2world`` (4×4, from the robot's localisation, as on the paper's MiniRex robots
whose Kinect frame was calibrated into the robot frame, §VI-A) the centroids of all views live
in one shared frame, and observations closer than a distance *gate* are taken to be the same
object. Two observations of the same view are never merged: one view sees an object once.

The clustering is agglomerative over the pairs closer than the gate (found with a KD-tree),
in order of increasing distance, with that cannot-link constraint. ``linkage="complete"``
(default) merges two clusters only when *all* their cross pairs are within the gate, so that
a cluster's diameter never exceeds the gate; ``"single"`` merges on the closest pair and can
chain neighbouring objects together in clutter.

A centroid alone cannot tell that one view's region holds two objects another view saw apart
(the segmentation merged them): :func:`points_in_boxes` says which known positions lie inside
each region's 3-D box. A region's box holds the centroid of every part of the region whole (a
centroid is a convex combination of its points), so no margin is needed to find a part.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from scipy.spatial import cKDTree

from rgbd_rbf.errors import InputError

__all__ = ["associate", "centroids_to_world", "points_in_boxes"]


def _check_points(
    points: np.ndarray, name: str, fix: str = "drop observations without a centroid"
) -> np.ndarray:
    arr = np.asarray(points, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{name} must have shape (n, 3) in metres; got shape {arr.shape}.")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} contains NaN or inf; {fix}.")
    return arr


def centroids_to_world(centroids_cam: np.ndarray, cam2world: np.ndarray) -> np.ndarray:
    """Move observation centroids from their camera frames into the shared (world) frame.

    Parameters
    ----------
    centroids_cam : (n, 3) float
        Centroid of each observation in its camera frame, metres.
    cam2world : (4, 4) or (n, 4, 4) float
        Pose of the camera of each observation (one pose for all, or one per observation):
        ``points_world = R @ points_cam + t``.

    Returns
    -------
    centroids_world : (n, 3) float64
        The centroids in the shared frame, metres.

    Raises
    ------
    InputError
        On a bad shape.

    Examples
    --------
    >>> import numpy as np
    >>> cam2world = np.eye(4)
    >>> cam2world[:3, 3] = [1.0, 0.0, 0.0]
    >>> centroids_to_world(np.array([[0.0, 0.0, 2.0]]), cam2world)
    array([[1., 0., 2.]])
    """
    points_cam = _check_points(centroids_cam, "centroids_cam")
    poses = np.asarray(cam2world, dtype=float)
    if poses.shape == (4, 4):
        poses = np.broadcast_to(poses, (len(points_cam), 4, 4))
    if poses.shape != (len(points_cam), 4, 4):
        raise InputError(
            f"cam2world must have shape (4, 4) or (n, 4, 4) with n = {len(points_cam)}; "
            f"got shape {np.shape(cam2world)}."
        )
    points_world: np.ndarray = np.einsum("nij,nj->ni", poses[:, :3, :3], points_cam)
    points_world += poses[:, :3, 3]
    return points_world


def _check_gate(gate: float) -> float:
    gate = float(gate)
    if not np.isfinite(gate) or gate <= 0:
        raise InputError(f"gate must be a distance > 0 in metres; got {gate!r}.")
    return gate


def _check_views(view_ids: np.ndarray | None, n: int) -> np.ndarray:
    if view_ids is None:
        return np.arange(n)  # no constraint: every observation its own view
    views = np.asarray(view_ids)
    if views.shape != (n,):
        raise InputError(f"view_ids must have shape ({n},), one per centroid; got {views.shape}.")
    return np.unique(views, return_inverse=True)[1]


class _Clusters:
    """Union-find over observations that also tracks each cluster's members and views."""

    def __init__(self, views: np.ndarray) -> None:
        self.parent = np.arange(len(views))
        self.members: dict[int, list[int]] = {i: [i] for i in range(len(views))}
        self.views: dict[int, set[int]] = {i: {int(v)} for i, v in enumerate(views)}

    def root(self, i: int) -> int:
        while self.parent[i] != i:
            self.parent[i] = self.parent[self.parent[i]]  # path halving
            i = int(self.parent[i])
        return i

    def merge(self, a: int, b: int) -> None:
        if len(self.members[a]) < len(self.members[b]):
            a, b = b, a
        self.parent[b] = a
        self.members[a] += self.members.pop(b)
        self.views[a] |= self.views.pop(b)


def _within_gate(points: np.ndarray, a: list[int], b: list[int], gate: float) -> bool:
    """Whether every cross pair of clusters ``a`` and ``b`` is within the gate."""
    diff = points[a][:, None, :] - points[b][None, :, :]
    return bool((np.einsum("ijk,ijk->ij", diff, diff) <= gate * gate).all())


def associate(
    centroids_world: np.ndarray,
    *,
    gate: float = 0.1,
    view_ids: np.ndarray | None = None,
    linkage: Literal["complete", "single"] = "complete",
) -> np.ndarray:
    """Group observations into physical objects by position in a shared frame.

    Parameters
    ----------
    centroids_world : (n, 3) float
        Centroid of each observation in the shared frame (:func:`centroids_to_world`), metres.
    gate : float, default 0.1
        Largest distance, in metres, between two observations of one object.
    view_ids : (n,) array, optional
        The view (frame, robot capture) of each observation; observations of the same view are
        never grouped. ``None`` means every observation comes from its own view.
    linkage : {"complete", "single"}
        ``"complete"``: every pair inside a group is within the gate. ``"single"``: groups
        grow through chains of pairs within the gate.

    Returns
    -------
    group_ids : (n,) int64
        Group of each observation, ``0 … n_groups - 1`` in order of first appearance.

    Raises
    ------
    InputError
        On bad shapes, a gate ≤ 0 or an unknown linkage.

    Examples
    --------
    >>> import numpy as np
    >>> points = np.array([[0, 0, 1], [0.02, 0, 1], [1, 0, 1], [1.01, 0, 1]])
    >>> associate(points, gate=0.1, view_ids=[0, 1, 0, 1])
    array([0, 0, 1, 1])
    """
    points = _check_points(centroids_world, "centroids_world")
    gate = _check_gate(gate)
    views = _check_views(view_ids, len(points))
    if linkage not in ("complete", "single"):
        raise InputError(f"linkage must be 'complete' or 'single'; got {linkage!r}.")
    pairs = cKDTree(points).query_pairs(gate, output_type="ndarray")
    lengths = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    clusters = _Clusters(views)
    for i, j in pairs[np.argsort(lengths, kind="stable")]:
        a, b = clusters.root(int(i)), clusters.root(int(j))
        if a == b or clusters.views[a] & clusters.views[b]:
            continue  # already together, or one view would hold the object twice
        if linkage == "single" or _within_gate(
            points, clusters.members[a], clusters.members[b], gate
        ):
            clusters.merge(a, b)
    roots = np.array([clusters.root(i) for i in range(len(points))], dtype=np.int64)
    return _first_appearance(roots)


def _first_appearance(labels: np.ndarray) -> np.ndarray:
    """Relabel ``labels`` as 0, 1, … in order of first appearance."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse].astype(np.int64)


def points_in_boxes(
    points: np.ndarray, centers: np.ndarray, axes: np.ndarray, sizes: np.ndarray
) -> np.ndarray:
    """Which points lie inside which oriented boxes (faces included).

    Parameters
    ----------
    points : (m, 3) float
        Positions, metres, in the frame of the boxes.
    centers : (n, 3) float
        Box centres, metres.
    axes : (n, 3, 3) float
        Each box's axes as columns (a rotation ``box2frame``, as `rgbd_rbf.features.OrientedBox`).
    sizes : (n, 3) float
        Extents along the box axes, metres.

    Returns
    -------
    inside : (m, n) bool
        ``inside[i, j]``: point ``i`` lies in box ``j``.

    Raises
    ------
    InputError
        On bad shapes or non-finite values.

    Examples
    --------
    >>> import numpy as np
    >>> points = np.array([[0.05, 0.0, 1.0], [0.3, 0.0, 1.0]])
    >>> box = dict(centers=[[0, 0, 1.0]], axes=[np.eye(3)], sizes=[[0.2, 0.1, 0.1]])
    >>> points_in_boxes(points, **box).ravel().tolist()
    [True, False]
    """
    pts = _check_points(points, "points", "give finite positions")
    mids = _check_points(centers, "centers", "give boxes of finite points")
    extents = _check_points(sizes, "sizes", "give boxes of finite points")
    frames = np.asarray(axes, dtype=float)
    if frames.shape != (len(mids), 3, 3) or extents.shape != mids.shape:
        raise InputError(
            f"axes must have shape ({len(mids)}, 3, 3) and sizes ({len(mids)}, 3), one per box; "
            f"got shapes {frames.shape} and {extents.shape}."
        )
    # each point in each box's own axes: (m, n, 3)
    local = np.einsum("nij,mni->mnj", frames, pts[:, None, :] - mids[None, :, :])
    # a point on a face sits there up to rounding: a micrometre of slack
    inside: np.ndarray = (np.abs(local) <= extents / 2 + 1e-6).all(axis=2)
    return inside
