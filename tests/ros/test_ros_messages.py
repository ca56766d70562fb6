"""`rgbd_rbf.ros.messages`: the boxes `follow` computed give the messages of boxes computed anew;
a frame's two messages built together are those of `detection_array` and `marker_array`."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rgbd_rbf.recognition.pipeline import DetectedObject
from rgbd_rbf.recognition.tracking import FrameHeader, Tracker, follow
from rgbd_rbf.ros.messages import detection_array, frame_messages, marker_array
from rgbd_rbf.ros.typestore import detection_typestore

CLASSES = np.array(["mug", "can"])


def _watched(seed: int):
    rng = np.random.default_rng(seed)
    objects = []
    for region, centre in enumerate(([0, 0, 1], [0.3, 0.1, 1.2], [-0.2, 0, 0.9]), start=1):
        n = int(rng.integers(20, 200))
        pts = rng.normal(centre, [0.03, 0.02, 0.01], (n, 3)).astype(np.float32)
        scores = rng.uniform(0, 1, 2)
        objects.append(
            DetectedObject(
                region, np.arange(n), (1, n), pts, np.zeros((n, 3), np.uint8), np.zeros(12),
                tuple(CLASSES[scores > 0.5]), scores, CLASSES,
            )
        )  # fmt: skip
    header = FrameHeader(1_700_000_000_123_456_789, "camera")
    labels = np.zeros((1, 1), np.int32)
    return follow(Tracker(CLASSES), CLASSES, 0, "f", objects, labels, None, header)


def test_messages_of_the_trackers_boxes_are_those_of_new_boxes():
    store = detection_typestore()
    for seed in range(5):
        watched = _watched(seed)
        assert len(watched.boxes) == len(watched.objects) == 3
        given = frame_messages(watched)
        anew = frame_messages(replace(watched, boxes=[]))
        assert given[0] == anew[0]
        for a, b in zip(given[1:], anew[1:], strict=True):
            assert store.serialize_cdr(a, a.__msgtype__).tobytes() == (
                store.serialize_cdr(b, b.__msgtype__).tobytes()
            )


def test_frame_messages_are_those_of_the_two_public_functions():
    store = detection_typestore()
    for seed in range(5):
        watched = _watched(seed)
        _, detections, markers = frame_messages(watched)
        stamp, frame_id = watched.header.stamp_ns, watched.header.frame_id
        alone = (
            detection_array(stamp, frame_id, watched.objects, watched.track_ids, watched.boxes),
            marker_array(stamp, frame_id, watched.track_ids, watched.boxes, watched.fused_labels),
        )
        for a, b in zip((detections, markers), alone, strict=True):
            assert store.serialize_cdr(a, a.__msgtype__).tobytes() == (
                store.serialize_cdr(b, b.__msgtype__).tobytes()
            )
