"""Objects followed across the frames of a stream, their label sets fused over time.

Each frame's detected objects are matched to the tracks by position with
:func:`rgbd_rbf.fusion.associate` (distance gate, complete linkage): the tracks' last positions
form one "view" and the frame's centroids another, so a group holds at most one track and one
observation. The segmentation may merge neighbouring objects into one region in some views and
not in others, so a centroid is not enough: a track left unmatched whose position lies in a
region's 3-D box (`rgbd_rbf.features.OrientedBox`) is taken as seen inside that merged region
(`Tracker.update`). It counts the view, keeps its position and label set, and stays open; so
does the track the merged region matched, if any (a merged region's centroid and set belong to
no one object). The price: an object taken away while a region covers its place (a larger
object put there) stays open as long as that region's box holds its position. Positions are
the objects' centroids in the camera frame, or in the world frame when the frame comes with a
pose (``cam2world``). **A camera-frame gate assumes a static (or slowly moving) camera**: with
a hand-held sweep the objects move in the camera frame between frames, and the gate must cover
that motion. A track's label set is the fusion of every view of its own region
(:func:`~rgbd_rbf.fusion.fuse_sets_intersection`, the paper's crossing, or a score rule of
:func:`~rgbd_rbf.fusion.fuse_scores`), kept as running counts and sums so that a frame costs the
same at frame 100,000 as at frame 10; a track not seen for ``max_missed`` frames is closed,
reported once and forgotten (memory stays flat on an endless stream).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ._tracker import FUSION_RULES, Track, Tracker

if TYPE_CHECKING:
    from rgbd_rbf.features import OrientedBox

__all__ = [
    "FUSION_RULES",
    "FrameHeader",
    "Track",
    "Tracker",
    "WatchedFrame",
    "follow",
    "track_summary",
    "watch",
]


@dataclass(frozen=True)
class FrameHeader:
    """Where and when a frame was taken: what a recording's message header and ``/tf`` give.

    Attributes
    ----------
    stamp_ns : int
        Header stamp of the depth image, nanoseconds since the epoch.
    frame_id : str
        The camera's frame (``header.frame_id`` of the depth image).
    cam2world : (4, 4) float64 or None
        Pose of the camera in the fixed frame (``--fixed-frame``), None when not asked.
    world_frame : str or None
        Name of that fixed frame.

    Examples
    --------
    >>> FrameHeader(1_000_000_000, "camera").cam2world is None
    True
    """

    stamp_ns: int
    frame_id: str
    cam2world: np.ndarray | None = None
    world_frame: str | None = None


@dataclass(frozen=True, eq=False)
class WatchedFrame:
    """One frame of :func:`watch`: its objects, their tracks and fused label sets.

    Attributes
    ----------
    index : int
    name : str
        File name or ``t=<seconds>`` of a bag frame.
    objects : list of DetectedObject
    track_ids : list of int
        Track of each object.
    labels : (H, W) int32
        Region image (may be a buffer the next frame overwrites: copy to keep).
    frame : Frame or PointCloud
    fused_labels : list of tuple of str
        Each object's track's label set fused over the views so far (this frame included).
    closed : list of Track
        Tracks closed at this frame (not seen for ``max_missed`` frames).
    header : FrameHeader or None
        Stamp, camera frame and pose, when the source gave them.
    boxes : list of OrientedBox
        Each object's box (``obj.box()``, camera frame), as the tracker saw it; empty when
        not given (`rgbd_rbf.ros.messages.frame_messages` then computes them).

    Examples
    --------
    >>> watched = WatchedFrame(3, "frame3.png", [], [], np.zeros((2, 2), np.int32), None)
    >>> watched.to_dict(), watched.header is None
    ({'frame': 3, 'name': 'frame3.png', 'objects': []}, True)
    """

    index: int
    name: str
    objects: list[Any]
    track_ids: list[int]
    labels: np.ndarray
    frame: Any
    fused_labels: list[tuple[str, ...]] = field(default_factory=list)
    closed: list[Track] = field(default_factory=list)
    header: FrameHeader | None = None
    boxes: list[OrientedBox] = field(default_factory=list)

    def to_dict(self, tracker: Tracker | None = None) -> dict[str, Any]:
        """JSON form: per object region, size, centroid, labels, track and fused labels.

        Tracks closed at this frame are listed under ``"closed"`` (`track_summary`).

        Examples
        --------
        >>> from rgbd_rbf.recognition.pipeline import DetectedObject
        >>> pts = np.array([[0, 0, 1], [0.02, 0, 1]], np.float32)
        >>> obj = DetectedObject(1, np.arange(2), (1, 2), pts, np.zeros((2, 3), np.uint8),
        ...                      np.zeros(12), ("a",), np.array([0.9]), np.array(["a"]))
        >>> t = Tracker(["a"])
        >>> ids = t.update(0, [pts.mean(axis=0)], [[True]], [[0.9]])
        >>> watched = WatchedFrame(0, "f.png", [obj], ids, np.ones((1, 2), np.int32), None,
        ...                        [tuple(t.labels(t.tracks[ids[0]]))])
        >>> watched.to_dict(t)["objects"]  # doctest: +NORMALIZE_WHITESPACE
        [{'track': 0, 'region': 1, 'n_points': 2, 'centroid_m': [0.01, 0.0, 1.0],
          'labels': ['a'], 'fused_labels': ['a']}]
        """
        objs = []
        for obj, tid, fused in zip(self.objects, self.track_ids, self.fused_labels, strict=True):
            objs.append(
                {
                    "track": tid,
                    "region": obj.region,
                    "n_points": int(obj.indices.size),
                    "centroid_m": [round(float(v), 4) for v in _centroid(obj)],
                    "labels": list(obj.label_set),
                    "fused_labels": list(fused),
                }
            )
        doc: dict[str, Any] = {"frame": self.index, "name": self.name, "objects": objs}
        if self.closed and tracker is not None:
            doc["closed"] = [track_summary(t, tracker) for t in self.closed]
        return doc


def track_summary(track: Track, tracker: Tracker) -> dict[str, Any]:
    """JSON form of one track: id, views, first and last frame, position, fused labels.

    Examples
    --------
    >>> t = Tracker(["a", "b"])
    >>> _ = t.update(0, [[0, 0, 1]], [[True, False]], [[0.9, 0.1]])
    >>> track_summary(t.tracks[0], t)["labels"]
    ['a']
    """
    return {
        "track": track.id,
        "views": track.n_views,
        "first_frame": track.first_frame,
        "last_frame": track.last_frame,
        "position_m": [round(float(v), 4) for v in track.position],
        "labels": tracker.labels(track),
    }


def _followed(objects: list[Any]) -> tuple[list[Any], np.ndarray, list[OrientedBox]]:
    """Return the objects `follow` tracks: ``(objects, centroids (n, 3) float64, boxes)``.

    Background regions (walls, papers, fragments) are not followed (no label set) and get no
    centroid: most of a desk frame's regions are background. An object whose points are all
    finite (as a rule) takes its centroid from its box, the same mean (`_centroid`'s
    ``nanmean`` of finite points, bit for bit), computed once; the others keep `_centroid`,
    and those without a finite one are left out.
    """
    objects = [o for o in objects if o.is_object]
    whole = [_box_of_finite(o) for o in objects]
    centroids = np.array(
        [_centroid(o) if b is None else b.centroid for o, b in zip(objects, whole, strict=True)]
    ).reshape(-1, 3)
    keep = np.isfinite(centroids).all(axis=1)
    kept = [(o, b) for o, b, k in zip(objects, whole, keep, strict=True) if k]
    boxes = [o.box() if b is None else b for o, b in kept]
    return [o for o, _ in kept], centroids[keep], boxes


def _box_of_finite(obj: Any) -> OrientedBox | None:
    """Return the object's box when it has points and all are finite, else None."""
    points = np.asarray(obj.points)
    return obj.box() if len(points) and np.isfinite(points).all() else None


