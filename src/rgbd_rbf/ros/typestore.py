"""A rosbags type store: ROS 2 Humble's built-in types plus the shipped vision_msgs ones."""

from __future__ import annotations

from functools import cache
from importlib import resources
from typing import Any

from ..errors import MissingExtraError

__all__ = ["VISION_MSGS", "detection_typestore"]

#: The vision_msgs types whose definitions ship in ``rgbd_rbf/ros/msg/vision_msgs``.
VISION_MSGS = (
    "ObjectHypothesis",
    "ObjectHypothesisWithPose",
    "BoundingBox3D",
    "Detection3D",
    "Detection3DArray",
)


def rosbags_module() -> Any:
    """Import rosbags' type system, or say which extra installs it."""
    try:
        import rosbags.typesys
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise MissingExtraError("writing ROS bags", "bags") from err
    return rosbags


@cache
def detection_typestore() -> Any:
    """Return a ROS 2 Humble type store with the vision_msgs types registered.

    visualization_msgs, geometry_msgs, std_msgs and tf2_msgs are rosbags' own definitions.

    Examples
    --------
    >>> "vision_msgs/msg/Detection3DArray" in detection_typestore().types
    True
    """
    rosbags = rosbags_module()
    from rosbags.typesys import get_types_from_msg

    store = rosbags.typesys.get_typestore(rosbags.typesys.Stores.ROS2_HUMBLE)
    folder = resources.files("rgbd_rbf.ros") / "msg" / "vision_msgs"
    types: dict[str, Any] = {}
    for name in VISION_MSGS:
        text = (folder / f"{name}.msg").read_text(encoding="utf-8")
        types.update(get_types_from_msg(text, f"vision_msgs/msg/{name}"))
    store.register(types)
    return store
