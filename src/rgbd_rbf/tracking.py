"""Objects followed across the frames of a stream, their label sets fused over time.

Each frame's detected objects are matched to the tracks by position with
:func:`rgbd_rbf.fusion.associate` (distance gate, complete linkage): the tracks' last positions
form one "view" and the frame's centroids another, so a group holds at most one track and one
observation. Positions are the objects' centroids in the camera frame, or in the world frame
when the frame comes with a pose (``cam2world``). **A camera-frame gate assumes a static (or
slowly moving) camera**: with a hand-held sweep the objects move in the camera frame between
frames, and the gate must cover that motion. A track's label set is the fusion of every view
it was seen in (:func:`~rgbd_rbf.fusion.fuse_sets_intersection`, the paper's crossing, or a
score rule of :func:`~rgbd_rbf.fusion.fuse_scores`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InputError
from .fusion import associate, centroids_to_world, fuse_scores, fuse_sets_intersection

__all__ = ["FUSION_RULES", "Track", "Tracker", "WatchedFrame", "watch"]

FUSION_RULES = ("intersection", "product", "mean", "min", "geometric")


@dataclass
class Track:
    """One physical object followed over frames.

    Attributes
    ----------
    id : int
        From 0, in order of first appearance.
    position : (3,) float64, metres
        Last centroid seen (camera or world frame).
    sets : list of (K,) bool
        Label set of each view (columns follow ``classes``).
    scores : list of (K,) float64
        ``decision_function`` of each view.
    first_frame, last_frame : int
    """

    id: int
    position: np.ndarray
    sets: list[np.ndarray] = field(default_factory=list)
    scores: list[np.ndarray] = field(default_factory=list)
    first_frame: int = 0
    last_frame: int = 0

    @property
    def n_views(self) -> int:
        """Frames the object was seen in."""
        return len(self.sets)

    def fused(self, rule: str = "intersection") -> np.ndarray:
        """Return the ``(K,)`` bool label set fused over the views."""
        sets, scores = np.array(self.sets), np.array(self.scores)
        if rule == "intersection":
            return fuse_sets_intersection(sets, scores, fallback="majority")
        return fuse_scores(scores, rule=rule)[1]


class Tracker:
    """Follow detected objects frame to frame and fuse their label sets.

    Parameters
    ----------
    classes : (K,) array of labels
        ``model.classes_``.
    gate : float, default 0.1
        Largest move in metres of an object between two frames where it is seen.
    rule : {"intersection", "product", "mean", "min", "geometric"}
        Fusion over time.
    max_missed : int, default 30
        Frames a track may go unseen and still be matched again.

    Examples
    --------
    >>> import numpy as np
    >>> t = Tracker(["a", "b"], gate=0.1)
    >>> t.update(0, [[0, 0, 1]], [[True, True]], [[0.9, 0.6]])
    [0]
    >>> t.update(1, [[0.01, 0, 1], [1, 0, 1]], [[True, False], [False, True]], [[0.8, 0.4], [0, 1]])
    [0, 1]
    >>> t.labels(t.tracks[0])
    ['a']
    """

    def __init__(
        self, classes: Any, *, gate: float = 0.1, rule: str = "intersection", max_missed: int = 30
    ) -> None:
        if rule not in FUSION_RULES:
            raise InputError(f"fusion rule must be one of {list(FUSION_RULES)}; got {rule!r}")
        self.classes = np.asarray(classes)
        self.gate, self.rule, self.max_missed = float(gate), rule, int(max_missed)
        self.tracks: list[Track] = []

    def _live(self, frame: int) -> list[Track]:
        return [t for t in self.tracks if frame - t.last_frame <= self.max_missed]

    def update(
        self,
        frame: int,
        centroids: Any,
        sets: Any,
        scores: Any,
        cam2world: np.ndarray | None = None,
    ) -> list[int]:
        """Match one frame's objects to the tracks; return each object's track id.

        Parameters
        ----------
        frame : int
            Index of the frame (increasing).
        centroids : (n, 3) float, metres, camera frame
        sets : (n, K) bool
        scores : (n, K) float
        cam2world : (4, 4) float, optional
            Pose of the camera: positions are compared in the world frame.
        """
        points = np.asarray(centroids, dtype=np.float64).reshape(-1, 3)
        if cam2world is not None and len(points):
            points = centroids_to_world(points, cam2world)
        live = self._live(frame)
        track_of = self._match(points, live)
        ids = []
        for i, point in enumerate(points):
            track = track_of.get(i)
            if track is None:
                track = Track(len(self.tracks), point, first_frame=frame)
                self.tracks.append(track)
            track.position, track.last_frame = point, frame
            track.sets.append(np.asarray(sets[i], dtype=bool))
            track.scores.append(np.asarray(scores[i], dtype=np.float64))
            ids.append(track.id)
        return ids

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
        """Return the fused label set of a track as strings (order of ``classes``)."""
        return [str(c) for c in self.classes[track.fused(self.rule)]]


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
    frame : PointCloud or RGBDFrame
    """

    index: int
    name: str
    objects: list[Any]
    track_ids: list[int]
    labels: np.ndarray
    frame: Any

    def to_dict(self, tracker: Tracker) -> dict[str, Any]:
        """JSON form: per object region, size, centroid, labels, track and fused labels."""
        objs = []
        for obj, tid in zip(self.objects, self.track_ids, strict=True):
            objs.append(
                {
                    "track": tid,
                    "region": obj.region,
                    "n_points": int(obj.indices.size),
                    "centroid_m": [round(float(v), 4) for v in _centroid(obj)],
                    "labels": list(obj.label_set),
                    "fused_labels": tracker.labels(tracker.tracks[tid]),
                }
            )
        return {"frame": self.index, "name": self.name, "objects": objs}


