"""A frame's arrays: a cloud's points as they are, a depth frame back-projected."""

import numpy as np

from rgbd_rbf.geometry import backproject
from rgbd_rbf.io import KINECT_V1, Frame, PointCloud
from rgbd_rbf.recognition._frames import frame_arrays, frame_points


def test_a_cloud_gives_its_own_points_and_colour():
    xyz = np.random.default_rng(0).uniform(0.5, 2.0, (4, 5, 3)).astype(np.float32)
    rgb = np.zeros((4, 5, 3), np.uint8)
    points, colour = frame_arrays(PointCloud(xyz=xyz, rgb=rgb))
    np.testing.assert_array_equal(points, xyz)
    np.testing.assert_array_equal(colour, rgb)


def test_a_depth_frame_is_back_projected_into_the_given_buffer():
    depth = np.full((480, 640), 1.25, np.float32)
    frame = Frame(depth=depth, intrinsics=KINECT_V1)
    out = np.empty((480, 640, 3), np.float32)
    points = frame_points(frame, out)
    assert points is out
    np.testing.assert_array_equal(points, backproject(depth, KINECT_V1))