def _centroid(obj: Any) -> np.ndarray:
    points = np.asarray(obj.points, dtype=np.float64)
    return np.nanmean(points, axis=0) if len(points) else np.full(3, np.nan)


class _NoStats:
    """A `rgbd_rbf.recognition.stream.StreamStats` that keeps nothing.

    watch reports no per-stage table, so it keeps no per-stage figures at all.
    """

    def add(self, timings: dict[str, float], *, plane_reused: bool = False) -> None:
        """Forget the frame's timings."""

    def summary(self) -> str:
        """Say that nothing was kept (watch prints its own report)."""
        return "per-stage times not kept"


def _recognized(frames: Any, model: Any, options: dict[str, Any]) -> Any:
    """``(objects, labels)`` per frame: `rgbd_rbf.recognition.stream.run_stream`."""
    from .stream import run_stream

    for result in run_stream(frames, model, stats=_NoStats(), **options):
        yield result.objects, result.labels


def watch(
    frames: Any,
    model: Any,
    tracker: Tracker,
    **options: Any,
) -> Any:
    """Recognize a stream of ``(name, frame)`` and follow its objects; yield `WatchedFrame`.

    Parameters
    ----------
    frames : iterable of (str, Frame or PointCloud) or (str, frame, FrameHeader)
        With a `FrameHeader` holding a pose, objects are tracked in its fixed frame.
    model : fitted RBFSetClassifier
    tracker : Tracker
        Filled as frames go (its tracks hold the fused label sets).
    **options
        Segmentation / signature options of `rgbd_rbf.recognition.pipeline.recognize`.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> from rgbd_rbf.io import PointCloud
    >>> model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)),
    ...                                ["a", "b"] * 10)
    >>> from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE
    >>> xyz = np.full((6, 6, 3), [0.0, 0.0, 4.0], np.float32)  # a wall 4 m away: background
    >>> xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
    >>> tracker = Tracker(model.classes_)
    >>> out = list(watch([("f0", PointCloud(xyz)), ("f1", PointCloud(xyz))], model, tracker,
    ...                  remove_plane=False, min_size=1, background_rule=DEFAULT_BACKGROUND_RULE))
    >>> [w.track_ids for w in out], len(tracker.tracks)
    ([[0], [0]], 1)
    """
    pending: deque[tuple[str, Any, FrameHeader | None]] = deque()  # pulled, not yet recognized

    def pull() -> Any:
        for item in frames:
            name, frame, *rest = item  # (name, frame) or (name, frame, header)
            pending.append((name, frame, rest[0] if rest else None))
            yield frame

    classes = np.asarray(model.classes_).astype(str)
    for index, (objects, labels) in enumerate(_recognized(pull(), model, options)):
        name, frame, header = pending.popleft()
        yield follow(tracker, classes, index, name, objects, labels, frame, header)


