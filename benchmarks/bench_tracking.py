"""Per-frame cost of the tracker at the start and the end of a long stream.

    python benchmarks/bench_tracking.py --frames 100000

`rgbd_rbf.recognition.tracking.Tracker` (running counts and sums, tracks closed after
``max_missed``) is timed against a baseline in the same run: the same tracker keeping every
view's set and scores and fusing them by stacking them on each call (what ``Track.fused`` did
before), which is what made ``watch`` cost 33 ms a frame over 300 frames and 48 ms over 3,000.
The scene: 8 objects standing still (centroids with 3 mm noise) and one new object every 50
frames that stays 20 frames (it is closed 30 frames later), 7 classes, sets and scores drawn per
view with a fixed seed; per frame ``update`` plus the fused labels of every object seen, as
``watch`` does. Reported: mean microseconds per frame over frames 10–110 and over the last 100,
and their ratio, for both; the baseline stops at ``--baseline-frames`` (its cost grows)."""

from __future__ import annotations

import argparse
from time import perf_counter

import numpy as np

from rgbd_rbf.fusion import fuse_scores, fuse_sets_intersection
from rgbd_rbf.recognition.tracking import Track, Tracker

CLASSES = [f"c{k}" for k in range(7)]


class _ListTrack(Track):
    """The baseline: every view kept, fused by stacking them."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.sets: list[np.ndarray] = []
        self.scores: list[np.ndarray] = []

    def add_view(self, label_set: np.ndarray, scores: np.ndarray) -> None:
        self.n_views += 1
        self.sets.append(label_set)
        self.scores.append(scores)

    def fused(self, rule: str = "intersection", threshold: float = 0.5) -> np.ndarray:
        sets, scores = np.array(self.sets), np.array(self.scores)
        if rule == "intersection":
            return fuse_sets_intersection(sets, scores, fallback="majority")
        return fuse_scores(scores, rule=rule)[1]


class _ListTracker(Tracker):
    def update(self, frame, centroids, sets, scores, cam2world=None):
        points = np.asarray(centroids, dtype=np.float64).reshape(-1, 3)
        self.closed = self._close_older_than(frame)
        track_of = self._match(points, list(self.tracks.values()))
        ids = []
        for i, point in enumerate(points):
            track = track_of.get(i)
            if track is None:
                track = _ListTrack(self._next_id, point, first_frame=frame)
                self.tracks[track.id] = track
                self._next_id += 1
            track.position, track.last_frame = point, frame
            track.add_view(np.asarray(sets[i], bool), np.asarray(scores[i], np.float64))
            ids.append(track.id)
        return ids


def scene(frame: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (n, 3), sets (n, K), scores (n, K) of one frame."""
    still = np.array([[0.3 * k, 0.0, 1.5] for k in range(8)])
    visitor = np.array([[0.3 * (frame // 50 % 8), 0.5, 2.0]] if frame % 50 < 20 else []).reshape(
        -1, 3
    )
    points = np.vstack([still, visitor]) + rng.normal(0, 0.003, (len(still) + len(visitor), 3))
    scores = rng.uniform(0, 1, (len(points), len(CLASSES)))
    return points, scores >= 0.5, scores


def run(tracker: Tracker, n_frames: int, seed: int = 0) -> np.ndarray:
    """Seconds of each frame."""
    rng = np.random.default_rng(seed)
    out = np.empty(n_frames)
    for frame in range(n_frames):
        points, sets, scores = scene(frame, rng)
        t0 = perf_counter()
        ids = tracker.update(frame, points, sets, scores)
        [tracker.labels(tracker.tracks[i]) for i in ids]
        out[frame] = perf_counter() - t0
    return out


def report(name: str, times: np.ndarray) -> None:
    start, end = times[10:110].mean() * 1e6, times[-100:].mean() * 1e6
    print(f"{name:>9}: {len(times):>7} frames  frames 10–110 {start:8.1f} µs   last 100 "
          f"{end:8.1f} µs   ratio {end / start:5.2f}")  # fmt: skip


def main() -> None:
    """Time both trackers and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--baseline-frames", type=int, default=3_000)
    args = parser.parse_args()
    report("baseline", run(_ListTracker(CLASSES, gate=0.05), args.baseline_frames))
    report("running", run(Tracker(CLASSES, gate=0.05), args.baseline_frames))
    report("running", run(Tracker(CLASSES, gate=0.05), args.frames))


if __name__ == "__main__":
    main()
