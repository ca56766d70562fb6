"""`rgbd_rbf.evaluation.containers`: an object's pieces in its box, the desk mug and YCB frames."""

import numpy as np
import pytest

from rgbd_rbf.evaluation.containers import (
    YCB_HAND_BOXES,
    desk_mug_frames,
    pieces_in_box,
    ycb_frame,
)


def _labels():
    labels = np.zeros((20, 20), np.int32)
    labels[5:15, 5:10] = 1  # inside the box
    labels[5:15, 10:15] = 2  # inside the box
    labels[0:3, :] = 3  # outside
    labels[10:20, 14:20] = 4  # 6 of its 60 pixels in the box: not half
    return labels


def test_a_region_counts_when_half_of_it_lies_in_the_box():
    labels = _labels()
    assert pieces_in_box(labels, (5, 15, 5, 15), np.ones(labels.shape, bool)) == 2


def test_a_region_too_small_beside_the_box_does_not_count():
    labels = _labels()
    labels[5, 5] = 5  # one pixel, all of it inside: under 5 % of the box's 100 pixels
    assert pieces_in_box(labels, (5, 15, 5, 15), np.ones(labels.shape, bool)) == 2


def test_only_valid_pixels_make_the_box_s_area():
    labels = np.zeros((20, 20), np.int32)
    labels[5:15, 5:15] = 1
    labels[5, 5:9] = 2  # 4 pixels: under 5 % of 100, over 5 % of 40
    valid = np.zeros(labels.shape, bool)
    valid[5:9, 5:15] = True
    assert pieces_in_box(labels, (5, 15, 5, 15), np.ones(labels.shape, bool)) == 1
    assert pieces_in_box(labels, (5, 15, 5, 15), valid) == 2


@pytest.mark.real
@pytest.mark.shared
def test_the_desk_mug_frames_and_the_ycb_frames_load(shared_data):
    frames = desk_mug_frames(shared_data)
    assert len(frames) == 37 and frames[0][0] == "desk_1_5"
    _, frame, (top, bottom, left, right) = frames[0]
    assert frame.depth.shape == (480, 640) and 0 <= top < bottom <= 480 and left < right
    assert {name for name, _ in YCB_HAND_BOXES} == {f"{k:06d}" for k in range(1, 6)}
    ycb = ycb_frame(shared_data, "000001")
    assert ycb.depth.shape == (480, 640) and np.isfinite(ycb.depth).any()
