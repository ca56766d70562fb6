"""`rgbd_rbf.recognition.tracking`: incremental fusion equals the batch rules, tracks closed.

And the state stays bounded.
"""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.fusion import fuse_scores, fuse_sets_intersection
from rgbd_rbf.recognition.tracking import FUSION_RULES, Track, Tracker


def _views(seed: int, n_views: int, k: int = 4) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    scores = rng.uniform(-0.1, 1.0, size=(n_views, k))
    return scores >= 0.5, scores


@pytest.mark.parametrize("rule", FUSION_RULES)
@pytest.mark.parametrize("n_views", [1, 2, 7, 40])
def test_running_sums_fuse_as_the_batch_rules(rule, n_views):
    for seed in range(20):
        sets, scores = _views(seed, n_views)
        track = Track(0, np.zeros(3))
        for s, sc in zip(sets, scores, strict=True):
            track.add_view(s, sc)
        if rule == "intersection":
            expected = fuse_sets_intersection(sets, scores, fallback="majority")
        else:
            expected = fuse_scores(scores, rule=rule)[1]
        assert track.fused(rule).tolist() == expected.tolist(), (seed, rule)
        assert track.n_views == n_views and track.votes.tolist() == sets.sum(0).tolist()


def test_intersection_falls_back_to_the_majority():
    track = Track(0, np.zeros(3))
    for s in ([1, 0, 0], [0, 1, 0], [0, 1, 0]):
        track.add_view(np.array(s, bool), np.array(s, float))
    assert track.fused("intersection").tolist() == [False, True, False]


def test_unseen_tracks_are_closed_once_and_forgotten():
    t = Tracker(["a", "b"], gate=0.05, max_missed=2)
    t.update(0, [[0, 0, 1], [1, 0, 1]], [[1, 0], [0, 1]], [[0.9, 0], [0, 0.9]])
    t.update(1, [[0, 0, 1]], [[1, 0]], [[0.9, 0]])  # object 1 missed once
    assert t.update(3, [[0, 0, 1]], [[1, 0]], [[0.9, 0]]) == [0]
    assert [c.id for c in t.closed] == [1] and t.closed[0].last_frame == 0
    assert sorted(t.tracks) == [0] and t.n_closed == 1
    t.update(4, [[0, 0, 1]], [[1, 0]], [[0.9, 0]])
    assert t.closed == []  # reported once
    # seen again after being closed: a new track, not the old one
    assert t.update(5, [[1, 0, 1]], [[0, 1]], [[0, 0.9]]) == [2]
    # missed twice (frames 5, 6): matched again at 7; track 0, missed three times, closed
    assert t.update(7, [[0.01, 0, 1], [1, 0, 1]], [[1, 0], [0, 1]], [[1, 0], [0, 1]]) == [3, 2]
    assert [c.id for c in t.closed] == [0]
    assert [c.id for c in t.close_all()] == [2, 3] and t.tracks == {} and t.n_closed == 4


def test_state_stays_bounded_on_a_long_stream():
    # a new object every frame, each seen once: only the last max_missed + 1 stay open
    t = Tracker(["a"], gate=0.05, max_missed=5)
    closed = 0
    for frame in range(2000):
        t.update(frame, [[frame * 1.0, 0, 1]], [[True]], [[0.9]])
        closed += len(t.closed)
        assert len(t.tracks) <= 6
    assert closed == t.n_closed == 2000 - 6
    # one object seen for 2000 frames: one track, its state three (K,) arrays
    t = Tracker(["a", "b"], max_missed=5)
    for frame in range(2000):
        t.update(frame, [[0, 0, 1]], [[True, False]], [[0.9, 0.2]])
    (track,) = t.tracks.values()
    assert track.n_views == 2000 and track.score_sum.shape == (2,)
    assert t.labels(track) == ["a"]


def test_bad_max_missed():
    with pytest.raises(InputError, match=r"max_missed must be an int ≥ 0 \(frames\); got -1"):
        Tracker(["a"], max_missed=-1)
    with pytest.raises(InputError, match=r"max_missed must be an int ≥ 0 \(frames\); got 1.5"):
        Tracker(["a"], max_missed=1.5)


