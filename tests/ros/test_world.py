"""Several robots' detections → world objects, without ROS (exact geometry)."""

from __future__ import annotations

import numpy as np

from rgbd_rbf.features import oriented_box
from rgbd_rbf.ros._world import WorldFusion, WorldObject
from rgbd_rbf.ros.messages import detection_array

CLASSES = np.array(["mug", "cap", "can"])


def _pose(x: float, yaw_deg: float) -> np.ndarray:
    a = np.deg2rad(yaw_deg)
    pose = np.eye(4)
    pose[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    pose[0, 3] = x
    return pose


def _seen_from(pose: np.ndarray, objects_world: list[np.ndarray], labels: list[tuple]):
    """The Detection3DArray a camera at ``pose`` gives of cubes at ``objects_world``."""
    world2cam = np.linalg.inv(pose)
    boxes, objs = [], []
    cube = np.array([[x, y, z] for x in (-0.03, 0.03) for y in (-0.03, 0.03) for z in (0, 0.05)])
    for centre, label in zip(objects_world, labels, strict=True):
        points = (cube + centre) @ world2cam[:3, :3].T + world2cam[:3, 3]
        boxes.append(oriented_box(points))
        objs.append(WorldObject(label, np.isin(CLASSES, label) * 0.9, CLASSES))
    return detection_array(0, "camera", objs, list(range(len(objs))), boxes)


def test_two_robots_one_object_each_place_and_sets_fused():
    places = [np.array([1.0, 0.0, 0.5]), np.array([1.0, 0.5, 0.5]), np.array([2.0, -0.5, 0.5])]
    left, right = _pose(0.0, 0.0), _pose(0.3, 20.0)
    fusion = WorldFusion(CLASSES, gate=0.1)
    fusion.add(_seen_from(left, places, [("mug", "cap"), ("cap",), ("can",)]), left)
    fusion.add(_seen_from(right, places, [("mug",), ("cap",), ()]), right)
    tracks = fusion.tracker.tracks
    assert len(tracks) == 3
    detections, markers = fusion.messages(7, "map")
    assert detections.header.frame_id == "map" and len(detections.detections) == 3
    by_place = {
        int(np.argmin([np.linalg.norm(p - [d.bbox.center.position.x, d.bbox.center.position.y,
                                           d.bbox.center.position.z]) for p in places])): d
        for d in detections.detections
    }  # fmt: skip
    assert sorted(by_place) == [0, 1, 2]  # each world object at its place
    assert [r.hypothesis.class_id for r in by_place[0].results] == ["mug"]  # {mug,cap} ∩ {mug}
    # {can} ∩ {} is empty: the tracker's majority fallback keeps {can}, as watch does
    assert [r.hypothesis.class_id for r in by_place[2].results] == ["can"]
    assert len(markers.markers) == 1 + 2 * 3  # DELETEALL, then a box and a text each


def test_ids_stay_and_memory_is_bounded():
    fusion = WorldFusion(CLASSES, gate=0.1, max_missed=5)
    cam = _pose(0.0, 0.0)
    first = None
    for k in range(200):  # one object stays, another appears at a new place every array
        places = [np.array([1.0, 0.0, 0.5]), np.array([1.0, 0.0, 1.0 + k])]
        fusion.add(_seen_from(cam, places, [("mug",), ("cap",)]), cam)
        ids = sorted(fusion.tracker.tracks)
        first = ids[0] if first is None else first
        assert ids[0] == first
    assert len(fusion.tracker.tracks) <= 7 and len(fusion.boxes) == len(fusion.tracker.tracks)
