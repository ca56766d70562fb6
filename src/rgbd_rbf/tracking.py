"""Objects followed across the frames of a stream, their label sets fused over time.

Each frame's detected objects are matched to the tracks by position with
:func:`rgbd_rbf.fusion.associate` (distance gate, complete linkage): the tracks' last positions
form one "view" and the frame's centroids another, so a group holds at most one track and one
observation. Positions are the objects' centroids in the camera frame, or in the world frame
when the frame comes with a pose (``cam2world``). **A camera-frame gate assumes a static (or
slowly moving) camera**: with a hand-held sweep the objects move in the camera frame between
frames, and the gate must cover that motion. A track's label set is the fusion of every view
it was seen in (:func:`~rgbd_rbf.fusion.fuse_sets_intersection`, the paper's crossing, or a
score rule of :func:`~rgbd_rbf.fusion.fuse_scores`), kept as running counts and sums so that a
frame costs the same at frame 100,000 as at frame 10; a track not seen for ``max_missed``
frames is closed, reported once and forgotten (memory stays flat on an endless stream).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .fusion import associate, centroids_to_world

__all__ = [
    "FUSION_RULES",
    "FrameHeader",
    "Track",
    "Tracker",
    "WatchedFrame",
    "track_summary",
    "watch",
]

FUSION_RULES = ("intersection", "product", "mean", "min", "geometric")


@dataclass
class Track:
    """One physical object followed over frames, its label-set fusion kept as running sums.

    The state does not grow with the number of views: per class a count of the views whose set
    holds it, the sum and the minimum of its scores and the sum of their logarithms, so that
    :meth:`fused` costs the same after 100,000 views as after 10 and gives what the batch rules
    of `rgbd_rbf.fusion` give on the stacked views.

    Attributes
    ----------
    id : int
        From 0, in order of first appearance.
    position : (3,) float64, metres
        Last centroid seen (camera frame, or the fixed frame when the frames have poses).
    first_frame, last_frame : int
        Indices of the first and the last frame the object was seen in.
    n_views : int
        Frames the object was seen in.
    votes : (K,) int64
        Views whose label set holds each class (columns follow ``classes``).
    score_sum, score_min : (K,) float64
        Sum and minimum of each class's ``decision_function`` over the views.
    log_sum : (K,) float64
        Sum over the views of ``log(max(score, 0) + tiny)`` (product and geometric rules).
    positive : (K,) bool
        Whether every view scored the class above 0 (a view scoring ≤ 0 vetoes it).

    Examples
    --------
    >>> track = Track(0, np.zeros(3))
    >>> track.add_view(np.array([True, True]), np.array([0.9, 0.6]))
    >>> track.add_view(np.array([True, False]), np.array([0.8, 0.3]))
    >>> track.n_views, track.votes.tolist(), track.fused().tolist()
    (2, [2, 1], [True, False])
    """

    id: int
    position: np.ndarray
    first_frame: int = 0
    last_frame: int = 0
    n_views: int = 0
    votes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    score_sum: np.ndarray = field(default_factory=lambda: np.zeros(0))
    score_min: np.ndarray = field(default_factory=lambda: np.zeros(0))
    log_sum: np.ndarray = field(default_factory=lambda: np.zeros(0))
    positive: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    def add_view(self, label_set: np.ndarray, scores: np.ndarray) -> None:
        """Add one view: ``label_set (K,) bool`` and ``scores (K,) float64``.

        Examples
        --------
        >>> track = Track(0, np.zeros(3))
        >>> track.add_view(np.array([True, False]), np.array([0.9, -0.2]))
        >>> track.add_view(np.array([True, True]), np.array([0.7, 0.8]))
        >>> track.score_sum.tolist(), track.score_min.tolist(), track.positive.tolist()
        ([1.6, 0.6000000000000001], [0.7, -0.2], [True, False])
        """
        if self.n_views == 0:
            k = len(scores)
            self.votes, self.score_sum = np.zeros(k, np.int64), np.zeros(k)
            self.score_min, self.log_sum = np.full(k, np.inf), np.zeros(k)
            self.positive = np.ones(k, bool)
        clipped = np.clip(scores, 0.0, None)
        self.n_views += 1
        self.votes += label_set
        self.score_sum += scores
        np.minimum(self.score_min, scores, out=self.score_min)
        self.log_sum += np.log(clipped + np.finfo(float).tiny)  # as fusion.rules._combine
        self.positive &= clipped > 0

    def fused(self, rule: str = "intersection", threshold: float = 0.5) -> np.ndarray:
        """Return the ``(K,)`` bool label set fused over the views.

        ``"intersection"`` is `rgbd_rbf.fusion.fuse_sets_intersection` with the majority
        fallback, not the library's union default: that was chosen on groups of 3 views, and a
        track fuses an unbounded number of views, over which a union only grows. The score
        rules are those of `rgbd_rbf.fusion.fuse_scores` (``"product"`` compared with
        ``threshold ** n_views``, which is the geometric mean against ``threshold``).

        Examples
        --------
        >>> track = Track(0, np.zeros(3))
        >>> track.add_view(np.array([True, True]), np.array([0.9, 0.6]))
        >>> track.add_view(np.array([True, False]), np.array([0.8, 0.3]))
        >>> track.fused().tolist(), track.fused("mean").tolist(), track.fused("min", 0.3).tolist()
        ([True, False], [True, False], [True, True])
        """
        accepted: np.ndarray  # (n_classes,) bool
        if rule == "intersection":
            accepted = self.votes == self.n_views
            if not accepted.any():
                top = self.votes.max(initial=0)
                accepted = (self.votes == top) & (top > 0)  # the majority fallback
        elif rule == "mean":
            accepted = self.score_sum / self.n_views >= threshold
        elif rule == "min":
            accepted = self.score_min >= threshold
        elif rule == "product":
            accepted = self.log_sum >= self.n_views * np.log(threshold)
        else:
            accepted = np.exp(self.log_sum / self.n_views) * self.positive >= threshold
        return accepted


class Tracker:
    """Follow detected objects frame to frame and fuse their label sets (bounded state).

    Only the tracks seen within the last ``max_missed`` frames are kept: an object not seen for
    ``max_missed`` frames is closed, listed once in `closed` after the update that closed it and
    then forgotten, so memory and the cost of a frame do not grow with the length of the stream.

    Parameters
    ----------
    classes : (K,) array of labels
        ``model.classes_``.
    gate : float, default 0.1
        Largest move in metres of an object between two frames where it is seen.
    rule : {"intersection", "product", "mean", "min", "geometric"}
        Fusion over time.
    max_missed : int, default 30
        Frames a track may go unseen and still be matched again; one more and it is closed.

    Attributes
    ----------
    tracks : dict of int to Track
        The open tracks by id.
    closed : list of Track
        The tracks closed by the last `update` (or by `close_all`).
    n_closed : int
        Tracks closed since the start.

    Examples
    --------
    >>> import numpy as np
    >>> t = Tracker(["a", "b"], gate=0.1, max_missed=1)
    >>> t.update(0, [[0, 0, 1]], [[True, True]], [[0.9, 0.6]])
    [0]
    >>> t.update(1, [[0.01, 0, 1], [1, 0, 1]], [[True, False], [False, True]], [[0.8, 0.4], [0, 1]])
    [0, 1]
    >>> t.labels(t.tracks[0])
    ['a']
    >>> t.update(2, [], [], []), t.update(3, [], [], []), [c.id for c in t.closed]
    ([], [], [0, 1])
    """

    def __init__(
        self, classes: Any, *, gate: float = 0.1, rule: str = "intersection", max_missed: int = 30
    ) -> None:
        if rule not in FUSION_RULES:
            raise InputError(f"fusion rule must be one of {list(FUSION_RULES)}; got {rule!r}")
        self.classes = np.asarray(classes)
        self.gate, self.rule = float(gate), rule
        self.max_missed = _check_max_missed(max_missed)
        self.tracks: dict[int, Track] = {}
        self.closed: list[Track] = []
        self.n_closed = 0
        self._next_id = 0

    def update(
        self,
        frame: int,
        centroids: Any,
        sets: Any,
        scores: Any,
        cam2world: np.ndarray | None = None,
    ) -> list[int]:
        """Match one frame's objects to the tracks; return each object's track id.

        Tracks last seen more than ``max_missed`` frames before ``frame`` are closed first
        (listed in `closed`).

        Parameters
        ----------
        frame : int
            Index of the frame (increasing).
        centroids : (n, 3) float, metres, camera frame
        sets : (n, K) bool
        scores : (n, K) float
        cam2world : (4, 4) float, optional
            Pose of the camera in the fixed frame: positions are compared there.

        Returns
        -------
        list of int
            The track id of each object, in the order of ``centroids``.

        Examples
        --------
        >>> t = Tracker(["a", "b"], gate=0.1)
        >>> t.update(0, [[0, 0, 1], [1, 0, 1]], [[True, False], [False, True]], [[0.9, 0], [0, 1]])
        [0, 1]
        >>> t.update(1, [[1.02, 0, 1]], [[False, True]], [[0, 0.8]])  # the second object moved
        [1]
        """
        points = np.asarray(centroids, dtype=np.float64).reshape(-1, 3)
        if cam2world is not None and len(points):
            points = centroids_to_world(points, cam2world)
        self.closed = self._close_older_than(frame)
        live = list(self.tracks.values())
        track_of = self._match(points, live)
        ids = []
        for i, point in enumerate(points):
            track = track_of.get(i)
            if track is None:
                track = Track(self._next_id, point, first_frame=frame)
                self.tracks[track.id] = track
                self._next_id += 1
            track.position, track.last_frame = point, frame
            track.add_view(np.asarray(sets[i], dtype=bool), np.asarray(scores[i], np.float64))
            ids.append(track.id)
        return ids

    def _close_older_than(self, frame: int) -> list[Track]:
        old = [t for t in self.tracks.values() if frame - t.last_frame > self.max_missed]
        for track in old:
            del self.tracks[track.id]
        self.n_closed += len(old)
        return old

    def close_all(self) -> list[Track]:
        """Close every open track (end of the stream); return them, also in `closed`.

        Examples
        --------
        >>> t = Tracker(["a"])
        >>> t.update(0, [[0, 0, 1], [1, 0, 1]], [[True], [True]], [[0.9], [0.7]])
        [0, 1]
        >>> [track.id for track in t.close_all()], t.tracks, t.n_closed
        ([0, 1], {}, 2)
        """
        self.closed = list(self.tracks.values())
        self.tracks = {}
        self.n_closed += len(self.closed)
        return self.closed

    def _match(self, points: np.ndarray, live: list[Track]) -> dict[int, Track]:
        """Observation index → live track within the gate (one each way)."""
        if not len(points) or not live:
            return {}
        both = np.vstack([np.array([t.position for t in live]), points])
        views = np.r_[np.zeros(len(live), int), np.ones(len(points), int)]
        groups = associate(both, gate=self.gate, view_ids=views)
        track_in = {int(g): live[k] for k, g in enumerate(groups[: len(live)])}
        return {
            i: track_in[int(g)] for i, g in enumerate(groups[len(live) :]) if int(g) in track_in
        }

    def labels(self, track: Track) -> list[str]:
        """Return the fused label set of a track as strings (order of ``classes``).

        Examples
        --------
        >>> t = Tracker(["a", "b", "c"], rule="mean")
        >>> t.update(0, [[0, 0, 1]], [[True, True, False]], [[0.9, 0.6, 0.1]])
        [0]
        >>> t.update(1, [[0, 0, 1]], [[True, False, False]], [[0.8, 0.3, 0.2]])
        [0]
        >>> t.labels(t.tracks[0])  # mean scores 0.85, 0.45, 0.15 against 0.5
        ['a']
        """
        return [str(c) for c in self.classes[track.fused(self.rule)]]


def _check_max_missed(max_missed: Any) -> int:
    if isinstance(max_missed, bool) or not isinstance(max_missed, int | np.integer):
        raise InputError(f"max_missed must be an int ≥ 0 (frames); got {max_missed!r}")
    if max_missed < 0:
        raise InputError(f"max_missed must be an int ≥ 0 (frames); got {max_missed}")
    return int(max_missed)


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

    def to_dict(self, tracker: Tracker | None = None) -> dict[str, Any]:
        """JSON form: per object region, size, centroid, labels, track and fused labels.

        Tracks closed at this frame are listed under ``"closed"`` (`track_summary`).

        Examples
        --------
        >>> from rgbd_rbf.pipeline import DetectedObject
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


