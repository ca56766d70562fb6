import numpy as np
import pytest

from rgbd_rbf.datasets import FeatureTable
from rgbd_rbf.datasets.splits import (
    leave_one_class_out,
    leave_one_instance_out,
    shift_rotations,
)
from rgbd_rbf.errors import InputError


def _table(rows):
    """A FeatureTable from (label, object, view, split) tuples (signatures are zeros)."""
    labels, objects, views, splits = (np.array(c, dtype=str) for c in zip(*rows, strict=True))
    n = len(rows)
    paths = np.array([f"p{i}" for i in range(n)])
    return FeatureTable(
        np.zeros((n, 12)), labels, objects, views, splits, paths, np.arange(n, dtype=np.int64)
    )


def _turntable(label, obj, videos, frames, split_of):
    return [(label, obj, f"{v}_{f}", split_of[v]) for v in videos for f in frames]


SPLIT = {1: "train", 2: "test", 4: "train"}


def test_leave_one_elevation_out_tests_each_video_in_turn():
    table = _table(_turntable("ball", "ball_1", (1, 2, 4), (1, 2), SPLIT))
    rotations = shift_rotations(table)
    assert [r.name for r in rotations] == ["video1", "video2", "video4"]
    assert [r.test.tolist() for r in rotations] == [[0, 1], [2, 3], [4, 5]]
    assert [r.train.tolist() for r in rotations] == [[2, 3, 4, 5], [0, 1, 4, 5], [0, 1, 2, 3]]
    assert [(r.test_video, r.test_block, r.direction) for r in rotations] == [
        (1, 0, ""),
        (2, 1, ""),
        (4, 2, ""),
    ]
    inner = rotations[0].inner
    assert [f.name for f in inner] == ["fold0:video2", "fold1:video4"]
    assert [(f.fit.tolist(), f.validation.tolist()) for f in inner] == [
        ([4, 5], [2, 3]),
        ([2, 3], [4, 5]),
    ]
    assert rotations[0].inner_groups().tolist() == ["fold0:video2"] * 2 + ["fold1:video4"] * 2


def test_mosd_directions_multiply_the_elevation_rotations():
    rows = _turntable("ball", "ball_1", (1, 2, 4), (1,), SPLIT)
    rows += [
        ("box", f"{p}{k}.pcd#2", f"{p}{k}", s)
        for p, s in (("learn", "train"), ("test", "test"))
        for k in (0, 1)
    ]
    table = _table(rows)  # rows 3, 4 = learn0, learn1; rows 5, 6 = test0, test1
    rotations = shift_rotations(table)
    assert [r.name for r in rotations] == [
        "video1:learn>test",
        "video1:test>learn",
        "video2:learn>test",
        "video2:test>learn",
        "video4:learn>test",
        "video4:test>learn",
    ]
    assert rotations[0].test.tolist() == [0, 5, 6]
    assert rotations[0].train.tolist() == [1, 2, 3, 4]
    assert rotations[1].test.tolist() == [0, 3, 4]
    assert rotations[1].train.tolist() == [1, 2, 5, 6]
    # inner folds cut the training mOSD part in chunks of contiguous frames, per label
    assert [(f.name, f.validation.tolist()) for f in rotations[1].inner] == [
        ("fold0:video2:test-chunk0", [1, 5]),
        ("fold1:video4:test-chunk1", [2, 6]),
    ]


