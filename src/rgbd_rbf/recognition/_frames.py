"""A frame's arrays for the pipeline: its points in metres and its colour (private).

`rgbd_rbf.recognition.pipeline` exports `frame_arrays`; the recognizer back-projects a depth
frame into its kept buffer with `frame_points`.
"""

from __future__ import annotations

import numpy as np

from rgbd_rbf.io import Frame, PointCloud, as_frame

__all__ = ["frame_arrays", "frame_points"]


def frame_arrays(frame: Frame | PointCloud) -> tuple[np.ndarray, np.ndarray | None]:
    """Return ``(xyz (H, W, 3) float32 metres, rgb (H, W, 3) uint8 or None)`` of a frame.

    Parameters
    ----------
    frame : Frame or PointCloud
        What ``read_frame`` returns (a depth frame is back-projected with its intrinsics), or
        an organized cloud (``read_pcd``).

    Raises
    ------
    InputError
        If the cloud is not organized, or ``frame`` is neither kind.

    Examples
    --------
    >>> from rgbd_rbf.io import PointCloud
    >>> frame_arrays(PointCloud(xyz=np.zeros((2, 2, 3), np.float32)))[0].shape
    (2, 2, 3)
    """
    frame = as_frame(frame)
    return frame_points(frame), frame.color


def frame_points(frame: Frame, out: np.ndarray | None = None) -> np.ndarray:
    """``(H, W, 3)`` float32 metres: a cloud frame's points, or the depth back-projected."""
    if frame.xyz is not None:
        return frame.xyz
    from rgbd_rbf.geometry import backproject

    assert frame.depth is not None and frame.intrinsics is not None  # a depth frame has both
    return backproject(frame.depth, frame.intrinsics, out=out)
