"""Speed of back-projection, support-plane removal and depth-gap segmentation.

Run: ``python benchmarks/bench_segmentation.py [--repeats 50]`` from the repository root.
One core (the process is pinned to CPU 0 where the OS allows). For each frame: min and median
over repeats of each stage, the fast (numba) segmentation against the numpy/scipy reference
in the same run, and the first call's time (numba compile or cache load) reported apart.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from functools import partial
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
FRAMES = [
    "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd",
    "osd-mosd-pcl/learn/learn0.pcd",
    "osd-mosd-pcl/test/test33.pcd",
]


def _timed(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) * 1e3, statistics.median(times) * 1e3


def _first_call(fn):
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--data", type=Path, default=DATA)
    args = parser.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})

    t0 = time.perf_counter()
    from rgbd_rbf.geometry import backproject
    from rgbd_rbf.io import KINECT_V1, read_pcd
    from rgbd_rbf.segmentation import remove_support_plane, segment_points
    from rgbd_rbf.segmentation.reference import segment_points_reference

    print(f"import: {(time.perf_counter() - t0) * 1e3:.0f} ms")
    rows = []
    for i, name in enumerate(FRAMES):
        xyz = read_pcd(args.data / name).xyz
        depth = xyz[..., 2].copy()
        ok = np.isfinite(xyz).all(axis=2)
        t0 = time.perf_counter()
        valid, plane = remove_support_plane(xyz)
        if i == 0:
            ms = (time.perf_counter() - t0) * 1e3
            print(f"first call plane removal (compile or cache load): {ms:.0f} ms")
        stages = {
            "back-projection": partial(backproject, depth, KINECT_V1),
            "plane removal": partial(remove_support_plane, xyz),
            "plane reuse (stream)": partial(remove_support_plane, xyz, previous_plane=plane),
            "segmentation (numba)": partial(segment_points, xyz, max_gap=0.01),
            "segmentation, no plane": partial(segment_points, xyz, max_gap=0.01, valid=valid),
            "segmentation (numpy ref)": partial(segment_points_reference, xyz, ok, 0.01),
        }
        if i == 0:
            ms = _first_call(stages["segmentation (numba)"])
            print(f"first call segmentation (compile or cache load): {ms:.0f} ms")
        result = {k: _timed(f, args.repeats if "ref" not in k else 5) for k, f in stages.items()}
        rows.append((name, result, int(segment_points(xyz, max_gap=0.01).max())))
    print(f"\none core, {args.repeats} repeats (reference: 5); min / median in ms")
    for name, result, n in rows:
        print(f"\n{name}  ({n} regions at 0.01 m)")
        for stage, (lo, med) in result.items():
            print(f"  {stage:26s} {lo:8.2f} {med:8.2f}")
        ratio = result["segmentation (numpy ref)"][1] / result["segmentation (numba)"][1]
        print(f"  {'reference / numba':26s} {ratio:8.1f}×")


if __name__ == "__main__":
    main()
