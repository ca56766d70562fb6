"""The whole frame in one call: segmentation, signatures, label sets (paper Fig. 1).

``recognize(frame, model)`` removes the dominant support plane, cuts the rest of the organized
cloud into depth-gap regions (§III), computes each region's 12-number signature (§IV) and asks
the RBF networks for its label set (§V-B).

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.io import PointCloud
>>> xyz = np.full((4, 6, 3), np.nan, np.float32)
>>> xyz[1:3, 1:3] = [0.0, 0.0, 1.0]
>>> from rgbd_rbf.pipeline import segment
>>> scene = segment(PointCloud(xyz=xyz, rgb=np.zeros((4, 6, 3), np.uint8)),
...                 remove_plane=False, min_size=1)
>>> scene.n_regions, scene.region_pixels(1).tolist()
(1, [7, 8, 13, 14])
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["DetectedObject", "Scene", "frame_arrays", "recognize", "segment"]

#: Segmentation options accepted by ``segment`` / ``recognize`` (those of
#: ``rgbd_rbf.segmentation.segment_frame``, whose defaults — tuned on the mOSD learn frames —
#: are the ones a user gets: plane removal on, 1 cm gap, 200-pixel regions at least).
SEGMENT_OPTIONS = (
    "max_gap",
    "remove_plane",
    "plane_distance",
    "min_size",
    "max_size",
    "connectivity",
    "mode",
    "previous_plane",
    "random_state",
)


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
        Pixels removed as the support plane; None when no plane was removed.
    """

    labels: np.ndarray
    xyz: np.ndarray
    rgb: np.ndarray | None
    plane_inliers: np.ndarray | None

    @property
    def n_regions(self) -> int:
        """Number of regions R."""
        return int(self.labels.max(initial=0))

    def region_pixels(self, region: int) -> np.ndarray:
        """Return flat pixel indices ``(n,) int64`` of one region (1-based label)."""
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
    signature : (12,) float64
    label_set : tuple of str
        Classes whose network accepts the object (may be empty: rejected).
    scores : (K,) float64
        ``model.decision_function`` for this object, in the order of ``classes``.
    classes : (K,) labels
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

    @property
    def mask(self) -> np.ndarray:
        """``(H, W) bool``: the object's pixels."""
        out = np.zeros(self.shape[0] * self.shape[1], dtype=bool)
        out[self.indices] = True
        return out.reshape(self.shape)

    def to_dict(self) -> dict[str, Any]:
        """Return the JSON form (without the pixel arrays)."""
        return {
            "region": self.region,
            "n_points": int(self.indices.size),
            "labels": list(self.label_set),
            "scores": {str(c): float(s) for c, s in zip(self.classes, self.scores, strict=True)},
            "signature": [float(v) for v in self.signature],
        }


