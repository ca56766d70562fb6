"""The bounded tracker behind `rgbd_rbf.recognition.tracking`: tracks and their running fused state.

Re-exported by `rgbd_rbf.recognition.tracking`, where the tracking model is documented.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.fusion import associate, centroids_to_world

__all__ = ["FUSION_RULES", "Track", "Tracker"]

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
