"""The whole frame in one call: segmentation, signatures, label sets (paper Fig. 1).

``recognize(frame, model)`` removes every support surface (floor, table, shelf), cuts the rest
of the organized cloud into regions parted by depth gaps (§III) and concave creases (so that
touching objects come apart; ``mode="depth-gap"`` keeps the paper's PCL-identical depth-gap
regions), computes each region's 12-number signature (§IV) and asks the RBF networks for its
label set (§V-B).

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.io import PointCloud
>>> xyz = np.full((4, 6, 3), np.nan, np.float32)
>>> xyz[1:3, 1:3] = [0.0, 0.0, 1.0]
>>> from rgbd_rbf.recognition.pipeline import segment
>>> scene = segment(PointCloud(xyz=xyz, rgb=np.zeros((4, 6, 3), np.uint8)),
...                 remove_plane=False, min_size=1)
>>> scene.n_regions, scene.region_pixels(1).tolist()
(1, [7, 8, 13, 14])
"""

from __future__ import annotations

from itertools import compress
from time import perf_counter
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import Frame, PointCloud, as_frame
from rgbd_rbf.recognition._background import (
    BACKGROUND_MODES,
    BACKGROUND_OPTIONS,
    check_background,
    region_reasons,
    support_of,
)
from rgbd_rbf.recognition._frames import frame_arrays, frame_points
from rgbd_rbf.recognition._results import DetectedObject, Scene
from rgbd_rbf.recognition._scratch import FrameScratch
from rgbd_rbf.recognition._segment_options import (
    CONVEXITY_OPTIONS,
    DEPTH_GAP_OPTIONS,
    MODES,
    removed_planes,
    segment_convex_mode,
    split_mode,
)
from rgbd_rbf.recognition._signatures import (
    SIGNATURE_OPTIONS,
    check_width,
    signature_options,
    with_surface_cues,
)

if TYPE_CHECKING:
    from rgbd_rbf.features import RegionGeometry

__all__ = [
    "BACKGROUND_MODES",
    "BACKGROUND_OPTIONS",
    "CONVEXITY_OPTIONS",
    "DEPTH_GAP_OPTIONS",
    "MODES",
    "SEGMENT_OPTIONS",
    "STAGES",
    "DetectedObject",
    "FrameRecognizer",
    "Scene",
    "frame_arrays",
    "label_sets",
    "recognize",
    "segment",
]

#: Stages timed by `FrameRecognizer` (seconds each, in this order; ``"load"`` only on a stream
#: of files): reading, back-projection (RGB-D frames), support-plane removal, depth-gap
#: segmentation, the region signatures, the background tests, one batched classifier call,
#: building the objects.
STAGES = (
    "load",
    "backprojection",
    "plane",
    "segmentation",
    "signatures",
    "background",
    "classification",
    "objects",
)

#: Segmentation options accepted by ``segment`` / ``recognize``; their defaults are those of
#: the functions named above (tuned on mOSD frames, see each function).
SEGMENT_OPTIONS = (
    "mode",
    "max_gap",
    "remove_plane",
    "plane_distance",
    "min_size",
    "previous_plane",
    "random_state",
    *DEPTH_GAP_OPTIONS,
    *CONVEXITY_OPTIONS,
)