def _box(lo, hi):
    """The OrientedBox of an axis-aligned block of points from ``lo`` to ``hi`` (metres)."""
    from rgbd_rbf.features import oriented_box

    grid = np.meshgrid(*[np.linspace(a, b, 4) for a, b in zip(lo, hi, strict=True)])
    return oriented_box(np.stack([g.ravel() for g in grid], axis=1))


# two objects 8 cm apart (gate 5 cm), and the box of a region that holds both
MUG, CAN = [0.0, 0, 1], [0.08, 0, 1]
MUG_BOX, CAN_BOX = (
    _box([-0.03, -0.04, 0.98], [0.03, 0.04, 1.02]),
    _box([0.05, -0.04, 0.98], [0.11, 0.04, 1.02]),
)
BOTH_BOX = _box([-0.03, -0.04, 0.98], [0.11, 0.04, 1.02])
MERGED = [0.055, 0, 1]  # the merged region's centroid: 2.5 cm from the can's, 5.5 from the mug's
SETS, SCORES = [[True, False], [False, True]], [[0.9, 0.1], [0.1, 0.9]]


def test_a_region_merging_two_tracked_objects_is_a_view_of_both():
    t = Tracker(["mug", "can"], gate=0.05)
    assert t.update(0, [MUG, CAN], SETS, SCORES, boxes=[MUG_BOX, CAN_BOX]) == [0, 1]
    # one region holds both (its centroid matches the can's track): no new track
    assert t.update(1, [MERGED], [[False, False]], [[0.2, 0.3]], boxes=[BOTH_BOX]) == [1]
    assert sorted(t.tracks) == [0, 1]
    for track, where in zip(t.tracks.values(), (MUG, CAN), strict=True):
        assert (track.n_views, track.n_fused, track.last_frame) == (2, 1, 1)
        assert track.position.tolist() == where  # the merged centroid is neither's
    assert [t.labels(k) for k in t.tracks.values()] == [["mug"], ["can"]]
    # apart again: each to its own track, seen in every frame
    assert t.update(2, [MUG, CAN], SETS, SCORES, boxes=[MUG_BOX, CAN_BOX]) == [0, 1]
    assert [(k.n_views, k.n_fused) for k in t.tracks.values()] == [(3, 2), (3, 2)]


def test_without_boxes_the_merged_view_is_the_nearest_tracks_alone():
    t = Tracker(["mug", "can"], gate=0.05)
    t.update(0, [MUG, CAN], SETS, SCORES)
    assert t.update(1, [MERGED], [[False, False]], [[0.2, 0.3]]) == [1]
    assert [(k.n_views, k.n_fused) for k in t.tracks.values()] == [(1, 1), (2, 2)]


def test_a_region_beyond_the_gate_holding_a_track_opens_its_own():
    # the mug's region grows over something not tracked yet: its centroid moves 9 cm
    t = Tracker(["mug", "can"], gate=0.05)
    t.update(0, [MUG], SETS[:1], SCORES[:1], boxes=[MUG_BOX])
    grown = _box([-0.03, -0.04, 0.98], [0.21, 0.04, 1.02])
    assert t.update(1, [grown.centroid], [[False, True]], [[0.1, 0.8]], boxes=[grown]) == [1]
    mug, new = t.tracks.values()
    assert (mug.n_views, mug.n_fused, mug.position.tolist()) == (2, 1, MUG)
    assert (new.n_views, new.n_fused, t.labels(new)) == (1, 1, ["can"])


def test_a_box_holds_only_tracks_no_centroid_matched():
    # each region matched its own track: touching boxes do not make a merge
    t = Tracker(["mug", "can"], gate=0.05)
    t.update(0, [MUG, CAN], SETS, SCORES, boxes=[MUG_BOX, CAN_BOX])
    assert t.update(1, [MUG, CAN], SETS, SCORES, boxes=[BOTH_BOX, BOTH_BOX]) == [0, 1]
    assert [(k.n_views, k.n_fused) for k in t.tracks.values()] == [(2, 2), (2, 2)]


