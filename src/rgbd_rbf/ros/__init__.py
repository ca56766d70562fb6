"""Detections back into ROS, without ROS installed: messages, bags, ``/tf``.

``DetectionRecorder`` writes what `rgbd_rbf.recognition.tracking.watch` finds as a ROS 2 bag
(MCAP by default, message definitions inside) of ``vision_msgs/msg/Detection3DArray`` and
``visualization_msgs/msg/MarkerArray``, one of each per input frame, stamped with the input
depth image's header (poses from ``/tf`` are read in `rgbd_rbf.io.tf`). Needs the extra
``bags`` (rosbags).
"""

from rgbd_rbf.ros.messages import DETECTIONS, MARKERS, detection_array, marker_array
from rgbd_rbf.ros.recorder import DETECTIONS_TOPIC, MARKERS_TOPIC, DetectionRecorder
from rgbd_rbf.ros.typestore import detection_typestore

__all__ = [
    "DETECTIONS",
    "DETECTIONS_TOPIC",
    "MARKERS",
    "MARKERS_TOPIC",
    "DetectionRecorder",
    "detection_array",
    "detection_typestore",
    "marker_array",
]
