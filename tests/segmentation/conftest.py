"""Fixtures of the segmentation tests: the demo's desk frame with its supports."""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
import pytest


@dataclass(frozen=True)
class DeskFrame:
    """UW desk_1 frame 25 back-projected, its supports, and `segment_convex`'s defaults."""

    xyz: np.ndarray  # (480, 640, 3) float32, metres
    found: object  # SupportSurfaces
    support: object  # the dominant SupportPlane
    plane: np.ndarray  # (4,) float32: its normal and offset, as the kernels read it
    ok: np.ndarray  # (480, 640) bool: finite and on no support
    defaults: dict  # segment_convex's defaults, grow_iterations made explicit


@pytest.fixture(scope="session")
def desk_frame_25(shared_data) -> DeskFrame:
    from rgbd_rbf import CameraIntrinsics, read_rgbd, segment
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex

    desk = shared_data / "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"
    camera = CameraIntrinsics(570.3, 570.3, 319.0, 239.0, 640, 480)
    frame = read_rgbd(desk / "desk_1_25_depth.png", desk / "desk_1_25.png", intrinsics=camera)
    xyz = np.ascontiguousarray(segment(frame).xyz, np.float32)  # the back-projected depth
    found = remove_support_planes(xyz)
    support = next(p for p in found.planes if p.dominant)
    defaults = {
        k: p.default
        for k, p in inspect.signature(segment_convex).parameters.items()
        if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
    }
    defaults["grow_iterations"] = 2 * defaults["crease_reach"] + 4
    return DeskFrame(
        xyz, found, support, np.array([*support.normal, support.offset], np.float32),
        np.isfinite(xyz).all(axis=2) & found.valid, defaults,
    )  # fmt: skip
