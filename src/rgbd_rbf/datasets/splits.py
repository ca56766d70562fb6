"""Train/test split rules that keep near-duplicate neighbour frames on one side.

Adjacent turntable or sweep frames are near-duplicates (a turntable turns about 1.5° between
UW frames), so a random split puts almost the same view in train and test and flatters any
classifier. The rules here split by **video** (UW camera elevation) or by **contiguous frame
blocks** with a gap. :func:`random_split` (the paper's Table I style, 62 % / 38 %) is kept for
comparison with the paper's numbers only.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Hashable, Sequence

import numpy as np

from rgbd_rbf.errors import InputError

from .holdouts import leave_one_class_out, leave_one_instance_out
from .rotations import Fold, Rotation, shift_rotations

# The rotations of the honest split are defined in rotations.py and holdouts.py and
# re-exported here.
__all__ = [
    "SPLIT_RULES",
    "VIDEO_SPLITS",
    "Fold",
    "Rotation",
    "block_split",
    "calibration_groups",
    "leave_one_class_out",
    "leave_one_instance_out",
    "random_split",
    "shift_rotations",
    "turntable_videos",
    "video_split",
]

SPLIT_RULES = ("default", "extrapolate", "random")
"""Names of the split rules the layout writers accept.

``default``
    The honest "new elevation" split: UW turntable videos 1 and 4 (about 30° and 60° camera
    elevation) train, video 2 (45°) tests — a view height never seen in training, between two
    that were (interpolation). mOSD keeps its own learn/test; single-video sequences and the
    desk sweep are split in contiguous frame blocks.
``extrapolate``
    As ``default`` but UW video 4 (60°, the highest) is held out and videos 1, 2 train: a new
    elevation outside the trained range, the harder case.
