"""What the pipeline returns: a segmented `Scene` and its `DetectedObject` regions.

Re-exported by `rgbd_rbf.recognition.pipeline`, where they are documented for users.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["DetectedObject", "Scene"]


@dataclass(frozen=True, eq=False)
class Scene:
    """A segmented frame.

    Attributes
    ----------
    labels : (H, W) int32
        0 = no region, 1..R regions in raster order of their first pixel.
    xyz : (H, W, 3) float32, metres, NaN = no point
    rgb : (H, W, 3) uint8, or None
    plane_inliers : (H, W) bool, or None
        Pixels removed as support planes; None when no plane was removed.
    planes : tuple of SupportPlane, or None
        The support surfaces removed, the dominant one first (convexity mode); None in the
        depth-gap mode, whose one plane is ``plane_inliers``.

    Examples
    --------
    >>> labels = np.array([[1, 1, 0], [0, 2, 2]], np.int32)
    >>> scene = Scene(labels, np.zeros((2, 3, 3), np.float32), None, None)
    >>> scene.n_regions, scene.plane_inliers is None
    (2, True)
    """

    labels: np.ndarray
    xyz: np.ndarray
    rgb: np.ndarray | None
    plane_inliers: np.ndarray | None
    planes: tuple[Any, ...] | None = None

    @property
    def n_regions(self) -> int:
        """Number of regions R."""
        return int(self.labels.max(initial=0))

    def region_pixels(self, region: int) -> np.ndarray:
        """Return flat pixel indices ``(n,) int64`` of one region (1-based label).

        Examples
        --------
        >>> labels = np.array([[1, 1, 0], [0, 2, 2]], np.int32)
        >>> Scene(labels, np.zeros((2, 3, 3), np.float32), None, None).region_pixels(2).tolist()
        [4, 5]
        """
        return np.flatnonzero(self.labels.ravel() == region)


@dataclass(frozen=True, eq=False)
class DetectedObject:
    """One region of a frame with its signature and label set.

    Attributes
    ----------
    region : int
        Its label in ``Scene.labels``.
    indices : (n,) int64
        Flat pixel indices into the ``(H, W)`` frame.
    shape : (int, int)
        ``(H, W)`` of the frame.
    points : (n, 3) float32, metres, camera frame
    colors : (n, 3) uint8
    signature : (12,) or (17,) float64
        The region's signature as the model reads it (with the five surface cues appended
        for a model trained on them; NaN cues for a region not classified).
    label_set : tuple of str
        Classes whose network accepts the object (may be empty: rejected).
    scores : (K,) float64
        ``model.decision_function`` for this object, in the order of ``classes``; NaN for a
        background region (not classified).
    classes : (K,) labels
    background : str
        Why the region is no object (``"far"``, ``"large"``, ``"flat"``, ``"floating"``,
        ``"small"``, ``"cut"``, ``"thin"``, ``"attached"``:
        `rgbd_rbf.features.BACKGROUND_REASONS`; ``"score"``: marked by a
        `rgbd_rbf.features.BackgroundScore`), or ``""`` for an object-like region, which was
        classified.

    Examples
    --------
    >>> pts = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.1) for z in (1, 1.05)])
    >>> obj = DetectedObject(1, np.arange(8), (2, 4), pts.astype(np.float32),
    ...                      np.zeros((8, 3), np.uint8), np.zeros(12), ("cup",),
    ...                      np.array([0.9, 0.2]), np.array(["cup", "box"]))
    >>> int(obj.mask.sum()), obj.mask.shape, obj.label_set
    (8, (2, 4), ('cup',))
    """

    region: int
    indices: np.ndarray
    shape: tuple[int, int]
    points: np.ndarray
    colors: np.ndarray
    signature: np.ndarray
    label_set: tuple[str, ...]
    scores: np.ndarray
    classes: np.ndarray
    background: str = ""

    @property
    def is_object(self) -> bool:
        """Whether the region is object-like (classified), not background."""
        return not self.background

    @property
    def mask(self) -> np.ndarray:
        """``(H, W) bool``: the object's pixels."""
        out = np.zeros(self.shape[0] * self.shape[1], dtype=bool)
        out[self.indices] = True
        return out.reshape(self.shape)

    def box(self) -> Any:
        """Return the `rgbd_rbf.features.OrientedBox` of the points (camera frame, metres).

        Examples
        --------
        >>> pts = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.1) for z in (1, 1.05)])
        >>> obj = DetectedObject(1, np.arange(8), (2, 4), pts.astype(np.float32),
        ...                      np.zeros((8, 3), np.uint8), np.zeros(12), ("cup",),
        ...                      np.array([0.9, 0.2]), np.array(["cup", "box"]))
        >>> box = obj.box()  # the points are the corners of a 20 x 10 x 5 cm box
        >>> box.size.round(3).tolist(), box.centroid.round(3).tolist()
        ([0.2, 0.1, 0.05], [0.1, 0.05, 1.025])
        """
        from rgbd_rbf.features.box import oriented_box

        return oriented_box(self.points)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON form (without the pixel arrays); centroid and box in metres.

        Examples
        --------
        >>> pts = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.1) for z in (1, 1.05)])
        >>> obj = DetectedObject(1, np.arange(8), (2, 4), pts.astype(np.float32),
        ...                      np.zeros((8, 3), np.uint8), np.zeros(12), ("cup",),
        ...                      np.array([0.9, 0.2]), np.array(["cup", "box"]))
        >>> d = obj.to_dict()
        >>> d["n_points"], d["labels"], d["scores"], d["box_m"]["size"], d["is_object"]
        (8, ['cup'], {'cup': 0.9, 'box': 0.2}, [0.2, 0.1, 0.05], True)

        A background region has no scores (it was not classified) and says why:

        >>> from dataclasses import replace
        >>> flat = replace(obj, label_set=(), scores=np.full(2, np.nan), background="flat")
        >>> d = flat.to_dict()
        >>> d["is_object"], d["background"], d["labels"], d["scores"]
        (False, 'flat', [], {})
        """
        box = self.box()
        scores = zip(self.classes, self.scores, strict=True) if self.is_object else ()
        return {
            "region": self.region,
            "n_points": int(self.indices.size),
            "is_object": self.is_object,
            "background": self.background or None,
            "labels": list(self.label_set),
            "scores": {str(c): float(s) for c, s in scores},
            "signature": [float(v) for v in self.signature],
            "centroid_m": [round(float(v), 5) for v in box.centroid],
            "box_m": box.to_dict(),
        }
