import pytest

from rgbd_rbf.datasets import block_split, random_split
from rgbd_rbf.datasets.splits import video_split
from rgbd_rbf.errors import InputError


def test_video_split_rules():
    assert [video_split(v) for v in (1, 2, 4)] == ["train", "test", "train"]
    assert [video_split(v, "extrapolate") for v in (1, 2, 4)] == ["train", "train", "test"]
    assert video_split(3) == ""
    with pytest.raises(InputError, match="split rule 'random': expected one of default"):
        video_split(1, "random")


def test_block_split_leaves_a_gap_between_the_blocks():
    split = block_split(range(1, 101), test_fraction=0.25, gap=5)
    train = [f for f, s in split.items() if s == "train"]
    test = [f for f, s in split.items() if s == "test"]
    assert (min(train), max(train), min(test), max(test)) == (1, 70, 76, 100)
    assert min(test) - max(train) == 6  # 5 frames left out
    # cut on frame numbers: a subset is split where the whole sequence is
    subset = block_split([1, 30, 70, 71, 76, 100], test_fraction=0.25, gap=5)
    assert subset == {1: "train", 30: "train", 70: "train", 71: "", 76: "test", 100: "test"}
    assert block_split([], test_fraction=0.5) == {}


def test_block_split_rejects_bad_fraction():
    with pytest.raises(InputError, match=r"test_fraction must be in \(0, 1\); got 1.5"):
        block_split([1, 2], test_fraction=1.5)
    with pytest.raises(InputError, match=r"test_fraction must be in \(0, 1\); got 0"):
        random_split(["a"], test_fraction=0)


def test_random_split_is_stratified_seeded_and_puts_singletons_in_test():
    labels = ["a"] * 50 + ["b"] * 10 + ["c"]
    split = random_split(labels, seed=3)
    assert split == random_split(labels, seed=3)
    assert split != random_split(labels, seed=4)
    assert split[:50].count("test") == 19  # round(0.38 · 50)
    assert split[50:60].count("test") == 4
    assert split[60] == "test"


def test_calibration_groups_hold_out_videos_blocks_and_scenes():
    from rgbd_rbf.datasets import calibration_groups

    objects = ["apple_1", "apple_1", "banana_1", "banana_1", "mug_5", "mug_5", "x", "x"]
    views = ["1_3", "4_3", "1_3", "1_25", "desk_1_3", "desk_1_41", "learn3", "test40"]
    groups = calibration_groups(objects, views, block=20).tolist()
    assert groups == [
        "apple_1:1",  # two videos: a whole elevation per group
        "apple_1:4",
        "banana_1:1:0",  # one video: blocks of 20 frames
        "banana_1:1:1",
        "mug_5:0",  # sweep frames: blocks
        "mug_5:2",
        "learn3",  # a scene: the view itself
        "test40",
    ]


def test_calibration_groups_errors():
    from rgbd_rbf.datasets import calibration_groups
    from rgbd_rbf.errors import InputError

    with pytest.raises(InputError, match="same length"):
        calibration_groups(["a"], ["1_1", "1_2"])
    with pytest.raises(InputError, match="block must be >= 1"):
        calibration_groups(["a"], ["1_1"], block=0)
