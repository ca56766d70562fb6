"""Scene frames' roles, the scoring of label sets and the background grid's selection."""

from __future__ import annotations

import numpy as np
import scipy.io

from rgbd_rbf.evaluation.scenes import (
    Recognized,
    Regions,
    class_marked,
    desk_frames,
    filter_figures,
    score_rotation,
    select_rule,
)
from rgbd_rbf.evaluation.scenes._frames import DESK, DESK_FRAMES, Box, SceneFrame
from rgbd_rbf.evaluation.scenes._regions import desk_roles, mosd_roles
from rgbd_rbf.features import BackgroundRule, RegionGeometry


def _geometry(depth, extent, top=None, base=None):
    n = len(depth)
    top = np.full(n, 0.1) if top is None else np.asarray(top, float)
    base = np.zeros(n) if base is None else np.asarray(base, float)
    return RegionGeometry(np.asarray(depth, float), np.asarray(extent, float), top, base)


def test_a_desk_region_belongs_to_the_box_holding_half_its_pixels_and_one_is_the_object():
    labels = np.array([[1, 1, 2, 3], [1, 1, 2, 3], [4, 4, 4, 3]])
    box = Box("mug", 0, 2, 0, 3)  # rows 0-1, columns 0-2
    roles, owner, main, fragment = desk_roles(labels, 4, [box])
    assert roles.tolist() == ["object", "part", "unlabelled", "unlabelled"]
    assert owner.tolist() == [0, 0, -1, -1] and main.tolist() == [True, False, False, False]
    assert not fragment.any()


def test_an_mosd_region_is_an_object_when_it_matches_one_and_a_fragment_when_on_objects():
    truth = np.array([[1, 1, 1, 0], [1, 1, 1, 0], [0, 0, 0, 0]])
    labels = np.array([[1, 1, 2, 3], [1, 1, 1, 3], [4, 4, 4, 3]])  # region 2: a piece
    roles, _, main, fragment = mosd_roles(labels, 4, truth)
    assert roles.tolist() == ["object", "background", "background", "background"]
    assert main.tolist() == [True, False, False, False]
    assert fragment.tolist() == [False, True, False, False]


def test_filter_figures_count_marks_per_role_and_source():
    regions = Regions(
        _geometry([1, 1, 1, 1], [0.1, 0.1, 0.1, 0.1]),
        np.array(["mosd", "desk", "mosd", "desk"]),
        np.array(["object", "object", "background", "unlabelled"]),
        np.array([False, False, True, False]),
    )
    f = filter_figures(regions, np.array([False, True, False, True]))
    assert (f["objects_lost"], f["mosd_objects_lost"], f["desk_objects_lost"]) == (0.5, 0.0, 1.0)
    assert f["mosd_background_marked"] == 0.0 and f["desk_unlabelled_marked"] == 1.0
    assert f["kept_background_kinds"] == {"fragment": 1, "support": 0}


def _side():
    # two objects (0.1 m, 0.3 m) and two background regions (0.5 m, 0.9 m long)
    return Regions(
        _geometry([1, 1, 1, 1], [0.1, 0.3, 0.5, 0.9]),
        np.array(["mosd"] * 4),
        np.array(["object", "object", "background", "background"]),
        np.zeros(4, bool),
    )


def test_the_selection_marks_most_background_within_the_loss_budget():
    sizes = {"mug": np.array([[0.1, 0.08, 0.08]])}
    grid = {"max_extent": (None, 0.8, 0.4, 0.2)}
    rule, figures, frontier = select_rule(_side(), sizes, grid=grid)
    assert rule.max_extent == 0.4  # 0.2 would lose the 0.3 m object
    assert figures["objects_lost"] == 0.0 and figures["mosd_background_marked"] == 1.0
    assert frontier["0.1"] == 0.5  # mean of mOSD background (1.0) and desk (none: 0)


def test_the_selection_never_hides_a_training_class_by_its_size():
    sizes = {"board": np.array([[0.45, 0.3, 0.2]] * 10)}  # every board longer than 0.4 m
    rule, figures, _ = select_rule(_side(), sizes, grid={"max_extent": (None, 0.8, 0.4)})
    assert rule.max_extent == 0.8 and figures["mosd_background_marked"] == 0.5
    assert class_marked(rule, sizes) == {"board": 0.0}
    assert class_marked(BackgroundRule(max_extent=0.4), sizes) == {"board": 1.0}


def test_a_rotation_counts_found_objects_and_false_sets_with_marks_emptying_sets(tmp_path):
    box = Box("coffee_mug", 0, 2, 0, 2)
    frame = SceneFrame("desk_1_1", "desk", tmp_path / "d.png", boxes=(box,))
    rec = Recognized(
        frame, np.array([[1, 1], [1, 1], [2, 2]]), [("coffee_mug",), ("ball",)],
        np.zeros((2, 12)), _geometry([1, 1], [0.1, 0.1]),
        np.array(["object", "unlabelled"]), np.array([0, -1]), np.array([True, False]),
        np.zeros(2, bool), 1, 0.0, 0.0,
    )  # fmt: skip
    kept = score_rotation("desk:block1", [rec], [np.zeros(2, bool)])["all"]
    assert (kept["found"], kept["false_sets"], kept["false_kinds"]["background"]) == (1, 1, 1)
    marked = score_rotation("desk:block1", [rec], [np.array([False, True])])["all"]
    assert (marked["found"], marked["false_sets"], marked["classified_per_frame"]) == (1, 0, 1.0)


def test_desk_frames_read_the_boxes_one_based_inclusive_into_zero_based(tmp_path):
    root = tmp_path / DESK / DESK_FRAMES
    root.mkdir(parents=True)
    for n in (1, 3):
        (root / f"desk_1_{n}_depth.png").write_bytes(b"")
    box = {"category": "cap", "top": 11, "bottom": 20, "left": 31, "right": 40}
    cells = np.empty(3, dtype=object)
    cells[0], cells[1], cells[2] = np.array([box]), np.zeros(0), np.zeros(0)
    scipy.io.savemat(root.parent / "desk_1.mat", {"bboxes": cells})
    frames = desk_frames(tmp_path)
    assert [f.name for f in frames] == ["desk_1_1", "desk_1_3"]  # frame 2 is not shipped
    assert frames[0].boxes == (Box("cap", 10, 20, 30, 40),) and frames[1].boxes == ()
    assert frames[0].side == "A"