def _centroid(obj: Any) -> np.ndarray:
    points = np.asarray(obj.points, dtype=np.float64)
    return np.nanmean(points, axis=0) if len(points) else np.full(3, np.nan)


class _NoStats:
    """A `rgbd_rbf.stream.StreamStats` that keeps nothing.

    watch reports no per-stage table, so it keeps no per-stage figures at all.
    """

    def add(self, timings: dict[str, float], *, plane_reused: bool = False) -> None:
        """Forget the frame's timings."""

    def summary(self) -> str:
        """Say that nothing was kept (watch prints its own report)."""
        return "per-stage times not kept"


def _recognized(frames: Any, model: Any, options: dict[str, Any]) -> Any:
    """``(objects, labels)`` per frame: `rgbd_rbf.stream.run_stream`."""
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
        Segmentation / signature options of `rgbd_rbf.pipeline.recognize`.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> from rgbd_rbf.io import PointCloud
    >>> model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)),
    ...                                ["a", "b"] * 10)
    >>> xyz = np.full((6, 6, 3), np.nan, np.float32); xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
    >>> tracker = Tracker(model.classes_)
    >>> out = list(watch([("f0", PointCloud(xyz)), ("f1", PointCloud(xyz))], model, tracker,
    ...                  remove_plane=False, min_size=1))
    >>> [w.track_ids for w in out], len(tracker.tracks)
    ([[0], [0]], 1)
    """
    pending: deque[tuple[str, Any, FrameHeader | None]] = deque()  # pulled, not yet recognized

    def pull() -> Any:
        for item in frames:
            name, frame, header = item if len(item) == 3 else (*item, None)
            pending.append((name, frame, header))
            yield frame

    classes = np.asarray(model.classes_).astype(str)
    for index, (objects, labels) in enumerate(_recognized(pull(), model, options)):
        name, frame, header = pending.popleft()
        centroids = np.array([_centroid(o) for o in objects]).reshape(-1, 3)
        keep = np.isfinite(centroids).all(axis=1)
        objects = [o for o, k in zip(objects, keep, strict=True) if k]
        sets = np.array([np.isin(classes, o.label_set) for o in objects]).reshape(len(objects), -1)
        scores = np.array([o.scores for o in objects]).reshape(len(objects), -1)
        pose = None if header is None else header.cam2world
        ids = tracker.update(index, centroids[keep], sets, scores, cam2world=pose)
        fused = [tuple(tracker.labels(tracker.tracks[i])) for i in ids]
        yield WatchedFrame(
            index, name, objects, ids, labels, frame, fused, list(tracker.closed), header
        )