def segment(frame: Frame | PointCloud, **options: Any) -> Scene:
    """Remove the support surfaces and cut a frame into regions, one per object.

    Also ``rgbd_rbf.segment``.

    Parameters
    ----------
    frame : Frame or PointCloud
        What ``read_frame`` returns, or an organized cloud (``read_pcd``).
    **options
        :data:`SEGMENT_OPTIONS`. ``mode``: ``"convexity"`` (default) removes every support
        surface (`rgbd_rbf.segmentation.remove_support_planes`: ``plane_distance``,
        ``max_planes``, ``min_area``, ``max_tilt``, ``enclosed``, ``neck``,
        ``random_state``; ``remove_plane=False`` removes none) and parts regions at depth
        gaps and concave creases (`rgbd_rbf.segmentation.segment_convex`: ``max_gap``,
        ``min_size``, ``normal_step``, ``crease_reach``, ``crease_angle``, ``crease_gap``,
        ``min_seed``, ``grow_iterations``, ``min_bridges``, ``bridge_angle``,
        ``bridge_gap``, ``crease_width``, ``merge_share``, and the container join,
        ``container_depth``, ``container_width``, ``container_share``, ``container_rim``,
        ``container_above``, ``container_min_step``, ``container_bend``, measured from the
        dominant support; ``container_depth=0`` turns it off). ``"depth-gap"`` is the
        paper's PCL-identical segmentation (`rgbd_rbf.segmentation.segment_frame`:
        ``max_gap``, ``remove_plane``, ``plane_distance``, ``min_size``, ``max_size``,
        ``connectivity``, ``random_state``);
        ``"euclidean"`` and ``"depth"`` are the depth gap with that comparator.

    Returns
    -------
    Scene
        ``labels`` (H, W) int32, 0 = no region; ``planes``: the support surfaces removed.

    Raises
    ------
    InputError
        Unknown option or mode, an option of the other mode, or a frame that is not organized.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud
    >>> xyz = np.zeros((3, 3, 3), np.float32); xyz[..., 2] = 1.0
    >>> segment(PointCloud(xyz=xyz), remove_plane=False, min_size=1).n_regions
    1
    >>> segment(PointCloud(xyz=xyz), mode="depth-gap", remove_plane=False, min_size=1).planes
    """
    _check_options(options, SEGMENT_OPTIONS)
    xyz, rgb = frame_arrays(frame)
    mode, options = split_mode(options)
    if mode == "convexity":
        labels, planes = segment_convex_mode(xyz, options)
        return Scene(
            labels=labels, xyz=xyz, rgb=rgb, plane_inliers=removed_planes(planes), planes=planes
        )
    from rgbd_rbf.segmentation import segment_frame

    result = segment_frame(xyz, **options)
    plane = None if result.plane is None else np.asarray(result.plane.inliers)
    return Scene(labels=result.labels, xyz=xyz, rgb=rgb, plane_inliers=plane)


