"""Segmentation in clutter (issue 14): depth gap vs convexity vs PCL supervoxels + LCCP.

Run from the repository root: ``python benchmarks/bench_clutter.py`` (``--no-tune`` to skip
the tuning and use the committed defaults; ``--no-pcl`` to skip PCL).

Data: all 73 mOSD frames in ``../shared/data/osd-mosd-pcl`` (45 learn, 28 test). Ground
truth per pixel: label ``l ≥ 20`` is object ``l // 10``, everything else is no object (the
table's pixels count against a region that swallows them). Per ground-truth object: the best
IoU over all regions; objects matched at IoU ≥ 0.5 and ≥ 0.8; *merges* = objects sharing a
substantial region with another object, *splits* = objects cut into two or more substantial
regions (``rgbd_rbf.evaluation.segmentation``, part = 10 % of the object).

Methods, all fed the same frames:
- ``depth-gap``: `rgbd_rbf.segmentation.segment_frame` defaults (dominant plane out, 1 cm gap,
  PCL-identical components).
- ``convexity``: `remove_support_planes` then `segment_convex` (the new default).
- ``pcl-lccp``: PCL 1.13 supervoxels + LCCP through ``benchmarks/pcl_lccp/lccp_harness.cpp``
  (built here with g++; skipped with a message when PCL's headers are missing), fed the
  points left by the same `remove_support_planes`; its labels get the same 200-pixel
  minimum region size as ours.

SELECTION RULE (written and committed before any run of this benchmark):
- Tuning frames: the learn frames with an even index (learn0, learn2, …, learn44: 23 frames
  from all four learn categories). Report frames: the other 50 (learn1, learn3, …, learn43
  and all 28 test frames). The tables below are of the report frames only; their figures were
  not looked at while choosing anything.
- Each grid below is run on the tuning frames. The chosen point matches the most objects at
  IoU ≥ 0.8; ties go to the higher mean best IoU, then to the earlier point of the grid.
- Convexity is tuned in two stages: first ``min_area`` of the further supports (grid in
  ascending order, convexity options at their defaults), then the convexity grid with that
  ``min_area``. PCL LCCP is tuned on its grid, on the supports found with the chosen
  ``min_area``.
- The package defaults are set to the chosen points, citing this run.
- History, for honesty: the grids were revised once (normal steps of 2–3 pixels gave noisy
  creases; ``crease_gap`` was added) after development runs on the *tuning* frames only,
  before this benchmark was first run. During development one report frame (test40) was
  looked at, twice, as a smoke test of the code.
- First run (2026-12-15): ``min_area`` 0.04; convexity ``normal_step`` 4, ``crease_reach`` 8,
  ``crease_angle`` 30, ``crease_gap`` 0.05 (47 of 56 tuning objects at IoU ≥ 0.8). After it,
  the further-support search was changed to read a 5 cm height window and normals 6 pixels
  apart (the YCB tablet, not a benchmark frame, was missed); on the tuning frames the
  supports' masks stay identical for every ``min_area`` ≥ 0.04 and stage 1 still picks 0.04
  (0.02: 35 objects, 0.04: 46), so the choice stands.

ROUND-2 RULE (written and committed before any benchmark run of the round-2 code):
- What changed: `segment_convex` gains ``min_bridges`` (`segmentation._occlusion`): two
  regions that continue one surface behind a region in front of them (rows/columns crossing
  A, then an occluder C lying ≥ 1 cm in front of the line A→B, then B, the patches either
  side facing the same way within 10°, the step between them within 10° of their plane) are
  joined when at least ``min_bridges`` rows plus columns say so (0 = off, the old labels).
  The 10° and 1 cm are fixed, not tuned. It was developed on the tuning frames of rotation 1
  only (learn18, learn28, learn30, learn32: the far object cut in two by the one in front).
  During development ``min_bridges`` 0, 1, 3, 10, 30 were run on those 23 frames only
  (47, 51, 51, 51, 47 of 56 objects at IoU ≥ 0.8), before this rule was written.
- Also changed: a further support (not the dominant plane) no longer takes the pieces of
  its band that an object's rim encloses (joined to the rest only through necks under 5 px,
  ≥ 90 % of the points around them above the plane: a bowl's flat inner bottom); its band as
  found still decides ``min_area``. Made for the YCB frame (not a benchmark frame). Checked
  before this rule without quality figures: on all 73 mOSD frames the supports' masks are
  identical to round 1's for ``min_area`` 0.02, 0.04 and 0.06.
- Stage 3 (new), after stages 1 and 2 with their choices: ``min_bridges`` on the grid
  (0, 40, 20, 10, 5, 2) — in that order, so ties go to "off", then to the most demanding
  count. Same criterion: most objects at IoU ≥ 0.8, then mean best IoU, then grid order.
- Stage 1, stage 2 and the LCCP grid are unchanged.
- Two rotations: rotation 1 tunes on the 23 even learn frames and reports on the other 50
  (as round 1); rotation 2 swaps the sides: it tunes on those 50 and reports on the 23. Each
  rotation tunes every method (convexity stages 1–3 and PCL LCCP) on its own tuning side
  only. The table gives each rotation's report side, their mean and the worst of the two,
  per category, for the depth gap, convexity and PCL LCCP.
- The package defaults are set to rotation 1's choice. Rotation 1's report side (the 50)
  was seen once in round 1 (its figures are in that run's README table); rotation 2's
  report side (the 23) is rotation 1's tuning side, on which round 2 was developed — so
  rotation 2's figures are of frames that were in view while building the change, and
  only its parameters are chosen blind to them.
- Round-2 run (2026-12-15), rotation 1: stage 1–3 chose ``min_area`` 0.04, the round-1
  convexity point and ``min_bridges`` 5 (51 of 56 tuning objects at IoU ≥ 0.8; 47 without);
  LCCP's point unchanged. Rotation 2 chose ``min_area`` 0.06, ``normal_step`` 4,
  ``crease_reach`` 7, ``crease_angle`` 30, ``crease_gap`` 0.03, ``min_bridges`` 10 (110 of
  its 50 frames' objects). Departure from the rule: rotation 2's LCCP grid (24 points on 50
  frames) would not have ended before the session's deadline on the loaded machine; the run
  was stopped during it, and rotation 2's report tables were computed with this module's
  functions from the printed choice, LCCP at rotation 1's point. Completed afterwards (same
  day, quiet machine, 124 s): this module's `_tune_lccp` on rotation 2's 50 tuning frames
  with the supports of its ``min_area`` 0.06 chose (0.0075, 0.03, 0.0, 1.0, 4.0, 10.0, 0.1,
  0, 0, 1) (118 tuning objects at IoU ≥ 0.8); on rotation 2's report side it gives the same
  figures per category as rotation 1's point did (boxes 20/20, stacked 9/10, occluded 5/8,
  cylinders 13/18, all 47/56), so the rotation-2 table stands as the rule's.

Downstream (recognition on the regions): an `RBFSetClassifier` (default preset) is trained on
the signatures of the ground-truth objects of the tuning frames whose class the dataset gives
(box in the boxes and stacked-boxes scenes, cylinder in the cylindric ones; occluded scenes
name no class). `recognize` then runs on every report frame in each mode; a ground-truth object
of known class counts as *recognized* when its best-IoU region reaches IoU ≥ 0.5 and that
region's label set holds the true class, *singleton* when the set is exactly the true class.
The same model applied to the ground-truth masks is the ceiling. (The project's recognition
benchmark itself takes mOSD objects from their ground-truth label masks and UW Scenes objects
as the largest depth-gap region in the dataset's box, so segmentation does not enter it.)

Speed, one core (pinned to CPU 0, one thread), CPU time so that a loaded machine's waiting
does not count: per report frame, the min of three runs of our support removal and of our
segmentation (``time.thread_time``, in-process, compile cached and warmed up), and of PCL's
supervoxels + LCCP (the harness's process CPU time around the segmentation from the points in
memory, file I/O outside; same run). LCCP is fed the points our support removal leaves, so two
like-for-like ratios are printed: both *with* support removal (ours: supports + regions; PCL:
our supports + supervoxels + LCCP) and both *without* (our regions vs supervoxels + LCCP);
each is the ratio of the medians over frames. ``benchmarks/bench_convexity.py`` measures the
same per stage.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MOSD = "osd-mosd-pcl"
HARNESS = Path(__file__).resolve().parent / "pcl_lccp" / "lccp_harness.cpp"
PCL_INCLUDE = Path("/usr/include/pcl-1.13")
MIN_SIZE = 200  # pixels, the minimum region size of every method

#: stage 1: smallest support after the dominant one, square metres (ascending: ties → smallest)
SUPPORT_GRID = [{"min_area": a} for a in (0.02, 0.04, 0.06, 0.08, 0.12)]
#: stage 2: the convexity options
CONVEX_GRID = [
    {"normal_step": s, "crease_reach": s + e, "crease_angle": a, "crease_gap": g}
    for s, e, a, g in itertools.product(
        (4, 6, 8), (3, 4, 6), (10.0, 15.0, 20.0, 30.0), (0.03, 0.05)
    )
]
#: stage 3: bridges needed to join two regions across an occluder (0 = off first: ties → off,
#: then the most demanding count)
BRIDGE_GRID = [{"min_bridges": b} for b in (0, 40, 20, 10, 5, 2)]
#: PCL LCCP: (voxel, seed, colour, spatial, normal importance, concavity tolerance (deg),
#: smoothness, min segment (supervoxels), k-factor, sanity) — colour/spatial/normal and
#: smoothness as PCL's example_lccp_segmentation, the sanity criterion on
#: the LCCP grid point the rule chose on the tuning frames (``--no-tune`` uses it)
LCCP_CHOSEN = (0.0075, 0.02, 0.0, 1.0, 4.0, 20.0, 0.1, 0, 0, 1)  # first run, 2026-12-15
LCCP_GRID = [
    (v, s, 0.0, 1.0, 4.0, c, 0.1, 0, k, 1)
    for v, s, c, k in itertools.product((0.005, 0.0075), (0.02, 0.03), (10.0, 15.0, 20.0), (0, 1))
]


def _one_core(cpu: int = 0) -> None:
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})


@dataclass
class MosdFrame:
    """One mOSD frame: points, colours, ground-truth objects, category, tuning or report."""

    name: str
    category: str
    tuning: bool
    xyz: object
    rgb: object
    truth: object


def _frames(root: Path) -> list[MosdFrame]:
    import numpy as np

    from rgbd_rbf.io import read_pcd

    rows = []
    for index in sorted(root.glob("frames_index*.csv")):
        with index.open() as fh:
            rows.extend(csv.DictReader(fh))
    frames = []
    for row in sorted(rows, key=lambda r: (r["split"], _number(r["file"]))):
        cloud = read_pcd(root / row["file"])
        label = np.asarray(cloud.fields["label"]).astype(np.int64).reshape(cloud.xyz.shape[:2])
        stem = Path(row["file"]).stem
        number = _number(row["file"])
        tuning = row["split"] == "learn" and number % 2 == 0
        truth = np.where(label >= 20, label // 10, 0)
        frames.append(MosdFrame(stem, row["osd_category"], tuning, cloud.xyz, cloud.rgb, truth))
    return frames


def _number(file: str) -> int:
    """The frame's index: ``learn/learn12.pcd`` → 12."""
    return int(Path(file).stem.removeprefix("learn").removeprefix("test"))