def frame_arrays(frame: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """Return ``(xyz (H, W, 3) float32 metres, rgb (H, W, 3) uint8 or None)`` of a frame.

    Parameters
    ----------
    frame : PointCloud or RGBDFrame
        An organized cloud (``read_pcd``) or a depth + colour frame (``read_rgbd``).

    Raises
    ------
    InputError
        If the cloud is not organized, or ``frame`` is neither kind.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud
    >>> frame_arrays(PointCloud(xyz=np.zeros((2, 2, 3), np.float32)))[0].shape
    (2, 2, 3)
    """
    if hasattr(frame, "depth") and hasattr(frame, "intrinsics"):
        from rgbd_rbf.geometry import backproject

        return backproject(frame.depth, frame.intrinsics), frame.color
    xyz = getattr(frame, "xyz", None)
    if xyz is None:
        raise InputError(
            f"a frame must be a PointCloud (read_pcd) or an RGBDFrame (read_rgbd); "
            f"got {type(frame).__name__}"
        )
    if np.ndim(xyz) != 3:
        raise InputError(
            f"segmentation needs an organized cloud (H, W, 3); got points of shape "
            f"{np.shape(xyz)} (an unorganized cloud is one object: classify it directly)"
        )
    return np.asarray(xyz, dtype=np.float32), getattr(frame, "rgb", None)


def segment(frame: Any, **options: Any) -> Scene:
    """Remove the support plane and cut a frame into depth-gap regions.

    Parameters
    ----------
    frame : PointCloud or RGBDFrame
    **options
        Those of :func:`rgbd_rbf.segmentation.segment_frame` (:data:`SEGMENT_OPTIONS`):
        ``max_gap`` (metres), ``remove_plane`` (default True), ``plane_distance`` (metres),
        ``min_size`` / ``max_size`` (pixels), ``connectivity``, ``mode``, ``random_state`` …

    Returns
    -------
    Scene

    Raises
    ------
    InputError
        Unknown option, or a frame that is not organized.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud
    >>> xyz = np.zeros((3, 3, 3), np.float32); xyz[..., 2] = 1.0
    >>> segment(PointCloud(xyz=xyz), remove_plane=False, min_size=1).n_regions
    1
    """
    unknown = sorted(set(options) - set(SEGMENT_OPTIONS))
    if unknown:
        raise InputError(f"unknown option(s) {unknown}; expected some of {list(SEGMENT_OPTIONS)}")
    xyz, rgb = frame_arrays(frame)
    from rgbd_rbf.segmentation import segment_frame

    result = segment_frame(xyz, **options)
    plane = None if result.plane is None else np.asarray(result.plane.inliers)
    return Scene(labels=result.labels, xyz=xyz, rgb=rgb, plane_inliers=plane)


def recognize(frame: Any, model: Any, **options: Any) -> list[DetectedObject]:
    """Segment a frame and give every region its label set.

    Parameters
    ----------
    frame : PointCloud or RGBDFrame
        What ``read_pcd`` or ``read_rgbd`` returns (organized).
    model : fitted RBFSetClassifier
        Trained on signatures computed with the same ``units`` and ``colour``.
    **options
        Segmentation options of :func:`segment`, plus ``units`` (``"si"``) and ``colour``
        (``"cartesian"``) of the signature, passed to ``compute_signatures``.

    Returns
    -------
    list of DetectedObject
        One per region, in the order of the region labels.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> from rgbd_rbf.io import PointCloud
    >>> rng = np.random.default_rng(0)
    >>> model = RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)
    >>> xyz = np.full((6, 6, 3), np.nan, np.float32)
    >>> xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
    >>> objs = recognize(PointCloud(xyz=xyz, rgb=np.zeros((6, 6, 3), np.uint8)), model,
    ...                  remove_plane=False, min_size=1)
    >>> len(objs), objs[0].indices.size
    (1, 9)
    """
    sig_opts = {k: options.pop(k) for k in ("units", "colour") if k in options}
    scene = segment(frame, **options)
    if scene.n_regions == 0:
        return []
    rgb = scene.rgb if scene.rgb is not None else np.zeros(scene.xyz.shape, np.uint8)
    from rgbd_rbf.features import compute_signatures

    flat_xyz, flat_rgb = scene.xyz.reshape(-1, 3), rgb.reshape(-1, 3)
    pixels = [scene.region_pixels(r) for r in range(1, scene.n_regions + 1)]
    signatures = compute_signatures(
        [flat_xyz[p] for p in pixels], [flat_rgb[p] for p in pixels], **sig_opts
    )
    sets = np.asarray(model.predict_set(signatures))
    scores = np.asarray(model.decision_function(signatures), dtype=float)
    classes = np.asarray(model.classes_)
    return [
        DetectedObject(
            region=r + 1,
            indices=p,
            shape=scene.labels.shape,
            points=flat_xyz[p],
            colors=flat_rgb[p],
            signature=signatures[r],
            label_set=tuple(str(c) for c in classes[sets[r]]),
            scores=scores[r],
            classes=classes,
        )
        for r, p in enumerate(pixels)
    ]