def test_merged_regions_are_found_in_the_fixed_frame():
    # the camera turned 60° about its vertical axis and moved: the boxes go into the fixed
    # frame, axes included (unturned, the 4 cm thin box would miss the mug's centroid)
    from rgbd_rbf.features import oriented_box

    a = np.deg2rad(60)
    cam2world = np.eye(4)
    cam2world[:3, :3] = [[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]]
    cam2world[:3, 3] = [0.3, 0.0, -0.2]
    world2cam = np.linalg.inv(cam2world)

    def seen(points_world):
        return np.asarray(points_world, float) @ world2cam[:3, :3].T + world2cam[:3, 3]

    block = np.stack([g.ravel() for g in np.meshgrid(
        np.linspace(-0.03, 0.11, 8), np.linspace(-0.04, 0.04, 4), np.linspace(0.98, 1.02, 3)
    )], axis=1)  # fmt: skip
    both_cam = oriented_box(seen(block))
    merged_cam = seen([MERGED])
    t = Tracker(["mug", "can"], gate=0.05)
    t.update(0, [MUG, CAN], SETS, SCORES, cam2world=np.eye(4), boxes=[MUG_BOX, CAN_BOX])
    ids = t.update(1, merged_cam, [[0, 0]], [[0.2, 0.3]], cam2world=cam2world, boxes=[both_cam])
    assert ids == [1] and [k.n_views for k in t.tracks.values()] == [2, 2]
    # the same region taken as if the camera had not moved: a new object, no merge
    t.update(2, merged_cam, [[0, 0]], [[0.2, 0.3]], cam2world=np.eye(4), boxes=[both_cam])
    assert [k.n_views for k in t.tracks.values()] == [2, 2, 1]


def test_a_merged_view_keeps_the_state_bounded():
    # two objects merged in every other frame for 2000 frames: two tracks, fixed-size state
    t = Tracker(["mug", "can"], gate=0.05, max_missed=3)
    for frame in range(2000):
        if frame % 2:
            t.update(frame, [MERGED], [[0, 0]], [[0.2, 0.3]], boxes=[BOTH_BOX])
        else:
            t.update(frame, [MUG, CAN], SETS, SCORES, boxes=[MUG_BOX, CAN_BOX])
    assert sorted(t.tracks) == [0, 1] and t.n_closed == 0
    assert [(k.n_views, k.n_fused) for k in t.tracks.values()] == [(2000, 1000)] * 2
    assert all(k.votes.shape == (2,) for k in t.tracks.values())


def _object(region, points, label_set=("mug",), background=""):
    from rgbd_rbf.recognition.pipeline import DetectedObject

    pts = np.asarray(points, np.float32)
    n = len(pts)
    scores = np.array([0.9, 0.1]) if not background else np.full(2, np.nan)
    return DetectedObject(
        region, np.arange(n), (1, max(n, 1)), pts, np.zeros((n, 3), np.uint8), np.zeros(12),
        label_set, scores, np.array(["mug", "can"]), background,
    )  # fmt: skip


