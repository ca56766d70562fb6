"""`rgbd_rbf.ros.messages`: the boxes `follow` computed give the messages of boxes computed anew."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from rgbd_rbf.recognition.pipeline import DetectedObject
from rgbd_rbf.recognition.tracking import FrameHeader, Tracker, follow
from rgbd_rbf.ros.messages import frame_messages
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