def _quality(labels, frame):
    from rgbd_rbf.evaluation.segmentation import segmentation_quality

    return segmentation_quality(labels, frame.truth)


def _score(qualities) -> tuple[int, float]:
    from rgbd_rbf.evaluation.segmentation import summarize_quality

    s = summarize_quality(qualities)
    return s["matched_80"], s["mean_best_iou"]


def _convexity(frame, supports, options):
    from rgbd_rbf.segmentation import segment_convex

    return segment_convex(frame.xyz, valid=supports.valid, min_size=MIN_SIZE, **options)


def _supports(frame, min_area):
    from rgbd_rbf.segmentation import remove_support_planes

    return remove_support_planes(frame.xyz, min_area=min_area)


def _choose(grid, run) -> tuple[dict, list]:
    """The grid point of the selection rule: most matched at 0.8, then mean IoU, then first."""
    scored = []
    for k, point in enumerate(grid):
        matched, mean = _score(run(point))
        scored.append((-matched, -mean, k))
    best = min(scored)[2]
    return grid[best], sorted(scored)


def _tune_convexity(tuning):
    """Stages 1–3 of the rule on these tuning frames: ``(min_area, options, stage-2 table)``."""
    support_point, _ = _choose(
        SUPPORT_GRID,
        lambda p: [_quality(_convexity(f, _supports(f, p["min_area"]), {}), f) for f in tuning],
    )
    supports = [_supports(f, support_point["min_area"]) for f in tuning]
    convex_point, table = _choose(
        CONVEX_GRID,
        lambda p: [_quality(_convexity(f, s, p), f) for f, s in zip(tuning, supports, strict=True)],
    )
    bridge_point, _ = _choose(
        BRIDGE_GRID,
        lambda p: [
            _quality(_convexity(f, s, {**convex_point, **p}), f)
            for f, s in zip(tuning, supports, strict=True)
        ],
    )
    return support_point["min_area"], {**convex_point, **bridge_point}, table