def test_sequence_blocks_rotate_with_the_elevations_and_keep_a_gap():
    rows = _turntable("ball", "ball_1", (1, 2, 4), (1,), SPLIT)  # rows 0, 1, 2
    rows += [("banana", "banana_1", f"1_{f}", "train") for f in range(1, 31)]  # rows 3 … 32
    table = _table(rows)
    frame = {3 + i: i + 1 for i in range(30)}

    def frames(index):
        return [frame[i] for i in index if i in frame]

    first, middle, last = shift_rotations(table, gap=2)
    assert frames(first.test) == list(range(1, 11))
    assert frames(first.train) == list(range(13, 31))  # 11, 12 are neighbours of the test block
    assert frames(middle.test) == list(range(11, 21))
    assert frames(middle.train) == [*range(1, 9), *range(23, 31)]
    assert frames(last.train) == list(range(1, 19))
    fold0, fold1 = first.inner
    assert frames(fold0.validation) == list(range(13, 21))
    assert frames(fold0.fit) == list(range(23, 31))
    assert frames(fold1.validation) == list(range(21, 31))
    assert frames(fold1.fit) == list(range(13, 19))


def test_a_sweep_is_cut_in_blocks_of_its_own_frame_span():
    rows = [("cap", "cap_4", f"desk_1_{n}", "train") for n in range(25, 66, 2)]  # 21 frames
    table = _table(rows)
    rotations = shift_rotations(table, gap=0, blocks=3)
    assert [r.name for r in rotations] == ["block0", "block1", "block2"]
    views = table.views
    # span 25 … 65 = 41 frame numbers: blocks start at 25, 39, 53
    assert views[rotations[0].test].tolist() == [f"desk_1_{n}" for n in range(25, 39, 2)]
    assert views[rotations[1].test].tolist() == [f"desk_1_{n}" for n in range(39, 53, 2)]
    assert views[rotations[2].test].tolist() == [f"desk_1_{n}" for n in range(53, 66, 2)]


def test_probe_labels_are_tested_everywhere_and_fixed_rows_keep_their_split():
    rows = _turntable("ball", "ball_1", (1, 2, 4), (1,), SPLIT)
    rows += [("cereal_box", "cereal_box_2", "2_40", "test")]  # row 3: test side only
    rows += [("ball", "ball_x", "scene", "train"), ("ball", "ball_y", "scene", "test")]
    rows += [("ball", "ball_z", "scene", "")]  # rows 4, 5, 6
    for rotation in shift_rotations(_table(rows)):
        assert {3, 5} <= set(rotation.test.tolist())
        assert 4 in rotation.train and 6 not in rotation.train and 6 not in rotation.test
        assert all(3 not in f.fit and 3 not in f.validation for f in rotation.inner)
        assert all(4 in f.fit for f in rotation.inner)
        assert rotation.inner_groups()[rotation.train.tolist().index(4)] == "fit-only"


def test_rotations_are_disjoint_and_folds_stay_inside_the_training_side():
    rng = np.random.default_rng(0)
    rows = _turntable("apple", "apple_1", (1, 2, 4), range(1, 20, 3), SPLIT)
    rows += [("banana", "banana_1", f"1_{f}", "train") for f in rng.permutation(np.arange(1, 60))]
    rows += [("mug", "coffee_mug_5", f"desk_1_{n}", "train") for n in range(1, 98, 2)]
    rows += [("box", f"learn{k}.pcd#2", f"learn{k}", "train") for k in range(9)]
    rows += [("box", f"test{k}.pcd#2", f"test{k}", "test") for k in range(7)]
    table = _table(rows)
    rotations = shift_rotations(table)
    assert len(rotations) == 6
    for rotation in rotations:
        assert not set(rotation.train) & set(rotation.test)
        assert len(rotation.inner) == 2
        validated = np.concatenate([f.validation for f in rotation.inner])
        assert len(validated) == len(set(validated.tolist()))  # each row validated once at most
        for fold in rotation.inner:
            assert not set(fold.fit) & set(fold.validation)
            assert set(fold.fit) | set(fold.validation) <= set(rotation.train)
            assert set(table.labels[fold.validation]) == {"apple", "banana", "mug", "box"}
    # each sequence frame is tested exactly twice (once per mOSD direction)
    tested = np.concatenate([r.test for r in rotations])
    banana = np.flatnonzero(table.objects == "banana_1")
    assert np.bincount(tested, minlength=len(table))[banana].tolist() == [2] * len(banana)


