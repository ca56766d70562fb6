"""Frames per second of `watch` on the UW desk_1 frames (run pinned to one core).

    NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 taskset -c 0 python benchmarks/bench_watch.py MODEL

Reports: decode (PNG → Frame), recognition + tracking on frames already in memory, and
the two together (what `rgbd-rbf watch FOLDER` does), first frame (compilation) excluded.
"""

from __future__ import annotations

import sys
from pathlib import Path
from time import perf_counter

from rgbd_rbf.io import UW_KINECT, read_frame
from rgbd_rbf.models.persistence import load_model
from rgbd_rbf.recognition.tracking import Tracker, watch

DESK = Path(__file__).resolve().parents[2] / "shared/data/uw-rgbd-scenes-v1-desk1-cv2015"
FOLDER = DESK / "rgbd-dataset/desk/desk_1"


def main() -> None:
    model = load_model(sys.argv[1])
    depths = sorted(FOLDER.glob("*_depth.png"), key=lambda p: int(p.name.split("_")[2]))
    t0 = perf_counter()
    frames = [
        (d.name, read_frame(d, d.with_name(d.name[:-10] + ".png"), UW_KINECT)) for d in depths
    ]
    decode = (perf_counter() - t0) / len(frames)
    list(watch(frames[:1], model, Tracker(model.classes_)))  # compile / warm up
    tracker = Tracker(model.classes_)
    t0 = perf_counter()
    n_objects = sum(len(w.objects) for w in watch(frames, model, tracker))
    per = (perf_counter() - t0) / len(frames)
    print(f"{len(frames)} frames 640x480, {n_objects} objects, {len(tracker.tracks)} tracks")
    print(
        f"decode {decode * 1e3:.1f} ms/frame; recognize+track {per * 1e3:.1f} ms/frame "
        f"= {1 / per:.1f} fps; with decode {1 / (per + decode):.1f} fps"
    )


if __name__ == "__main__":
    main()
