"""Containers and multi-part objects: how many regions one object falls into.

The desk_1 frames of UW RGB-D Scenes annotate the coffee mug with a box; the YCB (PoseCNN
demo) frames ship no annotation, so the containers and multi-part objects there have boxes
drawn by hand on the colour images (:data:`YCB_HAND_BOXES`). An object's *pieces* are the
regions with at least half their pixels inside its box and at least 5 % of the box's valid
pixels (:func:`pieces_in_box`): one piece = the object is one region. Regions of other
objects reaching into the box count too when they fill half their pixels there, so a count
above one is read on an overlay before it is called a split.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from rgbd_rbf.io import Frame

__all__ = [
    "DESK_FOLDER",
    "UW_CAMERA",
    "YCB_CAMERA",
    "YCB_FOLDER",
    "YCB_HAND_BOXES",
    "desk_mug_frames",
    "pieces_in_box",
    "ycb_frame",
]

#: the desk_1 frames under the shared data folder
DESK_FOLDER = Path("uw-rgbd-scenes-v1-desk1-cv2015")
#: the YCB (PoseCNN demo) frames under the shared data folder
YCB_FOLDER = Path("posecnn-demo-ycb-objects")
#: (frame, object): (top, bottom, left, right) pixels, drawn by hand on the colour images
YCB_HAND_BOXES = {
    ("000001", "drill"): (120, 370, 40, 270),
    ("000002", "mug"): (10, 130, 495, 590),
    ("000003", "bowl"): (190, 410, 325, 540),
    ("000004", "pitcher"): (70, 360, 235, 455),
    ("000005", "drill"): (195, 420, 255, 490),
}
#: fx, fy, cx, cy of the desk_1 frames (UW RGB-D Scenes' Kinect)
UW_CAMERA = (570.3, 570.3, 319.0, 239.0)
#: fx, fy, cx, cy of the YCB frames
YCB_CAMERA = (1066.778, 1067.487, 312.9869, 241.3109)


def pieces_in_box(labels: ArrayLike, box: tuple[int, int, int, int], valid: ArrayLike) -> int:
    """Return how many regions lie in ``box``: half their pixels inside, 5 % of its valid ones.

    Parameters
    ----------
    labels : (H, W) int
        Regions 1..R, 0 = none.
    box : (top, bottom, left, right) int
        The object's box, rows ``top:bottom`` and columns ``left:right``.
    valid : (H, W) bool
        The pixels with a point (the box's area counts only those).

    Examples
    --------
    >>> labels = np.zeros((10, 10), np.int32)
    >>> labels[2:8, 2:5], labels[2:8, 5:8], labels[0:2, :] = 1, 2, 3
    >>> pieces_in_box(labels, (2, 8, 2, 8), np.ones((10, 10), bool))
    2
    """
    lab = np.asarray(labels)
    top, bottom, left, right = box
    inside = np.zeros(lab.shape, bool)
    inside[top:bottom, left:right] = True
    total = np.bincount(lab.ravel())
    within = np.bincount(lab[inside], minlength=total.size)
    area = int(np.count_nonzero(np.asarray(valid)[inside]))
    ids = np.arange(total.size)
    ok = (ids > 0) & (2 * within >= total) & (within >= 0.05 * max(area, 1))
    return int(np.count_nonzero(ok))


def desk_mug_frames(data: str | Path) -> list[tuple[str, Frame, tuple[int, int, int, int]]]:
    """Return ``(name, frame, box)`` of every desk_1 frame whose annotation holds the mug.

    ``data`` is the shared data folder; the boxes come from the folder's
    ``objects_index.csv``, in its order.

    Examples
    --------
    >>> frames = desk_mug_frames("../shared/data")  # doctest: +SKIP
    >>> len(frames), frames[0][0]  # doctest: +SKIP
    (37, 'desk_1_5')
    """
    from rgbd_rbf.io import CameraIntrinsics, read_rgbd

    folder = Path(data) / DESK_FOLDER
    camera = CameraIntrinsics(*UW_CAMERA, 640, 480)
    with (folder / "objects_index.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["category"] == "coffee_mug"]
    out = []
    for row in rows:
        frame = read_rgbd(folder / row["depth_file"], folder / row["file"], intrinsics=camera)
        box = (int(row["top"]), int(row["bottom"]), int(row["left"]), int(row["right"]))
        out.append((Path(row["file"]).stem, frame, box))
    return out


def ycb_frame(data: str | Path, name: str) -> Frame:
    """Return the YCB frame ``name`` (``"000001"`` … ``"000005"``) as an RGB-D frame.

    Examples
    --------
    >>> frame = ycb_frame("../shared/data", "000001")  # doctest: +SKIP
    >>> frame.depth.shape  # doctest: +SKIP
    (480, 640)
    """
    from rgbd_rbf.io import CameraIntrinsics, read_rgbd

    folder = Path(data) / YCB_FOLDER
    camera = CameraIntrinsics(*YCB_CAMERA, 640, 480)
    return read_rgbd(folder / f"{name}-depth.png", folder / f"{name}-color.png",
                     intrinsics=camera, depth_encoding="ycb")  # fmt: skip
