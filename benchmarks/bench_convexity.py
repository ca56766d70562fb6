"""CPU time of the convexity segmentation against the depth gap, timed in the same run.

    python benchmarks/bench_convexity.py [--repeats 9] [--data ../shared/data]

On the PCL Kinect scene and eight mOSD frames (640×480): per frame, the median thread CPU
time (``time.thread_time``) of `remove_support_planes` + `segment_convex` (the convexity
default's two steps) and of `segment_frame` (the PCL-identical depth gap, dominant plane
out), then the median over frames and the ratio of the two medians. CPU time, not wall
time, because the project's machines are shared: a process waiting for the core does not
count, so the ratio moves much less with the load than `run.py`'s wall-clock medians (it
still moves with cache contention). Compile time is excluded (one untimed call first). To
compare two versions, run this file with each one's ``src`` first on ``PYTHONPATH``,
alternately, in one session. This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
FRAMES = [
    "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd",
    *(f"osd-mosd-pcl/test/test{i}.pcd" for i in (0, 10, 13, 33, 40)),
    *(f"osd-mosd-pcl/learn/learn{i}.pcd" for i in (1, 21, 35)),
]


def _cpu_ms(run, repeats: int) -> float:
    """Median thread CPU time of ``run()``, milliseconds, after one untimed call."""
    run()
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        run()
        times.append(time.thread_time() - start)
    return 1000 * statistics.median(times)


def _frame_ms(xyz, repeats: int) -> tuple[float, float]:
    """CPU ms of the convexity mode (supports + regions) and of the depth gap on one frame."""
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex, segment_frame

    def convexity():
        return segment_convex(xyz, valid=remove_support_planes(xyz).valid)

    return _cpu_ms(convexity, repeats), _cpu_ms(lambda: segment_frame(xyz), repeats)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="timed runs per frame")
    parser.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    args = parser.parse_args()

    from rgbd_rbf.io import read_pcd

    convex, gap = [], []
    print("| frame | convexity ms CPU | depth gap ms CPU | × |\n|---|---|---|---|")
    for name in FRAMES:
        xyz = read_pcd(args.data / name).xyz
        c, g = _frame_ms(xyz, args.repeats)
        convex.append(c)
        gap.append(g)
        print(f"| {Path(name).stem} | {c:.2f} | {g:.2f} | {c / g:.1f} |")
    mc, mg = statistics.median(convex), statistics.median(gap)
    print(f"| **median** | **{mc:.2f}** | **{mg:.2f}** | **{mc / mg:.1f}** |")


if __name__ == "__main__":
    main()
