"""Detections back into ROS, without ROS installed: messages, bags, ``/tf``.

``DetectionRecorder`` writes what `rgbd_rbf.recognition.tracking.watch` finds as a ROS 2 bag
(MCAP by default, message definitions inside) of ``vision_msgs/msg/Detection3DArray`` and
``visualization_msgs/msg/MarkerArray``, one of each per input frame, stamped with the input
depth image's header (poses from ``/tf`` are read in `rgbd_rbf.io.tf`). Needs the extra
``bags`` (rosbags).
"""

from importlib import resources
from pathlib import Path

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
    "fastdds_profile",
    "marker_array",
]


def fastdds_profile() -> Path:
    """Path of the shipped Fast DDS profile for camera images between local processes.

    Shared memory with segments that hold whole frames, discovery on the loopback, quick
    resends of a lost sample; give it to every process of the pipeline as
    ``FASTRTPS_DEFAULT_PROFILES_FILE`` (docs/robots.md).

    Examples
    --------
    >>> fastdds_profile().name
    'fastdds_camera.xml'
    """
    return Path(str(resources.files("rgbd_rbf.ros") / "dds" / "fastdds_camera.xml"))
