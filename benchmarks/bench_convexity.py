"""CPU time of the convexity segmentation per stage, against the depth gap and PCL's LCCP.

    python benchmarks/bench_convexity.py [--repeats 9] [--data ../shared/data] [--no-pcl]

On the PCL Kinect scene and eight mOSD frames (640×480), all timed in the same run, per frame
the minimum over ``--repeats`` runs of the thread CPU time (``time.thread_time``) of:
`remove_support_planes` (our support removal), `segment_convex` (our regions, on the pixels
the supports leave), and `segment_frame` (the PCL-identical depth gap, dominant plane out);
and, when PCL's headers are installed, PCL 1.13 supervoxels + LCCP
(``benchmarks/pcl_lccp/lccp_harness.cpp``, built here; the min over ``--repeats`` runs of its
process CPU time around the segmentation from the points in memory, file I/O outside), fed
the points our supports leave, with the parameters ``bench_clutter.py`` chose on its first
rotation (read from ``benchmarks/bench_clutter.json``). Then the median over frames and two
like-for-like ratios: with support removal on both sides (ours: supports + regions; PCL: our
supports + supervoxels + LCCP) and without (our regions vs supervoxels + LCCP).

CPU time, not wall time, because the project's machines are shared: a process waiting for
the core does not count, so the ratios move much less with the load than `run.py`'s
wall-clock medians (they still move with cache contention; the load average is printed).
Compile time is excluded (one untimed call first). To compare two versions, run this file
with each one's ``src`` first on ``PYTHONPATH``, alternately, in one sitting. This is a
benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
HARNESS = Path(__file__).resolve().parent / "pcl_lccp" / "lccp_harness.cpp"
CLUTTER_JSON = Path(__file__).resolve().parent / "bench_clutter.json"
FRAMES = [
    "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd",
    *(f"osd-mosd-pcl/test/test{i}.pcd" for i in (0, 10, 13, 33, 40)),
    *(f"osd-mosd-pcl/learn/learn{i}.pcd" for i in (1, 21, 35)),
]


def _cpu_ms(run, repeats: int) -> float:
    """Minimum thread CPU time of ``run()`` over ``repeats`` calls, ms, after one untimed call.

    The minimum, as the LCCP harness reports: on a shared machine cache contention only ever
    adds time.
    """
    run()
    times = []
    for _ in range(repeats):
        start = time.thread_time()
        run()
        times.append(time.thread_time() - start)
    return 1000 * min(times)


def _frame_ms(xyz, repeats: int) -> tuple[float, float, float]:
    """CPU ms of our supports, our regions (on the supports' pixels) and the depth gap."""
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex, segment_frame

    valid = remove_support_planes(xyz).valid
    return (
        _cpu_ms(lambda: remove_support_planes(xyz), repeats),
        _cpu_ms(lambda: segment_convex(xyz, valid=valid), repeats),
        _cpu_ms(lambda: segment_frame(xyz), repeats),
    )


def _lccp_ms(clouds, repeats: int) -> list[float] | None:
    """PCL supervoxels + LCCP CPU ms per cloud (min of ``repeats``), or None without PCL."""
    import numpy as np

    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available
    from rgbd_rbf.segmentation import remove_support_planes

    if not pcl_lccp_available():
        print("PCL LCCP skipped: no PCL headers (apt-get install -y libpcl-dev) or no g++")
        return None
    params = json.loads(CLUTTER_JSON.read_text())["rotations"]["1"]["lccp_params"]
    valid = [remove_support_planes(c.xyz).valid for c in clouds]
    rgb = [np.zeros(c.xyz.shape, np.uint8) if c.rgb is None else c.rgb for c in clouds]
    with tempfile.TemporaryDirectory() as tmp:
        harness = LccpHarness(HARNESS, Path(tmp))
        return harness.run([c.xyz for c in clouds], rgb, valid, params, repeats=repeats)[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=9, help="timed runs per frame")
    parser.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    parser.add_argument("--no-pcl", action="store_true", help="skip PCL supervoxels + LCCP")
    args = parser.parse_args()

    from rgbd_rbf.io import read_pcd

    clouds = [read_pcd(args.data / name) for name in FRAMES]
    ours = [_frame_ms(c.xyz, args.repeats) for c in clouds]
    lccp = None if args.no_pcl else _lccp_ms(clouds, args.repeats)
    print(f"CPU ms per frame (load average {os.getloadavg()[0]:.1f})\n")
    print("| frame | supports | regions | convexity | depth gap | PCL LCCP |")
    print("|---|---|---|---|---|---|")
    for k, name in enumerate(FRAMES):
        s, r, g = ours[k]
        pcl = "—" if lccp is None else f"{lccp[k]:.2f}"
        print(f"| {Path(name).stem} | {s:.2f} | {r:.2f} | {s + r:.2f} | {g:.2f} | {pcl} |")
    sup = statistics.median(s for s, _, _ in ours)
    reg = statistics.median(r for _, r, _ in ours)
    both = statistics.median(s + r for s, r, _ in ours)
    gap = statistics.median(g for _, _, g in ours)
    pcl = "—" if lccp is None else f"{statistics.median(lccp):.2f}"
    print(f"| **median** | {sup:.2f} | {reg:.2f} | {both:.2f} | {gap:.2f} | {pcl} |")
    print(f"\nconvexity / depth gap: {both / gap:.2f}×")
    if lccp is not None:
        with_sup = statistics.median(s + m for (s, _, _), m in zip(ours, lccp, strict=True))
        print(f"with support removal (ours vs our supports + LCCP): {both / with_sup:.2f}×")
        print(f"without (our regions vs LCCP): {reg / statistics.median(lccp):.2f}×")


if __name__ == "__main__":
    main()
