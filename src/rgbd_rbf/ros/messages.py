"""One frame's objects as ``vision_msgs/Detection3DArray`` and ``visualization_msgs/MarkerArray``.

Per object (a region of the frame): a ``Detection3D`` whose box is the region's principal-axes
box (`rgbd_rbf.features.oriented_box`, metres, in the camera frame of the depth image), with one
``ObjectHypothesisWithPose`` per label of the region's set (``class_id`` = the model's class
name, ``score`` = its ``decision_function`` output, pose = the centroid with the box's
orientation; no results for a rejected object) and ``id`` = its track; and two markers, a
translucent box and a text of the label set fused over the track's views (``ns``
``rgbd_rbf/boxes`` and ``rgbd_rbf/labels``, ``id`` = the track), after one ``DELETEALL`` so that
a viewer shows exactly this frame's objects.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rgbd_rbf.ros.typestore import detection_typestore

__all__ = ["DETECTIONS", "MARKERS", "detection_array", "frame_messages", "marker_array"]

DETECTIONS = "vision_msgs/msg/Detection3DArray"
MARKERS = "visualization_msgs/msg/MarkerArray"
_TEXT_HEIGHT = 0.04  # metres, a readable label at a few metres in RViz / Foxglove


def _types() -> dict[str, Any]:
    types: dict[str, Any] = detection_typestore().types
    return types


def header(stamp_ns: int, frame_id: str) -> Any:
    """``std_msgs/Header`` of a stamp (ns since the epoch) and a frame."""
    t = _types()
    stamp = t["builtin_interfaces/msg/Time"](
        sec=int(stamp_ns // 1_000_000_000), nanosec=int(stamp_ns % 1_000_000_000)
    )
    return t["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def _pose(position: Sequence[float] | np.ndarray, xyzw: Sequence[float] | np.ndarray) -> Any:
    t = _types()
    x, y, z = (float(v) for v in position)
    qx, qy, qz, qw = (float(v) for v in xyzw)
    return t["geometry_msgs/msg/Pose"](
        position=t["geometry_msgs/msg/Point"](x=x, y=y, z=z),
        orientation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw),
    )


def _vector(v: Sequence[float] | np.ndarray) -> Any:
    x, y, z = (float(c) for c in v)
    return _types()["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _orientations(boxes: Any) -> list[np.ndarray]:
    """Each box's quaternion ``(x, y, z, w)``: one computation for both messages of a frame."""
    return [box.quaternion() for box in boxes]


def _detection(head: Any, obj: Any, track: int, box: Any, orientation: np.ndarray) -> Any:
    t = _types()
    pose = t["geometry_msgs/msg/PoseWithCovariance"](
        pose=_pose(box.centroid, orientation), covariance=np.zeros(36)
    )
    names = [str(c) for c in obj.classes]
    results = [
        t["vision_msgs/msg/ObjectHypothesisWithPose"](
            hypothesis=t["vision_msgs/msg/ObjectHypothesis"](
                class_id=label, score=float(obj.scores[names.index(label)])
            ),
            pose=pose,
        )
        for label in obj.label_set
    ]
    bbox = t["vision_msgs/msg/BoundingBox3D"](
        center=_pose(box.center, orientation), size=_vector(box.size)
    )
    return t["vision_msgs/msg/Detection3D"](header=head, results=results, bbox=bbox, id=str(track))


def detection_array(
    stamp_ns: int, frame_id: str, objects: Sequence[Any], track_ids: Sequence[int], boxes: Any
) -> Any:
    """Return the ``Detection3DArray`` of one frame.

    Parameters
    ----------
    stamp_ns : int
        The depth image's header stamp, nanoseconds since the epoch.
    frame_id : str
        The depth image's ``header.frame_id`` (boxes are in that frame).
    objects : sequence of DetectedObject
    track_ids : sequence of int
        Each object's track.
    boxes : sequence of OrientedBox
        Each object's box (``obj.box()``).

    Examples
    --------
    >>> msg = detection_array(1_500_000_000, "camera", [], [], [])
    >>> msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id, msg.detections
    (1, 500000000, 'camera', [])
    """
    return _detections(stamp_ns, frame_id, objects, track_ids, boxes, _orientations(boxes))


def _detections(
    stamp_ns: int,
    frame_id: str,
    objects: Sequence[Any],
    track_ids: Sequence[int],
    boxes: Any,
    orientations: Sequence[np.ndarray],
) -> Any:
    head = header(stamp_ns, frame_id)
    parts = zip(objects, track_ids, boxes, orientations, strict=True)
    detections = [_detection(head, obj, tid, box, q) for obj, tid, box, q in parts]
    return _types()[DETECTIONS](header=head, detections=detections)


# matplotlib's tab10: neighbouring track ids get distinct colours
_PALETTE = (
    (0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16),
    (0.58, 0.4, 0.74), (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.5, 0.5, 0.5),
    (0.74, 0.74, 0.13), (0.09, 0.75, 0.81),
)  # fmt: skip


