"""Several robots' detections → world objects (the paper's several viewpoints), without ROS.

Each robot's ``Detection3DArray`` is in its camera's frame; with the camera's pose in the common
fixed frame (``cam2world`` from ``/tf``) its objects are one "view" for a `Tracker` that
works in that frame: an object seen by two robots, or by one robot over time, is one track,
with one stable id and the label set fused over every view (the rule of ``watch``). A
detection's label set is its ``results``' class ids; a class a detection does not list has
score 0 there (a detection carries the scores of its set only).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rgbd_rbf.features.box import OrientedBox
from rgbd_rbf.geometry.quaternions import quaternion_to_matrix
from rgbd_rbf.recognition.tracking import Tracker
from rgbd_rbf.ros.messages import _message_pair

__all__ = ["WorldFusion", "WorldObject"]


@dataclass(frozen=True)
class WorldObject:
    """A fused object as `rgbd_rbf.ros.messages.detection_array` reads it.

    Attributes
    ----------
    label_set : tuple of str
        The set fused over the track's views.
    scores : (K,) float64
        Mean score of each class over the views.
    classes : (K,) str
    """

    label_set: tuple[str, ...]
    scores: np.ndarray
    classes: np.ndarray


def _box_of(detection: Any, cam2world: np.ndarray) -> OrientedBox:
    """Return the detection's box in the fixed frame (centroid: its first hypothesis' pose)."""
    c, q = detection.bbox.center.position, detection.bbox.center.orientation
    center = np.array([c.x, c.y, c.z])
    centroid = center
    if detection.results:
        p = detection.results[0].pose.pose.position
        centroid = np.array([p.x, p.y, p.z])
    s = detection.bbox.size
    rotation, shift = cam2world[:3, :3], cam2world[:3, 3]
    axes = rotation @ quaternion_to_matrix([q.x, q.y, q.z, q.w])
    return OrientedBox(
        rotation @ centroid + shift, rotation @ center + shift, axes, np.array([s.x, s.y, s.z])
    )


class WorldFusion:
    """World tracks of every robot's detections, bounded as the tracker is.

    Parameters
    ----------
    classes : sequence of str
        The recognizers' model classes (columns of the sets).
    gate, max_missed, rule
        As `rgbd_rbf.recognition.tracking.Tracker` (``max_missed`` counts the arrays received,
        of all robots).

    Examples
    --------
    >>> from rgbd_rbf.features import oriented_box
    >>> from rgbd_rbf.ros.messages import detection_array
    >>> from rgbd_rbf.ros._world import WorldObject
    >>> box = oriented_box(np.array([[0.0, 0, 1], [0.1, 0.05, 1.02], [0.05, 0.1, 1.01]]))
    >>> obj = WorldObject(("mug",), np.array([0.8, 0.1]), np.array(["mug", "cap"]))
    >>> msg = detection_array(0, "cam", [obj], [4], [box])
    >>> fusion = WorldFusion(["mug", "cap"])
    >>> left, right = np.eye(4), np.eye(4)
    >>> right[0, 3] = 0.5   # a second camera 0.5 m to the right sees the object 0.5 m left
    >>> fusion.add(msg, left)
    >>> moved = detection_array(0, "cam", [obj], [9], [oriented_box(
    ...     np.array([[-0.5, 0, 1], [-0.4, 0.05, 1.02], [-0.45, 0.1, 1.01]]))])
    >>> fusion.add(moved, right)
    >>> sorted(fusion.tracker.tracks), fusion.tracker.labels(fusion.tracker.tracks[0])
    ([0], ['mug'])
    """

    def __init__(
        self,
        classes: Any,
        *,
        gate: float = 0.1,
        max_missed: int = 60,
        rule: str = "intersection",
    ) -> None:
        self.classes = np.asarray(classes).astype(str)
        self.tracker = Tracker(self.classes, gate=gate, rule=rule, max_missed=max_missed)
        self.boxes: dict[int, OrientedBox] = {}
        self.index = 0

    def _set_and_scores(self, detection: Any) -> tuple[np.ndarray, np.ndarray]:
        names = list(self.classes)
        found = np.zeros(len(names), bool)
        scores = np.zeros(len(names))
        for result in detection.results:
            label = str(result.hypothesis.class_id)
            if label in names:  # another model's class cannot be fused: left out
                found[names.index(label)] = True
                scores[names.index(label)] = float(result.hypothesis.score)
        return found, scores

    def add(self, detections: Any, cam2world: np.ndarray) -> None:
        """Add one robot's ``Detection3DArray`` seen from the camera pose ``cam2world``."""
        boxes = [_box_of(d, cam2world) for d in detections.detections]
        parts = [self._set_and_scores(d) for d in detections.detections]
        k = len(self.classes)
        sets = np.array([s for s, _ in parts], bool).reshape(len(parts), k)
        scores = np.array([v for _, v in parts], np.float64).reshape(len(parts), k)
        centroids = np.array([b.centroid for b in boxes], np.float64).reshape(-1, 3)
        ids = self.tracker.update(self.index, centroids, sets, scores)  # already world
        self.index += 1
        for track, box in zip(ids, boxes, strict=True):
            self.boxes[track] = box
        for gone in set(self.boxes) - set(self.tracker.tracks):
            del self.boxes[gone]

    def messages(self, stamp_ns: int, fixed_frame: str) -> tuple[Any, Any]:
        """``(Detection3DArray, MarkerArray)`` of every open world object, in ``fixed_frame``."""
        ids = sorted(self.tracker.tracks)
        objects, fused = [], []
        for i in ids:
            track = self.tracker.tracks[i]
            labels = tuple(self.tracker.labels(track))
            mean = track.score_sum / max(track.n_fused, 1)  # over the views fused
            objects.append(WorldObject(labels, mean, self.classes))
            fused.append(labels)
        boxes = [self.boxes[i] for i in ids]
        pair: tuple[Any, Any] = _message_pair(stamp_ns, fixed_frame, objects, ids, boxes, fused)
        return pair