def follow(
    tracker: Tracker,
    classes: np.ndarray,
    index: int,
    name: str,
    objects: list[Any],
    labels: np.ndarray,
    frame: Any,
    header: FrameHeader | None,
) -> WatchedFrame:
    """Track one recognized frame's objects: the step of `watch` (and of the live node).

    Objects without a finite centroid are left out; the others update ``tracker`` (in the
    fixed frame when ``header`` holds a pose), and the `WatchedFrame` carries their tracks
    and fused label sets. ``classes`` are the model's, as strings.

    Examples
    --------
    >>> t = Tracker(["a"])
    >>> follow(t, np.array(["a"]), 0, "f", [], np.zeros((1, 1), np.int32), None, None).track_ids
    []
    """
    objects, centroids, boxes = _followed(objects)
    # (n, K) even when n = 0: a frame with no object (a blank frame) is a frame like another
    shape = (len(objects), len(classes))
    sets = np.array([np.isin(classes, o.label_set) for o in objects], bool).reshape(shape)
    scores = np.array([o.scores for o in objects], np.float64).reshape(shape)
    pose = None if header is None else header.cam2world
    # the boxes tell a region the segmentation merged from two tracked objects
    ids = tracker.update(index, centroids, sets, scores, cam2world=pose, boxes=boxes)
    fused = [tuple(tracker.labels(tracker.tracks[i])) for i in ids]
    return WatchedFrame(
        index, name, objects, ids, labels, frame, fused, list(tracker.closed), header, boxes
    )