def _colour(track: int, alpha: float) -> Any:
    r, g, b = _PALETTE[int(track) % len(_PALETTE)]
    return _types()["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=alpha)


def _marker(head: Any, ns: str, track: int, kind: int, pose: Any, scale: Any, **kw: Any) -> Any:
    t = _types()
    marker = t["visualization_msgs/msg/Marker"]
    return marker(
        header=head,
        ns=ns,
        id=int(track),
        type=kind,
        action=marker.ADD,
        pose=pose,
        scale=scale,
        color=kw.pop("color"),
        lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
        frame_locked=False,
        points=[],
        colors=[],
        texture_resource="",
        texture=t["sensor_msgs/msg/CompressedImage"](
            header=head, format="", data=np.zeros(0, np.uint8)
        ),
        uv_coordinates=[],
        text=kw.pop("text", ""),
        mesh_resource="",
        mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, np.uint8)),
        mesh_use_embedded_materials=False,
    )


def _delete_all(head: Any) -> Any:
    t = _types()
    m = _marker(
        head, "", 0, t["visualization_msgs/msg/Marker"].CUBE, _pose(np.zeros(3), [0, 0, 0, 1]),
        _vector(np.zeros(3)), color=_colour(0, 0.0),
    )  # fmt: skip
    m.action = t["visualization_msgs/msg/Marker"].DELETEALL
    return m


def marker_array(
    stamp_ns: int,
    frame_id: str,
    track_ids: Sequence[int],
    boxes: Any,
    fused_labels: Sequence[Sequence[str]],
) -> Any:
    """Return the ``MarkerArray`` of one frame: DELETEALL, then a box and a text per object.

    The text is ``#<track> {labels}``: the label set fused over the track's views.

    Examples
    --------
    >>> from rgbd_rbf.features import oriented_box
    >>> box = oriented_box(np.array([[0.0, 0, 1], [0.1, 0.05, 1.02]]))
    >>> msg = marker_array(10, "camera", [3], [box], [("mug",)])
    >>> [m.ns for m in msg.markers], msg.markers[2].text
    (['', 'rgbd_rbf/boxes', 'rgbd_rbf/labels'], '#3 {mug}')
    """
    return _markers(stamp_ns, frame_id, track_ids, boxes, fused_labels, _orientations(boxes))


def _markers(
    stamp_ns: int,
    frame_id: str,
    track_ids: Sequence[int],
    boxes: Any,
    fused_labels: Sequence[Sequence[str]],
    orientations: Sequence[np.ndarray],
) -> Any:
    head = header(stamp_ns, frame_id)
    kinds = _types()["visualization_msgs/msg/Marker"]
    markers = [_delete_all(head)]
    parts = zip(track_ids, boxes, fused_labels, orientations, strict=True)
    for track, box, labels, orientation in parts:
        size = np.maximum(box.size, 0.005)  # a flat region still shows
        markers.append(
            _marker(
                head, "rgbd_rbf/boxes", track, kinds.CUBE, _pose(box.center, orientation),
                _vector(size), color=_colour(track, 0.4),
            )
        )  # fmt: skip
        above = box.center - np.array([0.0, size.max() / 2 + _TEXT_HEIGHT, 0.0])  # optical y down
        text = f"#{track} {{{', '.join(labels)}}}"
        markers.append(
            _marker(
                head, "rgbd_rbf/labels", track, kinds.TEXT_VIEW_FACING,
                _pose(above, [0, 0, 0, 1]), _vector([0, 0, _TEXT_HEIGHT]),
                color=_colour(track, 1.0), text=text,
            )
        )  # fmt: skip
    return _types()[MARKERS](markers=markers)


def _message_pair(
    stamp_ns: int,
    frame_id: str,
    objects: Sequence[Any],
    track_ids: Sequence[int],
    boxes: Any,
    fused_labels: Sequence[Sequence[str]],
) -> tuple[Any, Any]:
    """`detection_array` and `marker_array` of one frame, each box's orientation computed once."""
    orientations = _orientations(boxes)
    detections = _detections(stamp_ns, frame_id, objects, track_ids, boxes, orientations)
    return detections, _markers(stamp_ns, frame_id, track_ids, boxes, fused_labels, orientations)


def frame_messages(watched: Any, period_ns: int = 33_333_333) -> tuple[int, Any, Any]:
    """Return ``(stamp_ns, Detection3DArray, MarkerArray)`` of one watched frame.

    ``watched`` is a `rgbd_rbf.recognition.tracking.WatchedFrame`.

    Stamped with the frame's header (the input depth image's stamp and frame id); a frame
    without one (a folder of files) is stamped ``index × period_ns`` in frame ``camera``.
    What ``watch --record`` writes and the live node publishes.

    Examples
    --------
    >>> from rgbd_rbf.recognition.tracking import FrameHeader, WatchedFrame
    >>> w = WatchedFrame(0, "t", [], [], np.zeros((1, 1), np.int32), None,
    ...                  header=FrameHeader(5, "cam"))
    >>> stamp, det, markers = frame_messages(w)
    >>> stamp, det.header.frame_id, len(markers.markers)
    (5, 'cam', 1)
    """
    head = watched.header
    stamp = head.stamp_ns if head is not None else watched.index * period_ns
    frame_id = head.frame_id if head is not None else "camera"
    # `follow` computed the boxes for the tracker already
    boxes = watched.boxes or [obj.box() for obj in watched.objects]
    detections, markers = _message_pair(
        stamp, frame_id, watched.objects, watched.track_ids, boxes, watched.fused_labels
    )
    return stamp, detections, markers