def _check_options(options: dict[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise InputError(f"unknown option(s) {unknown}; expected some of {list(allowed)}")


def recognize(frame: Frame | PointCloud, model: Any, **options: Any) -> list[DetectedObject]:
    """Segment a frame and give every region its label set.

    One pass of `FrameRecognizer`: the plane is fitted on a subsample and removed in one
    compiled pass, the regions labelled by a two-pass raster scan, their pixels sorted once by
    label (no per-region image scan), all signatures computed in one kernel call and all
    regions classified in one batched call.

    Parameters
    ----------
    frame : Frame or PointCloud
        What ``read_frame`` returns, or an organized cloud (``read_pcd``).
    model : TrainedModel or fitted RBFSetClassifier
        A `rgbd_rbf.TrainedModel` brings the ``units`` and ``colour`` of the signatures it was
        trained on (its ``signature_options``); a bare estimator needs them given in
        ``options`` when they are not the defaults.
    **options
        Segmentation options of :func:`segment`, plus ``units`` (``"si"``) and ``colour``
        (``"cartesian"``) of the signature, as in ``compute_signatures`` (given, they must be
        the model's own), and ``background`` (:data:`BACKGROUND_MODES`; default ``"mark"``,
        ``"keep"`` in the depth-gap mode) with ``background_rule`` (a
        `rgbd_rbf.features.BackgroundRule`, or a `rgbd_rbf.features.BackgroundScore`
        whose marked regions get the reason ``"score"``; default: in the convexity mode
        the shipped score `rgbd_rbf.features.default_background_score` when the model's
        signatures are in its units and colour, else
        `rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`): regions that are no object (too far,
        too large, flat on the support, floating above it, too small, cut by the frame's
        border, thin, attached to other regions without a depth gap) are not classified.

    Returns
    -------
    list of DetectedObject
        One per region, in the order of the region labels (``background="drop"``: the
        object-like ones only). A background region has ``is_object`` False, its reason in
        ``background``, an empty set and NaN scores.

    Raises
    ------
    InputError
        Unknown option, or a frame that is not organized.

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
    return FrameRecognizer(model, **options)(frame)


class FrameRecognizer:
    """`recognize` with its per-pixel buffers kept from one frame to the next.

    Made once for a stream and called on every frame: after the first frame of a given size no
    allocation proportional to the pixels happens (the label, mask, union-find, sort and
    back-projection buffers are reused; what a `DetectedObject` holds is proportional to its
    own pixels). With ``reuse_plane`` (default) the previous frame's plane is kept while it
    still holds its support on a subsample (`rgbd_rbf.segmentation.refine_plane`).

    Parameters
    ----------
    model : fitted RBFSetClassifier
    reuse_plane : bool, default True
        Pass each frame's plane to the next one.
    **options
        As in `recognize` (``previous_plane`` seeds the first frame).

    Attributes
    ----------
    timings : dict of str to float
        Seconds per stage of the last frame (keys from `STAGES`).
    plane : PlaneFit or None
        The last frame's support plane; ``plane.inliers`` is a reused buffer.
    planes : tuple of SupportPlane
        The last frame's removed supports (convexity mode); their masks are reused buffers.
    plane_reused : bool
        Whether the last frame kept the previous frame's plane.
    labels : (H, W) int32 or None
        The last frame's label image (a reused buffer: copy it to keep it).
    geometry : RegionGeometry or None
        What the background tests measured of the last frame's regions (one entry per
        region, in label order; `rgbd_rbf.features.RegionGeometry`); None with
        ``background="keep"``.

    Raises
    ------
    InputError
        Unknown option.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> from rgbd_rbf.io import PointCloud
    >>> model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)),
    ...                                ["a", "b"] * 10)
    >>> xyz = np.full((6, 6, 3), np.nan, np.float32); xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
    >>> run = FrameRecognizer(model, remove_plane=False, min_size=1)
    >>> [len(run(PointCloud(xyz=xyz))) for _ in range(2)], sorted(run.timings)[:3]
    ([1, 1], ['background', 'backprojection', 'classification'])
    """

    def __init__(self, model: Any, *, reuse_plane: bool = True, **options: Any) -> None:
        _check_options(options, SEGMENT_OPTIONS + SIGNATURE_OPTIONS + BACKGROUND_OPTIONS)
        self.model = model
        self.reuse_plane = reuse_plane
        self._signature = signature_options(model, options)
        # the surface cues are computed apart, for the regions classified only
        self._surface = bool(self._signature.pop("surface", False))
        check_width(model, self._surface)
        background = options.pop("background", None)
        rule = options.pop("background_rule", None)
        self._mode, options = split_mode(options)
        self._background, self._rule = check_background(
            background, rule, self._mode, self._signature
        )
        self._support: tuple[np.ndarray, float] | None = None
        self.geometry: RegionGeometry | None = None
        self.plane = options.pop("previous_plane", None)
        self._segment = options
        self.planes: tuple[Any, ...] = ()
        self.plane_reused = False
        self.timings: dict[str, float] = {}
        self.labels: np.ndarray | None = None
        self._buffers: FrameScratch | None = None

    def __call__(self, frame: Frame | PointCloud) -> list[DetectedObject]:
        """Recognize one frame; return its objects (see `recognize`)."""
        t0 = perf_counter()
        frame = as_frame(frame)
        buffers = self._buffers_for(frame)
        xyz, rgb = self._arrays(frame, buffers)
        t1 = perf_counter()
        if self._mode == "convexity":
            previous = self.plane if self.reuse_plane else None
            n, found = buffers.segment_convex(xyz, self._segment, previous)
            self.planes, self.plane_reused = found.planes, found.reused
            self.plane = found.dominant if self.reuse_plane else None
            first = found.planes[0] if found.planes and found.planes[0].dominant else None
        else:
            n, plane, self.plane_reused = buffers.segment(
                xyz, previous_plane=self.plane if self.reuse_plane else None, **self._segment
            )
            self.plane = plane if self.reuse_plane else None
            first = plane
        self._support = support_of(first)
        self.labels = buffers.labels
        self.timings = {"backprojection": t1 - t0, **buffers.timings}
        self.geometry = None
        objects = self._objects(xyz, rgb, buffers, n) if n else []
        return objects

    def _buffers_for(self, frame: Frame) -> FrameScratch:
        shape = frame.shape
        if self._buffers is None or self._buffers.shape != shape:
            self._buffers = FrameScratch(shape)
        return self._buffers

    @staticmethod
    def _arrays(frame: Frame, buffers: FrameScratch) -> tuple[np.ndarray, np.ndarray]:
        """``(xyz (H, W, 3) float32 C-contiguous, rgb (H, W, 3) uint8)`` of the frame.

        A depth frame is back-projected into the buffers; the colour's shape was checked when
        the frame was made.
        """
        out = None if frame.xyz is not None else buffers.xyz()
        xyz = np.ascontiguousarray(frame_points(frame, out))
        if frame.color is None:
            return xyz, buffers.black()
        return xyz, np.ascontiguousarray(frame.color)

    def _objects(
        self, xyz: np.ndarray, rgb: np.ndarray, buffers: FrameScratch, n: int
    ) -> list[DetectedObject]:
        from rgbd_rbf.features.signature import (
            gather_regions,
            signatures_from_labels,
            signatures_from_order,
        )

        t0 = perf_counter()
        starts = buffers.segmentation.starts
        m = int(starts[-1])
        order = buffers.order[:m].copy()  # the objects keep views of these three arrays
        points = np.empty((m, 3), dtype=np.float32)
        colors = np.empty((m, 3), dtype=np.uint8)
        gather_regions(xyz.reshape(-1, 3), rgb.reshape(-1, 3), order, points, colors)
        if self._signature.get("colour", "cartesian") == "cartesian":
            units = self._signature.get("units", "si")
            sigs = signatures_from_order(
                points, colors, buffers.arange(m), starts, units, buffers.cart(m)
            )
        else:  # the paper's degrees: the grouped numpy/numba path
            sigs = signatures_from_labels(xyz, rgb, buffers.labels, **self._signature)
        t1 = perf_counter()
        reasons = self._reasons(xyz, points, starts, sigs, buffers)
        t2 = perf_counter()
        if self._surface:
            sigs, reasons = with_surface_cues(points, starts, sigs, reasons)
        t3 = perf_counter()
        classes = np.asarray(self.model.classes_)
        scores, sets = _classify_objects(self.model, sigs, reasons == "", classes.size)
        t4 = perf_counter()
        names = [str(c) for c in classes]
        members = sets.tolist()  # one conversion, not a flatnonzero per region
        objects = []
        for r in range(n):
            if reasons[r] and self._background == "drop":
                continue
            lo, hi = starts[r], starts[r + 1]
            objects.append(
                DetectedObject(
                    region=r + 1,
                    indices=order[lo:hi],
                    shape=buffers.shape,
                    points=points[lo:hi],
                    colors=colors[lo:hi],
                    signature=sigs[r],
                    label_set=tuple(compress(names, members[r])),
                    scores=scores[r],
                    classes=classes,
                    background=str(reasons[r]),
                )
            )
        self.timings.update(
            signatures=t1 - t0 + (t3 - t2),
            background=t2 - t1,
            classification=t4 - t3,
            objects=perf_counter() - t4,
        )
        return objects

    def _reasons(
        self, xyz: np.ndarray, points: np.ndarray, starts: np.ndarray, sigs: np.ndarray,
        buffers: FrameScratch,
    ) -> np.ndarray:  # fmt: skip
        """``(R,)`` str: each region's background reason, ``""`` = object-like."""
        if self._background == "keep":
            self.geometry = None
            return np.full(len(starts) - 1, "", dtype=object)
        from rgbd_rbf.features import region_geometry
        from rgbd_rbf.features.background import box_thickness
        from rgbd_rbf.features.outline import outline_shares

        # the signature's first column is the box's longest side, in its units
        metres = 1e-3 if self._signature.get("units", "si") == "paper" else 1.0
        border, attached = outline_shares(buffers.labels, xyz, len(starts) - 1)
        self.geometry = region_geometry(
            points, starts, sigs[:, 0] * metres, self._support, out=buffers.heights(len(points)),
            border=border, thickness=box_thickness(sigs[:, :3]), attached=attached,
        )  # fmt: skip
        return region_reasons(self._rule, self.geometry, sigs, starts)