def test_follow_keeps_the_objects_with_a_centroid_and_their_boxes():
    from rgbd_rbf.recognition.tracking import follow

    rng = np.random.default_rng(5)
    mug = _object(1, rng.normal([0, 0, 1], 0.02, (50, 3)))
    wall = _object(2, rng.normal([0, 0, 2], 0.3, (80, 3)), (), background="flat")
    holed = rng.normal([0.3, 0, 1], 0.02, (40, 3))
    holed[::4, 0] = np.nan  # some rows without a reading: a box of the others
    can = _object(3, holed, ("can",))
    empty = _object(4, np.full((5, 3), np.nan))  # no centroid: not followed
    objects = [mug, wall, can, empty]
    with pytest.warns(RuntimeWarning, match="Mean of empty slice"):  # the empty one's
        tracker = Tracker(["mug", "can"])
        watched = follow(
            tracker, np.array(["mug", "can"]), 0, "f", objects, np.zeros((1, 1), np.int32),
            None, None,
        )  # fmt: skip
    assert watched.objects == [mug, can]
    assert watched.track_ids == [0, 1]
    for obj, track in zip(watched.objects, tracker.tracks.values(), strict=True):
        want = np.nanmean(obj.points.astype(np.float64), axis=0)  # the tracker's centroid
        assert track.position.tobytes() == want.tobytes()
    assert len(watched.boxes) == 2
    for obj, box in zip(watched.objects, watched.boxes, strict=True):
        want = obj.box()
        for name in ("centroid", "center", "axes", "size"):
            assert getattr(box, name).tobytes() == getattr(want, name).tobytes()


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_a_box_centroid_is_the_nanmean_of_finite_points_bit_for_bit(dtype):
    from rgbd_rbf.recognition.tracking import _centroid, _followed

    rng = np.random.default_rng(7)
    sizes = [1, 2, 3, 9, 17, 250, 3001, 12870]
    objects = [
        _object(k, rng.normal([0.1, -0.3, 1.5], [0.1, 0.05, 0.02], (n, 3)).astype(dtype))
        for k, n in enumerate(sizes, start=1)
    ]
    kept, centroids, boxes = _followed(objects)
    assert kept == objects
    for obj, centroid, box in zip(objects, centroids, boxes, strict=True):
        assert centroid.tobytes() == _centroid(obj).tobytes() == box.centroid.tobytes()


def _scene(boxes):
    """A 60 × 80 frame of a wall 1 m away with 12 × 14 pixel boxes 20 cm in front of it."""
    from rgbd_rbf.io import CameraIntrinsics, RGBDFrame

    depth = np.full((60, 80), 1.0, np.float32)
    color = np.full((60, 80, 3), 90, np.uint8)
    for row, col, rgb in boxes:
        depth[row : row + 12, col : col + 14] = 0.8
        color[row : row + 12, col : col + 14] = rgb
    return RGBDFrame(depth, color, CameraIntrinsics(100.0, 100.0, 39.5, 29.5, 80, 60))


@pytest.mark.slow
def test_watch_keeps_no_state_that_grows_with_the_frames():
    # the whole watch loop (recognizer, scratch buffers, compiled kernels' calls, tracker), not
    # the tracker alone: three scenes in blocks of 10 frames, longer than max_missed, so tracks
    # open and close all along. Memory, not time: what Python and NumPy hold (tracemalloc) after
    # a warm-up, at the same point of the scene cycle, over two spans of 300 frames. NumPy's
    # caches of small blocks fill during the warm-up (about 40 KiB), and allocators may still
    # take a block of some 17 KiB once after it (seen on Python 3.13); a leak of one (3,) array
    # a frame would add about 33 KiB to each span, so the smaller span's growth is tested.
    import gc
    import tracemalloc

    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.recognition.tracking import watch

    scenes = [
        _scene([(10, 10, (200, 30, 30)), (30, 50, (30, 200, 30))]),
        _scene([(20, 30, (30, 30, 200))]),
        _scene([]),
    ]
    model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)), ["a", "b"] * 10)
    tracker = Tracker(model.classes_, max_missed=3)
    stream = ((f"f{i}", scenes[(i // 10) % 3]) for i in range(1020))
    held = {}
    tracemalloc.start()
    try:
        for watched in watch(stream, model, tracker, min_size=20):
            if watched.index in (419, 719, 1019):  # the last frame of a cycle, each time
                gc.collect()
                held[watched.index] = tracemalloc.get_traced_memory()[0]
            assert len(tracker.tracks) <= 3
    finally:
        tracemalloc.stop()
    assert tracker.n_closed >= 20  # tracks closed all along, not only at the end
    assert min(held[719] - held[419], held[1019] - held[719]) < 20 * 1024, held