def test_leave_one_class_out_moves_every_row_of_the_class_to_the_test_side():
    rows = _turntable("ball", "ball_1", (1, 2, 4), (1, 2), SPLIT)
    rows += _turntable("bowl", "bowl_1", (1, 2, 4), (1, 2), SPLIT)
    table = _table(rows)  # ball rows 0 … 5, bowl rows 6 … 11
    base = shift_rotations(table)[1]
    hide_ball, hide_bowl = leave_one_class_out(table, base)
    assert hide_ball.name == "video2 -class=ball" and hide_ball.unknown_labels == ("ball",)
    assert hide_ball.train.tolist() == [6, 7, 10, 11]
    assert hide_ball.test.tolist() == [0, 1, 2, 3, 4, 5, 8, 9]
    assert all(set(table.labels[f.fit]) == {"bowl"} for f in hide_ball.inner)
    assert all(set(table.labels[f.validation]) == {"bowl"} for f in hide_ball.inner)
    assert hide_bowl.train.tolist() == [0, 1, 4, 5]
    assert base.train.tolist() == [0, 1, 4, 5, 6, 7, 10, 11]  # the base is not modified


def test_leave_one_instance_out_hides_each_object_of_a_many_object_class():
    rows = _turntable("cap", "cap_1", (1, 2, 4), (1,), SPLIT)  # rows 0, 1, 2
    rows += [("cap", "cap_4", f"desk_1_{n}", "train") for n in (1, 21, 41)]  # rows 3, 4, 5
    rows += [("box", f"learn{k}.pcd#2", f"learn{k}", "train") for k in (0, 1)]  # rows 6, 7
    rows += [("box", "test0.pcd#2", "test0", "test")]  # row 8
    table = _table(rows)
    base = shift_rotations(table, gap=0)[0]  # tests video 1 and the first desk block
    assert base.train.tolist() == [1, 2, 4, 5, 6, 7]
    derived = leave_one_instance_out(table, base)
    assert [r.name for r in derived] == [
        "video1:learn>test -object=cap_1",
        "video1:learn>test -object=cap_4",
    ]
    assert [r.new_objects for r in derived] == [("cap_1",), ("cap_4",)]
    assert derived[0].train.tolist() == [4, 5, 6, 7]
    assert derived[0].test.tolist() == [0, 1, 2, 3, 8]
    assert derived[1].train.tolist() == [1, 2, 6, 7]
    assert derived[1].test.tolist() == [0, 3, 4, 5, 8]


def test_leave_one_instance_out_skips_a_class_with_no_other_trained_object():
    rows = [("cap", "cap_1", "1_1", "train"), ("cap", "cap_4", "desk_1_1", "test")]
    rows += [("cap", "cap_1", "2_1", "test")]
    table = _table(rows)
    base = shift_rotations(table)[0]  # cap_4 has a single frame: always in block 0 = test
    assert base.train.tolist() == [2]
    (only,) = leave_one_instance_out(table, base)  # hiding cap_1 would leave no cap to train on
    assert only.new_objects == ("cap_4",)
    assert (only.train.tolist(), only.test.tolist()) == ([2], [0, 1])


def test_bad_parameters_are_one_line_errors():
    table = _table(_turntable("ball", "ball_1", (1, 2), (1,), SPLIT))
    with pytest.raises(InputError, match="gap must be >= 0 frame numbers; got -1"):
        shift_rotations(table, gap=-1)
    with pytest.raises(InputError, match="blocks must be >= 2; got 1"):
        shift_rotations(table, blocks=1)
    with pytest.raises(InputError, match="inner_folds must be >= 1; got 0"):
        shift_rotations(table, inner_folds=0)

    class Ragged:
        labels = np.array(["a", "b"])
        objects = np.array(["a"])
        views = np.array(["1_1", "1_2"])
        splits = np.array(["train", "test"])

    with pytest.raises(InputError, match="same length; got 2, 1, 2, 2"):
        shift_rotations(Ragged())