def _centroid(obj: Any) -> np.ndarray:
    points = np.asarray(obj.points, dtype=np.float64)
    return np.nanmean(points, axis=0) if len(points) else np.full(3, np.nan)


def _recognized(frames: Any, model: Any, options: dict[str, Any]) -> Any:
    """``(objects, labels)`` per frame: `rgbd_rbf.stream.run_stream` when present."""
    try:
        from .stream import run_stream
    except ImportError:  # before the stream module: one recognize call per frame
        from .pipeline import recognize

        for frame in frames:
            objects = recognize(frame, model, **options)
            labels = np.zeros(_shape(frame), np.int32)
            for obj in objects:
                labels.reshape(-1)[obj.indices] = obj.region
            yield objects, labels
        return
    for result in run_stream(frames, model, **options):
        yield result.objects, result.labels


def _shape(frame: Any) -> tuple[int, int]:
    return tuple(frame.depth.shape) if hasattr(frame, "depth") else tuple(frame.xyz.shape[:2])


def watch(
    frames: Any,
    model: Any,
    tracker: Tracker,
    **options: Any,
) -> Any:
    """Recognize a stream of ``(name, frame)`` and follow its objects; yield `WatchedFrame`.

    Parameters
    ----------
    frames : iterable of (str, PointCloud or RGBDFrame)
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
    seen: list[tuple[str, Any]] = []

    def pull() -> Any:
        for name, frame in frames:
            seen.append((name, frame))
            yield frame

    for index, (objects, labels) in enumerate(_recognized(pull(), model, options)):
        name, frame = seen[index]
        seen[index] = ("", None)  # let the frame go once used
        centroids = np.array([_centroid(o) for o in objects]).reshape(-1, 3)
        keep = np.isfinite(centroids).all(axis=1)
        objects = [o for o, k in zip(objects, keep, strict=True) if k]
        sets = np.array(
            [np.isin(np.asarray(model.classes_).astype(str), o.label_set) for o in objects]
        ).reshape(len(objects), -1)
        scores = np.array([o.scores for o in objects]).reshape(len(objects), -1)
        ids = tracker.update(index, centroids[keep], sets, scores)
        yield WatchedFrame(index, name, objects, ids, labels, frame)
