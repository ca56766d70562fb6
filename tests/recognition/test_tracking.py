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