def _classify_objects(
    model: Any, sigs: np.ndarray, keep: np.ndarray, n_classes: int
) -> tuple[np.ndarray, np.ndarray]:
    """Scores and sets of the kept regions; the others get NaN scores and the empty set."""
    if keep.all():
        return label_sets(model, sigs)
    scores = np.full((sigs.shape[0], n_classes), np.nan)
    sets = np.zeros((sigs.shape[0], n_classes), dtype=bool)
    if keep.any():
        scores[keep], sets[keep] = label_sets(model, sigs[keep])
    return scores, sets


def label_sets(model: Any, signatures: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All regions' scores and label sets in one batched pass of the networks.

    The estimator's contract, ``predict_set(X) == (decision_function(X) >= 0.5)`` in every
    configuration, gives the sets from the scores: the networks are evaluated once.

    Parameters
    ----------
    model : fitted RBFSetClassifier
    signatures : (R, 12) float64

    Returns
    -------
    scores : (R, K) float64
        ``model.decision_function``, columns in the order of ``model.classes_``.
    sets : (R, K) bool
        ``model.predict_set``.

    Examples
    --------
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> model = RBFSetClassifier().fit([[0.0], [0.1], [0.2], [0.3]], [0, 0, 1, 1])
    >>> label_sets(model, np.array([[0.15], [9.0]]))[1].tolist()
    [[True, True], [False, False]]
    """
    from rgbd_rbf.classify import predictor_of

    # our own estimator's predictor (a TrainedModel's too) gives the same scores without
    # scikit-learn's input check, which cost more than the networks of a frame's regions
    predictor = predictor_of(model)
    scorer = model if predictor is None else predictor
    scores = np.asarray(scorer.decision_function(signatures), dtype=float)
    return scores, scores >= 0.5