``random``
    Stratified random 62 % train / 38 % test per class, seeded (the paper's Table I protocol);
    it puts neighbour frames on both sides and so flatters every classifier.
"""

VIDEO_SPLITS = {
    "default": {1: "train", 4: "train", 2: "test"},
    "extrapolate": {1: "train", 2: "train", 4: "test"},
}
"""UW turntable video number → split, per rule."""


def video_split(video: int, rule: str = "default") -> str:
    """Return the split of a UW turntable video under ``rule``.

    Parameters
    ----------
    video : int
        UW video number (1, 2 or 4: camera elevations of about 30°, 45°, 60°).
    rule : {"default", "extrapolate"}

    Returns
    -------
    str
        ``"train"``, ``"test"``, or ``""`` for an unknown video.

    Examples
    --------
    >>> video_split(2), video_split(2, "extrapolate")
    ('test', 'train')
    """
    if rule not in VIDEO_SPLITS:
        raise InputError(f"split rule {rule!r}: expected one of {', '.join(VIDEO_SPLITS)}")
    return VIDEO_SPLITS[rule].get(int(video), "")


def block_split(
    frames: Sequence[int], *, test_fraction: float = 0.3, gap: int = 5
) -> dict[int, str]:
    """Split frame numbers into a first block (train) and a last block (test), by number.

    The blocks are cut on the span of frame numbers (first to last), not on their rank, so a
    subset of a sequence (a sample) is split where the whole sequence would be. The ``gap``
    frame numbers before the test block are left out (split ``""``) so that no test frame is a
    neighbour of a train frame.

    Parameters
    ----------
    frames : sequence of int
        Frame numbers (any order, duplicates allowed).
    test_fraction : float
        Fraction of the span of frame numbers in the test block, in (0, 1).
    gap : int
        Number of frame numbers left out between the blocks.

    Returns
    -------
    dict
        Frame number → ``"train"``, ``"test"`` or ``""``.

    Examples
    --------
    >>> split = block_split(range(1, 11), test_fraction=0.3, gap=1)
    >>> [split[f] for f in range(1, 11)]
    ['train', 'train', 'train', 'train', 'train', 'train', '', 'test', 'test', 'test']
    """
    if not 0.0 < test_fraction < 1.0:
        raise InputError(f"test_fraction must be in (0, 1); got {test_fraction}")
    distinct = sorted(set(int(f) for f in frames))
    if not distinct:
        return {}
    span = distinct[-1] - distinct[0] + 1
    first_test = distinct[-1] - max(1, round(test_fraction * span)) + 1
    out = {}
    for frame in distinct:
        out[frame] = (
            "test" if frame >= first_test else ("" if frame >= first_test - gap else "train")
        )
    return out


def random_split(
    labels: Sequence[Hashable], *, test_fraction: float = 0.38, seed: int = 0
) -> list[str]:
    """Stratified random split: ``test_fraction`` of each class to test, the rest to train.

    A class with a single row goes to test (it cannot be on both sides; it then measures
    rejection of an unknown class).

    Parameters
    ----------
    labels : sequence
        One class label per row.
    test_fraction : float
        In (0, 1); the paper's Table I uses 38 % test.
    seed : int
        Seed of the random generator (same seed → same split).

    Returns
    -------
    list of str
        ``"train"`` or ``"test"`` per row, in the order of ``labels``.

    Examples
    --------
    >>> random_split(["a"] * 5 + ["b"], test_fraction=0.4, seed=0).count("test")
    3
    """
    if not 0.0 < test_fraction < 1.0:
        raise InputError(f"test_fraction must be in (0, 1); got {test_fraction}")
    rng = np.random.default_rng(seed)
    by_label: dict[Hashable, list[int]] = defaultdict(list)
    for i, label in enumerate(labels):
        by_label[label].append(i)
    out = ["train"] * len(labels)
    for label in sorted(by_label, key=str):
        index = by_label[label]
        n_test = len(index) if len(index) < 2 else max(1, round(test_fraction * len(index)))
        for i in rng.permutation(index)[:n_test]:
            out[int(i)] = "test"
    return out


def calibration_groups(
    objects: Sequence[Hashable] | np.ndarray,
    views: Sequence[Hashable] | np.ndarray,
    *,
    block: int = 20,
) -> np.ndarray:
    """Calibration groups for ``RBFSetClassifier(coverage=...).fit(X, y, groups=...)``.

    Coverage is calibrated on groups held out from fitting, so a group must gather what a
    new viewpoint would *not* share with training: near-duplicate neighbours stay together.

    - a turntable view ``<video>_<frame>``: ``object:video`` — a whole camera elevation is
      held out, as the honest split does; an object seen in one video only gets blocks of
      ``block`` frames instead (``object:video:frame // block``);
    - a sweep frame ``<name>_<number>`` (UW desk_1): ``object:number // block``;
    - anything else (an mOSD frame, a scene): the view itself.

    Parameters
    ----------
    objects, views : (n,) sequences
        The ``object`` and ``view`` columns of a feature table.
    block : int, default 20
        Frames per block where a sequence has no second video.

    Returns
    -------
    (n,) str array

    Examples
    --------
    >>> calibration_groups(["apple_1"] * 3 + ["banana_1"] * 2 + ["box#2"],
    ...                    ["1_5", "4_9", "1_80", "1_3", "1_45", "learn3"]).tolist()
    ['apple_1:1', 'apple_1:4', 'apple_1:1', 'banana_1:1:0', 'banana_1:1:2', 'learn3']
    """
    if len(objects) != len(views):
        raise InputError(
            f"objects and views must have the same length; got {len(objects)} and {len(views)}"
        )
    if block < 1:
        raise InputError(f"block must be >= 1 frame; got {block}")
    parsed = [_view_parts(str(v)) for v in views]
    videos = defaultdict(set, turntable_videos(objects, views))
    out = []
    for obj, view, (video, frame) in zip(objects, views, parsed, strict=True):
        if frame is None:
            out.append(str(view))
        elif video is None:
            out.append(f"{obj}:{frame // block}")
        elif len(videos[str(obj)]) > 1:
            out.append(f"{obj}:{video}")
        else:
            out.append(f"{obj}:{video}:{frame // block}")
    return np.array(out, dtype=str)


def turntable_videos(
    objects: Sequence[Hashable] | np.ndarray, views: Sequence[Hashable] | np.ndarray
) -> dict[str, set[str]]:
    """Return the videos (camera elevations) each turntable object is seen in, by object id.

    Only turntable views (``<video>_<frame>``) count; sweep frames and scenes are left out.

    Examples
    --------
    >>> videos = turntable_videos(["apple_1", "apple_1", "box#2"], ["1_5", "4_9", "learn3"])
    >>> {obj: sorted(v) for obj, v in videos.items()}
    {'apple_1': ['1', '4']}
    """
    videos: dict[str, set[str]] = defaultdict(set)
    for obj, view in zip(objects, views, strict=True):
        video, _frame = _view_parts(str(view))
        if video is not None:
            videos[str(obj)].add(video)
    return dict(videos)


def _view_parts(view: str) -> tuple[str | None, int | None]:
    """``"2_41"`` → ("2", 41); ``"desk_1_33"`` → (None, 33); ``"learn3"`` → (None, None)."""
    head, _, tail = view.rpartition("_")
    if not tail.isdigit() or not head:
        return None, None
    return (head, int(tail)) if head.isdigit() else (None, int(tail))