class Lccp:
    """The PCL harness: built once into a temporary folder, fed frames through files."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.exe = workdir / "lccp_harness"
        cmd = [
            shutil.which("g++") or "g++",
            "-O2",
            "-std=c++17",
            f"-I{PCL_INCLUDE}",
            "-I/usr/include/eigen3",
            str(HARNESS),
            "-o",
            str(self.exe),
            *(f"-lpcl_{m}" for m in ("segmentation", "octree", "search", "kdtree", "features")),
            "-lpcl_common",
        ]
        subprocess.run(cmd, check=True, capture_output=True)

    def run(self, frames, supports, params, repeats: int = 1) -> tuple[list, list[float]]:
        """Labels (H, W) int32 per frame (same 200-pixel minimum) and CPU ms per frame.

        The ms are the harness's process CPU time of supervoxels + LCCP, the min over
        ``repeats`` runs of each frame.
        """
        import numpy as np

        pairs, keep = [], []
        for k, (frame, sup) in enumerate(zip(frames, supports, strict=True)):
            ok = sup.valid & np.isfinite(frame.xyz).all(axis=2)
            idx = np.flatnonzero(ok)
            rgb = frame.rgb.reshape(-1, 3)[idx].astype(np.uint32)
            rgba = (rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2] | np.uint32(255 << 24)
            rec = np.zeros(idx.size, dtype=[("p", "<f4", 3), ("c", "<u4")])
            rec["p"], rec["c"] = frame.xyz.reshape(-1, 3)[idx], rgba
            src = self.workdir / f"in{k}.bin"
            with src.open("wb") as fh:
                fh.write(np.int32(idx.size).tobytes())
                fh.write(rec.tobytes())
            pairs.append(f"{src} {self.workdir / f'out{k}.bin'}")
            keep.append(idx)
        args = [str(self.exe), *map(str, params), str(repeats)]
        out = subprocess.run(
            args, input="\n".join(pairs), capture_output=True, text=True, check=True
        ).stdout
        ms = [float(line.split()[3]) for line in out.splitlines()]  # "IN wall n cpu"
        labels = []
        for k, (frame, idx) in enumerate(zip(frames, keep, strict=True)):
            lab = np.zeros(frame.truth.size, dtype=np.int32)
            lab[idx] = np.fromfile(self.workdir / f"out{k}.bin", dtype=np.int32)
            labels.append(_min_size(lab.reshape(frame.truth.shape)))
        return labels, ms


def _tune_lccp(lccp, tuning, supports):
    """The LCCP grid point of the selection rule on the tuning frames."""
    tune_sup = [supports[f.name] for f in tuning]
    scored = []
    for k, params in enumerate(LCCP_GRID):
        labels, _ = lccp.run(tuning, tune_sup, params)
        pairs = zip(labels, tuning, strict=True)
        matched, mean = _score([_quality(lab, f) for lab, f in pairs])
        scored.append((-matched, -mean, k))
    for neg_m, neg_iou, k in sorted(scored)[:3]:
        print(f"  LCCP {LCCP_GRID[k]}: {-neg_m} matched at 0.8, mean IoU {-neg_iou:.3f}")
    return LCCP_GRID[min(scored)[2]]


def _min_size(labels):
    """Drop regions under MIN_SIZE pixels and renumber 1..R (as our methods' outputs)."""
    import numpy as np

    ids, inverse, counts = np.unique(labels, return_inverse=True, return_counts=True)
    number = np.zeros(ids.size, dtype=np.int32)
    keep = (ids != 0) & (counts >= MIN_SIZE)
    number[keep] = np.arange(1, keep.sum() + 1, dtype=np.int32)
    return number[inverse.ravel()].reshape(labels.shape)


def _ours_ms(frame, sup_kw, options) -> tuple[float, float]:
    """CPU ms of our support removal and of our segmentation, each the min of three runs."""
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex

    sup_times, seg_times = [], []
    for _ in range(3):
        t0 = time.thread_time()
        sup = remove_support_planes(frame.xyz, **sup_kw)
        t1 = time.thread_time()
        segment_convex(frame.xyz, valid=sup.valid, min_size=MIN_SIZE, **options)
        sup_times.append(t1 - t0)
        seg_times.append(time.thread_time() - t1)
    return min(sup_times) * 1e3, min(seg_times) * 1e3


def _depth_gap_ms(frame) -> float:
    from rgbd_rbf.segmentation import segment_frame

    times = []
    for _ in range(3):
        t0 = time.thread_time()
        segment_frame(frame.xyz)
        times.append(time.thread_time() - t0)
    return min(times) * 1e3


CATEGORIES = ("boxes", "stacked_boxes", "occluded_objects", "cylindric_objects")


def _table(results: dict[str, list], frames) -> str:
    from rgbd_rbf.evaluation.segmentation import summarize_quality

    lines = [
        "| category | frames | objects | method | IoU≥0.5 | IoU≥0.8 | mean best IoU "
        "| merged objects | split objects |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    groups = [(c, [f.category == c for f in frames]) for c in CATEGORIES]
    groups.append(("all", [True] * len(frames)))
    for cat, sel in groups:
        for method, qs in results.items():
            s = summarize_quality([q for q, keep in zip(qs, sel, strict=True) if keep])
            if not s["frames"]:
                continue
            lines.append(
                f"| {cat} | {s['frames']} | {s['objects']} | {method} "
                f"| {s['matched_50']} ({s['rate_50']:.0%}) | {s['matched_80']} "
                f"({s['rate_80']:.0%}) | {s['mean_best_iou']:.3f} "
                f"| {s['under_segmented_objects']} | {s['over_segmented']} |"
            )
    return "\n".join(lines)


def _rotation(name, tuning, report, args, lccp) -> tuple[dict, dict, dict]:
    """Tune on ``tuning``, report on ``report``: ``(results, supports kwargs, options)``."""
    from rgbd_rbf.segmentation import remove_support_planes, segment_frame

    print(f"\n== {name}: tune on {len(tuning)} frames, report on {len(report)} ==")
    if args.no_tune:
        min_area, options = None, {}
    else:
        t0 = time.perf_counter()
        min_area, options, table = _tune_convexity(tuning)
        print(
            f"convexity chosen on the tuning frames ({time.perf_counter() - t0:.0f} s): "
            f"min_area={min_area} {options}"
        )
        for neg_m, neg_iou, k in table[:5]:
            print(f"  {CONVEX_GRID[k]}: {-neg_m} matched at 0.8, mean IoU {-neg_iou:.3f}")
    sup_kw = {} if min_area is None else {"min_area": min_area}
    supports = {f.name: remove_support_planes(f.xyz, **sup_kw) for f in tuning + report}
    results = {
        "depth-gap": [_quality(segment_frame(f.xyz).labels, f) for f in report],
        "convexity": [_quality(_convexity(f, supports[f.name], options), f) for f in report],
    }
    if lccp is not None:
        best = LCCP_CHOSEN if args.no_tune and LCCP_CHOSEN else _tune_lccp(lccp, tuning, supports)
        print(f"PCL LCCP parameters: {best}")
        labels, _ = lccp.run(report, [supports[f.name] for f in report], best)
        results["pcl-lccp"] = [_quality(lab, f) for lab, f in zip(labels, report, strict=True)]
    print(f"\n{name} report frames (not used for any choice of this rotation):\n")
    print(_table(results, report))
    return results, sup_kw, options


def _rotations_table(rotations: list[tuple[dict, list]]) -> str:
    """IoU ≥ 0.8 per category and method: each rotation's report side, mean, worst."""
    from rgbd_rbf.evaluation.segmentation import summarize_quality

    lines = [
        "| category | method | rotation 1 | rotation 2 | mean | worst |",
        "|---|---|---|---|---|---|",
    ]
    for cat in (*CATEGORIES, "all"):
        for method in rotations[0][0]:
            rates = []
            for results, report in rotations:
                qs = [
                    q
                    for q, f in zip(results[method], report, strict=True)
                    if cat == "all" or f.category == cat
                ]
                s = summarize_quality(qs)
                rates.append((s["rate_80"], s["matched_80"], s["objects"]))
            cells = " | ".join(f"{r:.0%} ({m}/{n})" for r, m, n in rates)
            mean = statistics.mean(r for r, _, _ in rates)
            worst = min(r for r, _, _ in rates)
            lines.append(f"| {cat} | {method} | {cells} | {mean:.0%} | {worst:.0%} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("--no-tune", action="store_true", help="use the committed defaults")
    parser.add_argument("--no-pcl", action="store_true", help="skip PCL supervoxels + LCCP")
    parser.add_argument(
        "--rotation", choices=("1", "2", "both"), default="both", help="which rotation(s)"
    )
    parser.add_argument("--cpu", type=int, default=0, help="the one core to run on")
    args = parser.parse_args()
    _one_core(args.cpu)
    frames = _frames(args.data / MOSD)
    even = [f for f in frames if f.tuning]
    rest = [f for f in frames if not f.tuning]
    print(f"{len(frames)} mOSD frames: {len(even)} even learn, {len(rest)} others")
    have_pcl = PCL_INCLUDE.is_dir() and shutil.which("g++")
    if args.no_pcl or not have_pcl:
        print(
            "PCL LCCP skipped: "
            + (
                "--no-pcl"
                if args.no_pcl
                else "no PCL headers (apt-get install -y libpcl-dev) or no g++"
            )
        )
    sides = {"1": (even, rest), "2": (rest, even)}
    wanted = ("1", "2") if args.rotation == "both" else (args.rotation,)
    with tempfile.TemporaryDirectory() as tmp:
        lccp = None if args.no_pcl or not have_pcl else Lccp(Path(tmp))
        done = {}
        for key in wanted:
            tuning, report = sides[key]
            done[key] = (_rotation(f"rotation {key}", tuning, report, args, lccp), report)
        if len(done) == 2:
            print("\nIoU ≥ 0.8 on each rotation's report side:\n")
            print(_rotations_table([(done[k][0][0], done[k][1]) for k in ("1", "2")]))
        first = wanted[0]
        (_, sup_kw, options), report = done[first]
        tuning = sides[first][0]
        _timed(report, sup_kw, options, lccp, lccp and _lccp_point(args, lccp, tuning, sup_kw))
    _recognition(tuning, report, {**sup_kw, **options})
    _ycb(args.data, sup_kw, options)


def _lccp_point(args, lccp, tuning, sup_kw):
    """The LCCP parameters of the speed run (the committed ones, or tuned again here)."""
    from rgbd_rbf.segmentation import remove_support_planes

    if args.no_tune and LCCP_CHOSEN:
        return LCCP_CHOSEN
    supports = {f.name: remove_support_planes(f.xyz, **sup_kw) for f in tuning}
    return _tune_lccp(lccp, tuning, supports)


def _timed(report, sup_kw, options, lccp, lccp_params) -> None:
    """`_speed` on the first rotation's report side, LCCP timed in the same run."""
    from rgbd_rbf.segmentation import remove_support_planes

    lccp_ms = None
    if lccp is not None:
        sup = [remove_support_planes(f.xyz, **sup_kw) for f in report]
        lccp_ms = lccp.run(report, sup, lccp_params, repeats=3)[1]  # min of 3, as ours
    _speed(report, sup_kw, options, lccp_ms)


def _speed(report, sup_kw, options, lccp_ms) -> None:
    """Print the CPU time per frame of each method and the like-for-like ratios to LCCP."""
    ours = [_ours_ms(f, sup_kw, options) for f in report]
    sup = statistics.median(s for s, _ in ours)
    seg = statistics.median(r for _, r in ours)
    both = statistics.median(s + r for s, r in ours)
    gap = statistics.median(_depth_gap_ms(f) for f in report)
    print(
        "\nCPU time per frame, one core, median over report frames (min of 3 runs each; "
        f"load average {os.getloadavg()[0]:.1f}):"
    )
    print(f"  depth-gap (plane + components)         {gap:7.2f} ms")
    print(f"  support removal (ours)                 {sup:7.2f} ms")
    print(f"  convexity regions (segment_convex)     {seg:7.2f} ms")
    print(f"  convexity (supports + regions)         {both:7.2f} ms")
    if lccp_ms is None:
        return
    lm = statistics.median(lccp_ms)
    with_sup = statistics.median(s + m for (s, _), m in zip(ours, lccp_ms, strict=True))
    print(f"  PCL supervoxels + LCCP                 {lm:7.2f} ms")
    print(f"  our supports + PCL supervoxels + LCCP  {with_sup:7.2f} ms")
    print(f"  with support removal:    convexity / LCCP  {both / with_sup:5.2f}×")
    print(f"  without support removal: convexity / LCCP  {seg / lm:5.2f}×")


CLASS_OF = {"boxes": "box", "stacked_boxes": "box", "cylindric_objects": "cylinder"}


def _gt_signatures(frame):
    import numpy as np

    from rgbd_rbf.features import compute_signature

    flat_xyz, flat_rgb = frame.xyz.reshape(-1, 3), frame.rgb.reshape(-1, 3)
    ids = [k for k in np.unique(frame.truth) if k > 0]
    sigs = []
    for k in ids:
        idx = np.flatnonzero((frame.truth.ravel() == k) & np.isfinite(flat_xyz).all(axis=1))
        sigs.append(compute_signature(flat_xyz[idx], flat_rgb[idx]))
    return ids, sigs


def _recognition(tuning, report, convex_options) -> None:
    """Recognition on the segmented regions of the report frames (see the docstring)."""
    import numpy as np

    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.io import PointCloud
    from rgbd_rbf.recognition.pipeline import label_sets, recognize

    X, y = [], []
    for f in (f for f in tuning if f.category in CLASS_OF):
        sigs = _gt_signatures(f)[1]
        X.extend(sigs)
        y.extend([CLASS_OF[f.category]] * len(sigs))
    model = RBFSetClassifier().fit(np.array(X), y)
    classes = [str(c) for c in model.classes_]
    counts = {m: [0, 0, 0] for m in ("ground-truth masks", "depth-gap", "convexity")}
    for f in (f for f in report if f.category in CLASS_OF):
        truth_class = CLASS_OF[f.category]
        sigs = _gt_signatures(f)[1]
        sets = label_sets(model, np.array(sigs))[1]
        c = counts["ground-truth masks"]
        for row in sets:
            held = [classes[j] for j in np.flatnonzero(row)]
            c[0] += 1
            c[1] += truth_class in held
            c[2] += held == [truth_class]
        cloud = PointCloud(xyz=f.xyz, rgb=f.rgb)
        for mode, opts in (("depth-gap", {}), ("convexity", convex_options)):
            objects = recognize(cloud, model, mode=mode, **opts)
            labels = np.zeros(f.truth.size, dtype=np.int32)
            for o in objects:
                labels[o.indices] = o.region
            q = _quality(labels.reshape(f.truth.shape), f)
            by_region = {o.region: list(o.label_set) for o in objects}
            c = counts[mode]
            for iou, region in zip(q.best_iou, q.best_region, strict=True):
                held = by_region.get(int(region), []) if iou >= 0.5 else []
                c[0] += 1
                c[1] += truth_class in held
                c[2] += held == [truth_class]
    print("\nrecognition on the report frames' objects of known class (box / cylinder):")
    print("| regions from | objects | true class in the set | singleton, correct |")
    print("|---|---|---|---|")
    for mode, (n, held, single) in counts.items():
        print(f"| {mode} | {n} | {held} ({held / n:.0%}) | {single} ({single / n:.0%}) |")


def _ycb(data: Path, sup_kw, options) -> None:
    """The YCB frame of the issue: which supports come out, and how many regions remain."""
    from rgbd_rbf.io import CameraIntrinsics, read_rgbd
    from rgbd_rbf.recognition.pipeline import frame_arrays
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex, segment_frame

    folder = data / "posecnn-demo-ycb-objects"
    if not folder.is_dir():
        print(f"YCB frame skipped: {folder} not found")
        return
    cam = CameraIntrinsics(
        fx=1066.778, fy=1067.487, cx=312.9869, cy=241.3109, width=640, height=480
    )
    frame = read_rgbd(
        folder / "000003-depth.png",
        folder / "000003-color.png",
        intrinsics=cam,
        depth_encoding="ycb",
    )
    xyz = frame_arrays(frame)[0]
    sup = remove_support_planes(xyz, **sup_kw)
    labels = segment_convex(xyz, valid=sup.valid, min_size=MIN_SIZE, **options)
    print(
        f"\nYCB 000003: depth-gap {int(segment_frame(xyz).labels.max())} regions; "
        f"convexity {int(labels.max())} regions, supports removed:"
    )
    for plane in sup.planes:
        print(f"  {plane.to_dict()}")


if __name__ == "__main__":
    sys.exit(main())
