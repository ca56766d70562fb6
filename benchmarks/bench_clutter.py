"""Segmentation in clutter: depth gap vs convexity (the default) vs PCL supervoxels + LCCP.

Run from the repository root: ``python benchmarks/bench_clutter.py`` (``--no-tune`` skips the
tuning and uses the committed defaults; ``--no-pcl`` skips PCL; ``--containers`` runs only
the container rule below, on the rotations the file records; ``--parts`` the part rule
below, which writes ``benchmarks/bench_parts.json``, ``--parts-json`` elsewhere). Writes its
figures to ``benchmarks/bench_clutter.json`` (``--json`` elsewhere), rendered into the docs by
``benchmarks/make_results.py``.

Data: the 84 mOSD frames in ``../shared/data/osd-mosd-pcl``: 45 learn frames (boxes, stacked
boxes, occluded objects, cylinders), 28 test frames (boxes, cylinders) and the 11 even test
frames 44–64 (6 mixed, 5 complex). test56 and test58 ship as unorganized clouds; they are put
back on the 640 × 480 grid with the OpenNI intrinsics the organized frames have (fx = fy =
525, cx = 319.5, cy = 239.5): every point lands on its own pixel. Ground truth per pixel:
label ``l ≥ 20`` is object ``l // 10``, everything else no object (the table's pixels count
against a region that swallows them). Per ground-truth object: the best IoU over all regions;
objects matched at IoU ≥ 0.5 and ≥ 0.8; *merged* = objects sharing a substantial region with
another object, *split* = objects cut into two or more substantial regions
(``rgbd_rbf.evaluation.segmentation``, part = 10 % of the object). Each object the default
misses at IoU 0.8 is counted as one failure kind: ``merge`` (its best region holds ≥ 10 % of
another object), ``split`` (two or more substantial parts), ``merge+split``, or ``other``
(one region, but too small or too large by pixels of no object).

Methods, all fed the same frames:
- ``depth-gap``: `rgbd_rbf.segmentation.segment_frame` defaults (dominant plane out, 1 cm gap,
  PCL-identical components).
- ``convexity``: `remove_support_planes` then `segment_convex` (the default).
- ``pcl-lccp``: PCL 1.13 supervoxels + LCCP (`rgbd_rbf.evaluation.pcl_lccp` building
  ``benchmarks/pcl_lccp/lccp_harness.cpp``; skipped with a message when PCL's headers are
  missing), fed the points left by the same `remove_support_planes`; its labels get the same
  200-pixel minimum region size as ours.

SELECTION RULE (this version written and committed on 2026-12-20 before any run of it):
- Two halves. H1: the even learn frames (learn0, learn2, …, learn44: 23 frames of the four
  learn kinds) and the mixed/complex frames test44, test48, test52 (mixed), test56, test60,
  test64 (complex). H2: the other 22 learn frames, the 28 test frames 0–15 and 31–42, and
  test46, test50, test54 (mixed), test58, test62 (complex). Rotation 1 tunes on H1 and
  reports on H2; rotation 2 tunes on H2 and reports on H1. Each rotation tunes every method
  (all convexity stages and PCL LCCP) on its own tuning half only.
- Criterion of every stage: the grid point matching the most tuning objects at IoU ≥ 0.8;
  ties go to the higher mean best IoU, then to the earlier point of the grid.
- Convexity stages, in order, each with the earlier stages' choices and the later stages at
  the package defaults: (1) ``min_area`` of the further supports (`SUPPORT_GRID`, ascending);
  (2) the enclosed-piece rule ``enclosed``/``neck`` (`ENCLOSURE_GRID`, the default first,
  ``enclosed`` 1.01 = off); (3) the crease options (`CONVEX_GRID`); (4) the region stages
  ``crease_width`` × ``merge_share`` (`REGION_GRID`, both off first); (5) the occlusion
  bridges: ``min_bridges`` × ``bridge_angle`` × ``bridge_gap`` (`BRIDGE_GRID`: 0 = off
  first, then the most demanding count; the default angle and gap first). PCL LCCP: its
  grid (`LCCP_GRID`) on the supports of the rotation's chosen ``min_area`` and enclosure.
- The package defaults are set to rotation 1's choice, citing this run. The table gives, per
  scene kind, each rotation's report side for the depth gap, convexity (tuned on that
  rotation) and PCL LCCP (tuned on that rotation), their mean and the worst of the two.
- The two rotations run side by side, one process per core (each step is deterministic: the
  figures are those of one run after the other). A first launch of this rule's run, one
  rotation after the other, was stopped during rotation 1's stage 3 because it would not
  have ended in time (its per-frame quality computed over every pixel, ~50× slower than
  the same figures from the pixels that count); it had printed only rotation 1's stage 1
  and 2 choices (``min_area`` 0.04; the enclosed-piece rule at its default), no report
  figure.
- Honesty about what was seen before: all 11 mixed/complex frames were segmented with the
  defaults of 2026-12-15 and their overlays looked at (the study of the failures this
  benchmark counts) before this rule was written; H1's mixed/complex frames were also run
  through development prototypes (colour creases, step creases: not kept; wider creases and
  the convex merge: kept as the options of stage 4, with 103 and 104 of H1's 119 objects at
  IoU ≥ 0.8 against 99 with the defaults). H2's frames were not used in development since
  2026-12-15 beyond that study, but its boxes/cylinders test frames and odd learn frames were
  report frames of the earlier rule below, whose figures were published.

CONTAINER RULE, fourth version (``--containers``; written and committed on 2026-12-21 before
any run of it): the bend test (``container_bend``: seen from above the support, the rim's
region bows towards the camera and the inside away from it) on the third version's choice.
- Per rotation a grid of three points (`_bend_grid`): the join off; the third version's
  choice of that rotation (its record in ``benchmarks/bench_clutter.json``) with
  ``container_bend`` = `BEND` (0.5); the same choice without the bend test. The same two
  rotations, recorded stages 1–5, LCCP parameters, admissibility test (on every scene kind
  of the tuning half, boxes included, at least as many objects at IoU ≥ 0.8 as the join
  off) and report side as the third version.
- Criterion: among the admissible points, the most tuning objects at IoU ≥ 0.8; ties go to
  the earlier point of the grid (off first, then the point with the bend test): no
  mean-IoU tie-break, so a test that costs no tuning object is kept (it guards against a
  failure seen on the other half; on rotation 1's tuning half it lowers the mean best IoU
  by 0.0005).
- Outcome: if both rotations choose the join on, the package default becomes rotation 1's
  choice (docs, recorded figures, ``benchmarks/bench_containers.py`` and the demo overlay
  follow); otherwise the default stays off and the choices are recorded. Written to
  ``benchmarks/bench_clutter.json`` under ``containers`` (with the failure kinds of each
  grid point on the tuning half and of each method on the report side); the third
  version's record moves to ``containers_third``.
- `BEND` is fixed, not tuned: set from the pairs the third version's choices joined with
  the other rotation's stages on each half (H1 under rotation 2's, H2 under rotation 1's:
  each is the other rotation's report side, already seen in that version's report). There
  the join lost two single boxes on each half, each time one pair: a box close behind a
  wider box (learn14, bend −0.51; test9, +0.06), where the 39 pairs that joined two pieces
  of one object (cylinders, mixed and complex scenes) bend 1.04–6.2; 0.5 lies between.
  Then, on each rotation's own tuning half at bends 0.25, 0.5 and 1.0: rotation 1, 108,
  108, 107 objects at IoU ≥ 0.8 against 108 without the test and 102 off, no kind below
  off; rotation 2, 177 at every bend as without it (162 off). On the desk mug's frames the
  bend changes nothing (one region in 18 and 22 of 37 at the two choices, with and without
  it). Both report sides were in view of this design (the third version's report, and the
  pairs above).

CONTAINER RULE, third version (``--containers`` until the fourth; written and committed on
2026-12-21 before any run of it): the second version below, with two more tests of the join
in the grid (`CONTAINER_GRID`, off first): ``container_above`` (0.5, 0.7: the share of the
step links with the inside above its rim on the image) × ``container_min_step`` (0, 0.4,
0.5: the least median step as a multiple of the rim's width), beside its depth × width ×
share × rim.
- Everything else as in the second version (the same rotations, recorded stages 1–5 and
  LCCP parameters, the admissibility test and the criterion, the report side), except
  that the package default is not changed by this run: each rotation's choice is recorded
  and reported, and the join stays off by default (a default that turns it on waits for
  the recognizer's figures with it, ``benchmarks/bench_scenes.py``). Written to
  ``benchmarks/bench_clutter.json`` under ``containers``; the second version's record moves
  to ``containers_second``.
- What was seen before: the second version's figures (below), and, to design the two tests,
  the pairs the join (0.12, 1.25, 0.9, 0.01) made on the boxes and stacked-boxes frames of
  both halves (a box close behind a wider one: steps 0.14–0.41 of the front box's width,
  against 0.45–0.97 for the desk mug's insides; two boxes meeting half behind each other,
  mostly across rows), and, at that point, 12 settings of the two tests on both halves per
  scene kind (half 1: 102 objects off, 98 with the join, 100–103 with the tests, none
  below off on any kind at ``container_min_step`` 0.45 and 0.5; half 2: 162 off, 162 with
  the join, 162–172 with the tests) and on the desk mug's frames. Each half is the other
  rotation's report side, so both report sides were in view of this design.

CONTAINER RULE, second version (``--containers``; written and committed on 2026-12-20 before
any run of it): a sixth convexity stage, the container join (``container_depth`` ×
``container_width`` × ``container_share`` × ``container_rim``, `CONTAINER_GRID`, off first),
added after the rule above had run; `segment_convex` gets the dominant support plane
(``support``), as `rgbd_rbf.segment` passes it.
- The same two rotations. Stages 1–5 and LCCP's parameters of each rotation are those the
  rule's run of 2026-12-20 chose, read from ``benchmarks/bench_clutter.json``: the join runs
  after every earlier stage and the rule ran those stages with it at its package default
  (off), so they would choose the same again. A check prints each rotation's tuning score
  with the join off beside the recorded stage-5 score (they must be equal: the code since
  that run gives the same labels).
- On each rotation's tuning half, a grid point is *admissible* when on every scene kind of
  that half it matches at IoU ≥ 0.8 at least as many objects as the join off (no object
  lost; the tie is zero objects); among the admissible points (off always is) the criterion
  of every stage: most tuning objects at IoU ≥ 0.8, then the higher mean best IoU, then the
  earlier point.
- The package default becomes rotation 1's choice (off stays the default when it chooses
  off); the report side of each rotation gives, per scene kind, the depth gap, convexity
  without the join (the previous default of that rotation), convexity with the rotation's
  choice, and PCL LCCP with the recorded parameters, rerun. Written to
  ``benchmarks/bench_clutter.json`` under ``containers``; nothing else in that file changes.
- What was seen before: the first version of this rule (the join without the rim test,
  `CONTAINER_GRID` without ``container_rim``; a version before it, never run) ran on
  2026-12-20 and chose off on both rotations: every grid point lost boxes and stacked boxes
  on the tuning side (rotation 1: boxes 20 → 15–18, stacked 10 → 5–8; rotation 2: boxes 54
  → 44–52, stacked 10 → 5–6). The rim test (the far rim level with the near rim) was then
  designed on the desk mug's frames of ``benchmarks/bench_containers.py`` (there the mug's
  handle, seen behind a can, tops out 3.6 cm below the can's rim, the insides within
  0.5 cm of their mug's) without looking at any mOSD frame;
  but those per-kind counts of both halves were seen, and each half is the other
  rotation's report side.

PART RULE (``--parts``; written and committed in ``benchmarks/bench_parts.py`` before any run of
it, then moved here, where the functions it calls live, since a benchmark imports no other:
only where they come from changed; writes ``benchmarks/bench_parts.json``). The join
(`rgbd_rbf.segmentation.segment_convex`'s ``part_share``, ``part_lift``, ``part_rise``; its
tests are the docstring of
`rgbd_rbf.segmentation._parts`): a small region that touches one region only in 3-D, floats
above the support and lies within that region's height joins it. Its constants ``REACH``,
``MIN_CONTACTS`` and ``TOP_SLACK`` are fixed, not tuned.
- Data and rotations. The mOSD halves above (H1, H2: every scene kind, mixed and complex
  on both) and the desk_1 frames of UW RGB-D Scenes whose
  annotation holds the coffee mug (``benchmarks/bench_containers.py``): D1 the 14 numbered
  up to 33 (``bench_scenes``' first desk block), D2 the 23 numbered 35 and up. Rotation 1
  tunes on H1 + D1 and reports on H2 + D2; rotation 2 tunes on H2 + D2 and reports on H1 +
  D1. Each rotation segments with its own recorded choices of ``bench_clutter.json``: stages
  1–5 (``rotations``) and the fourth container rule (``containers``); rotation 1's are the
  package defaults.
- Grid (`PART_GRID`): off (``part_share`` 0) first, then ``part_share`` 0.2, 0.35, 0.5 ×
  ``part_lift`` 0.02, 0.03 m × ``part_rise`` 0.005, 0.01 m, in that order (the share
  outermost).
- A grid point is *admissible* when, on every scene kind of the mOSD tuning half, it matches
  at IoU ≥ 0.8 at least as many objects as off (off always is).
- Criterion among the admissible points: the most mOSD tuning objects at IoU ≥ 0.8; then the
  most tuning desk frames with the mug in one region
  (`rgbd_rbf.evaluation.containers.pieces_in_box`: regions with half their pixels in the
  mug's box and 5 % of the box's valid pixels); then the higher mean best IoU on the mOSD
  tuning half; then the earlier point.
- Outcome: if both rotations choose a point with ``part_share`` > 0, the package default
  becomes rotation 1's choice, and the docs, ``bench_containers``, ``bench_scenes``,
  ``bench_speed`` and the demo follow; otherwise the default stays off and the choices are
  recorded.
- Report, on each rotation's report side, once: objects at IoU ≥ 0.8 per scene kind for the
  depth gap, convexity off, convexity with the choice and PCL LCCP (the rotation's recorded
  parameters), the failure kinds; the desk mug in one region, off and with the choice. The
  five YCB frames of ``bench_containers`` (hand-drawn boxes), off and with each rotation's
  choice: report only, no rotation tunes on them.
- What was seen before the rule was written: a prototype of the join (share 0.35, lift
  0.02, rise 0.005; contacts counted a little differently) on H1 per scene kind (108 → 109
  objects at IoU ≥ 0.8, one cylinder frame better, no kind worse), on all 37 desk mug frames
  (one region in 18 → 26) and on the YCB frames (no piece count moved), with three desk
  overlays; then the package's join at that point on the same frames, with the same counts.
  H2 was not used. So rotation 1's mOSD report side (H2) is unseen; its desk report side
  (D2) and rotation 2's whole report side (H1 + D1) were in view of the design.

The part rule's run (2026-12-22, 103 s, as ``benchmarks/bench_parts.py`` at ``dc0993f``):
both rotations chose ``part_share`` 0.2, ``part_lift`` 0.02, ``part_rise`` 0.005 (every
point tied on the mOSD tuning objects; the desk frames and the grid's order decided), so the
package default became rotation 1's choice. Run again here after the move: every figure the
same.

Earlier rule (2026-12-15, kept for the record): tuning on the 23 even learn frames, report on
the 50 others; ``min_area`` 0.04, ``normal_step`` 4, ``crease_reach`` 8, ``crease_angle``
30, ``crease_gap`` 0.05 (47 of 56 tuning objects at IoU ≥ 0.8), then ``min_bridges`` 5 (51
of 56) from the grid (0, 40, 20, 10, 5, 2); the bridges' 10° and 1 cm and the enclosed-piece
rule were fixed by hand. The second rotation (tuning on the 50) chose ``min_area`` 0.06,
``crease_reach`` 7, ``crease_gap`` 0.03, ``min_bridges`` 10; its LCCP grid ran afterwards on
a quiet machine and gave the same report figures as the first rotation's point.

Downstream (recognition on the regions): an `RBFSetClassifier` (default preset) is trained on
the signatures of the ground-truth objects of rotation 1's tuning frames whose class the
dataset gives (box in the boxes and stacked-boxes scenes, cylinder in the cylindric ones).
`recognize` then runs on every report frame of known class in each mode; a ground-truth
object counts as *recognized* when its best-IoU region reaches IoU ≥ 0.5 and that region's
label set holds the true class, *singleton* when the set is exactly the true class. The
same model applied to the ground-truth masks is the ceiling.

Speed, one core (pinned to CPU 0, one thread), CPU time so that a loaded machine's waiting
does not count: per report frame of rotation 1, the min of three runs of our support
removal and of our segmentation (``time.thread_time``, in-process, compile cached and warmed
up), and of PCL's supervoxels + LCCP (the harness's process CPU time around the segmentation
from the points in memory, file I/O outside; same run). LCCP is fed the points our support
removal leaves, so two like-for-like ratios are given: both *with* support removal (ours:
supports + regions; PCL: our supports + supervoxels + LCCP) and both *without* (our regions
vs supervoxels + LCCP); each is the ratio of the medians over frames.
``benchmarks/bench_convexity.py`` measures the same per stage.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import json
import os
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MOSD = "osd-mosd-pcl"
HARNESS = Path(__file__).resolve().parent / "pcl_lccp" / "lccp_harness.cpp"
JSON_OUT = Path(__file__).resolve().parent / "bench_clutter.json"
PARTS_JSON_OUT = Path(__file__).resolve().parent / "bench_parts.json"
#: the part rule's grid: off first, then share × lift × rise (the share outermost)
PART_GRID = [{"part_share": 0.0}] + [
    {"part_share": share, "part_lift": lift, "part_rise": rise}
    for share in (0.2, 0.35, 0.5)
    for lift in (0.02, 0.03)
    for rise in (0.005, 0.01)
]
#: desk_1 frame numbers of the first desk block of ``bench_scenes`` (D1); D2 the rest
D1_LAST = 33
MIN_SIZE = 200  # pixels, the minimum region size of every method
#: the unorganized frames and their kind (not in the dataset's index files)
UNORGANIZED = {"test/test56.pcd": "complex", "test/test58.pcd": "complex"}
#: mixed/complex frames on H1 (the others of 44–64 are on H2)
H1_CLUTTER = {44, 48, 52, 56, 60, 64}
KINDS = ("boxes", "stacked_boxes", "occluded_objects", "cylindric_objects", "mixed", "complex")

#: stage 1: smallest support after the dominant one, square metres (ascending: ties → smallest)
SUPPORT_GRID = [{"min_area": a} for a in (0.02, 0.04, 0.06, 0.08, 0.12)]
#: stage 2: the enclosed-piece rule (the default first; 1.01 gives nothing back)
ENCLOSURE_GRID = [
    {"enclosed": e, "neck": n}
    for e, n in ((0.9, 2), (1.01, 2), (0.8, 2), (0.95, 2), (0.9, 1), (0.9, 3))
]
#: stage 3: the crease options
CONVEX_GRID = [
    {"normal_step": s, "crease_reach": s + e, "crease_angle": a, "crease_gap": g}
    for s, e, a, g in itertools.product(
        (4, 6, 8), (3, 4, 6), (10.0, 15.0, 20.0, 30.0), (0.03, 0.05)
    )
]
#: stage 4: the region stages (both off first)
REGION_GRID = [
    {"crease_width": w, "merge_share": m}
    for m, w in itertools.product((0.0, 0.5, 0.65, 0.8), (0, 1, 2))
]
#: stage 5: bridges needed to join two regions across an occluder (0 = off first: ties → off,
#: then the most demanding count), their angle (degrees) and the occluder's distance (metres)
BRIDGE_GRID = [{"min_bridges": 0}] + [
    {"min_bridges": b, "bridge_angle": a, "bridge_gap": g}
    for b, a, g in itertools.product((40, 20, 10, 5, 2), (10.0, 5.0, 15.0), (0.01, 0.005, 0.02))
]
#: stage 6 (``--containers``): the container join, off first
CONTAINER_GRID = [{"container_depth": 0.0}] + [
    {"container_depth": d, "container_width": w, "container_share": s, "container_rim": r,
     "container_above": a, "container_min_step": m}
    for d, w, s, r, a, m in itertools.product(
        (0.08, 0.12, 0.2), (1.0, 1.25, 1.5), (0.9, 0.7), (0.01, 0.02), (0.5, 0.7), (0.0, 0.4, 0.5)
    )
]  # fmt: skip
#: the fourth container rule's bend (fixed, see the docstring)
BEND = 0.5
SUPPORT_KEYS = ("min_area", "enclosed", "neck")
#: PCL LCCP: (voxel, seed, colour, spatial, normal importance, concavity tolerance (deg),
#: smoothness, min segment (supervoxels), k-factor, sanity) — colour/spatial/normal and
#: smoothness as PCL's example_lccp_segmentation
LCCP_CHOSEN = (0.0075, 0.02, 0.0, 1.0, 4.0, 20.0, 0.1, 0, 0, 1)  # rule of 2026-12-15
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
    """One mOSD frame: points, colours, ground-truth objects, scene kind, half (1 or 2)."""

    name: str
    category: str
    half: int
    xyz: object
    rgb: object
    truth: object


def _frames(root: Path) -> list[MosdFrame]:
    rows = []
    for index in sorted(root.glob("frames_index*.csv")):
        with index.open() as fh:
            rows.extend(csv.DictReader(fh))
    rows.extend({"file": f, "split": "test", "osd_category": k} for f, k in UNORGANIZED.items())
    frames = []
    for row in sorted(rows, key=lambda r: (r["split"], _number(r["file"]))):
        xyz, rgb, label = _read(root / row["file"])
        number = _number(row["file"])
        if row["split"] == "learn":
            half = 1 if number % 2 == 0 else 2
        else:
            half = 1 if number in H1_CLUTTER else 2
        truth = np.where(label >= 20, label // 10, 0)
        frames.append(MosdFrame(Path(row["file"]).stem, row["osd_category"], half, xyz, rgb, truth))
    return frames


def _read(path: Path):
    """``(xyz (480, 640, 3), rgb, label (480, 640) int64)``; unorganized clouds re-gridded."""
    from rgbd_rbf.io import read_pcd

    cloud = read_pcd(path)
    label = np.asarray(cloud.fields["label"]).astype(np.int64)
    if cloud.xyz.ndim == 3 and cloud.xyz.shape[0] > 1:
        return cloud.xyz, cloud.rgb, label.reshape(cloud.xyz.shape[:2])
    pts = np.asarray(cloud.xyz, np.float32).reshape(-1, 3)
    ok = np.isfinite(pts).all(axis=1)
    pts, col, lab = pts[ok], np.asarray(cloud.rgb).reshape(-1, 3)[ok], label.reshape(-1)[ok]
    u = np.rint(525.0 * pts[:, 0] / pts[:, 2] + 319.5).astype(np.int64)
    v = np.rint(525.0 * pts[:, 1] / pts[:, 2] + 239.5).astype(np.int64)
    flat = v * 640 + u
    if np.unique(flat).size != flat.size or u.min() < 0 or u.max() > 639 or v.max() > 479:
        raise SystemExit(f"{path}: the points do not fall on distinct pixels of the grid")
    xyz = np.full((480 * 640, 3), np.nan, np.float32)
    rgb = np.zeros((480 * 640, 3), np.uint8)
    grid_label = np.zeros(480 * 640, np.int64)
    xyz[flat], rgb[flat], grid_label[flat] = pts, col, lab
    return xyz.reshape(480, 640, 3), rgb.reshape(480, 640, 3), grid_label.reshape(480, 640)


def _number(file: str) -> int:
    """The frame's index: ``learn/learn12.pcd`` → 12."""
    return int(Path(file).stem.removeprefix("learn").removeprefix("test"))


def _quality(labels, frame):
    """The frame's segmentation quality, from the pixels in a region or an object only.

    Pixels in neither count nowhere in `segmentation_quality` (they are its table's corner),
    so leaving them out gives the same figures, ~50× faster.
    """
    from rgbd_rbf.evaluation.segmentation import segmentation_quality

    some = (labels > 0) | (frame.truth > 0)
    return segmentation_quality(labels[some][None], frame.truth[some][None])


def _score(qualities) -> tuple[int, float]:
    from rgbd_rbf.evaluation.segmentation import summarize_quality

    s = summarize_quality(qualities)
    return s["matched_80"], s["mean_best_iou"]


def _split(options: dict) -> tuple[dict, dict]:
    """``(support options, segment_convex options)`` of one merged option dict."""
    sup = {k: v for k, v in options.items() if k in SUPPORT_KEYS}
    return sup, {k: v for k, v in options.items() if k not in SUPPORT_KEYS}


def _convexity(frame, supports, options):
    from rgbd_rbf.segmentation import segment_convex

    support = next((p for p in supports.planes if p.dominant), None)
    return segment_convex(
        frame.xyz, valid=supports.valid, support=support, min_size=MIN_SIZE, **options
    )


def _supports(frame, options):
    from rgbd_rbf.segmentation import remove_support_planes

    return remove_support_planes(frame.xyz, **options)


def _choose(grid, run) -> tuple[dict, list]:
    """The grid point of the selection rule: most matched at 0.8, then mean IoU, then first."""
    scored = []
    for k, point in enumerate(grid):
        matched, mean = _score(run(point))
        scored.append((-matched, -mean, k))
    best = min(scored)[2]
    return grid[best], sorted(scored)


def _tune_convexity(tuning) -> tuple[dict, list]:
    """Stages 1–5 of the rule on these tuning frames: ``(chosen options, the stage tables)``."""
    chosen: dict = {}
    tables = []
    for grid in (SUPPORT_GRID, ENCLOSURE_GRID):
        before = dict(chosen)
        point, table = _choose(
            grid,
            lambda p, before=before: [
                _quality(_convexity(f, _supports(f, {**before, **p}), {}), f) for f in tuning
            ],
        )
        chosen.update(point)
        tables.append(_top(grid, table))
        print(f"  stage {len(tables)}: {point}", flush=True)
    supports = [_supports(f, chosen) for f in tuning]
    for grid in (CONVEX_GRID, REGION_GRID, BRIDGE_GRID):
        conv = _split(chosen)[1]
        point, table = _choose(
            grid,
            lambda p, conv=conv: [
                _quality(_convexity(f, s, {**conv, **p}), f)
                for f, s in zip(tuning, supports, strict=True)
            ],
        )
        chosen.update(point)
        tables.append(_top(grid, table))
        print(f"  stage {len(tables)}: {point}", flush=True)
    return chosen, tables


def _top(grid, table, n: int = 5) -> list[dict]:
    """The best ``n`` points of a stage: options, objects matched at 0.8, mean IoU."""
    return [
        {"point": grid[k], "matched_80": -neg_m, "mean_best_iou": round(-neg_iou, 4)}
        for neg_m, neg_iou, k in table[:n]
    ]


def _lccp_run(lccp, frames, supports, params, repeats=1):
    labels, ms = lccp.run(
        [f.xyz for f in frames], [f.rgb for f in frames], [s.valid for s in supports],
        params, repeats=repeats,
    )  # fmt: skip
    return [_min_size(lab) for lab in labels], ms


def _tune_lccp(lccp, tuning, supports):
    """The LCCP grid point of the selection rule on the tuning frames."""
    tune_sup = [supports[f.name] for f in tuning]
    scored = []
    for k, params in enumerate(LCCP_GRID):
        labels, _ = _lccp_run(lccp, tuning, tune_sup, params)
        pairs = zip(labels, tuning, strict=True)
        matched, mean = _score([_quality(lab, f) for lab, f in pairs])
        scored.append((-matched, -mean, k))
    for neg_m, neg_iou, k in sorted(scored)[:3]:
        print(f"  LCCP {LCCP_GRID[k]}: {-neg_m} matched at 0.8, mean IoU {-neg_iou:.3f}")
    return LCCP_GRID[min(scored)[2]]


def _min_size(labels):
    """Drop regions under MIN_SIZE pixels and renumber 1..R (as our methods' outputs)."""
    ids, inverse, counts = np.unique(labels, return_inverse=True, return_counts=True)
    number = np.zeros(ids.size, dtype=np.int32)
    keep = (ids != 0) & (counts >= MIN_SIZE)
    number[keep] = np.arange(1, keep.sum() + 1, dtype=np.int32)
    return number[inverse.ravel()].reshape(labels.shape)


def _share(region, obj) -> float:
    """Share of the object's pixels inside the region."""
    return np.count_nonzero(region & obj) / max(np.count_nonzero(obj), 1)


def _failure_kinds(labels, frame, quality) -> list[str]:
    """The failure kind of each object missed at IoU 0.8 (see the docstring)."""
    kinds = []
    for k, oid in enumerate(quality.object_ids):
        if quality.best_iou[k] >= 0.8:
            continue
        region = labels == quality.best_region[k]
        others = [
            o
            for o in np.unique(frame.truth[region])
            if o not in (0, oid) and _share(region, frame.truth == o) >= 0.1
        ]
        merged, split = bool(others) and quality.best_region[k] > 0, quality.n_parts[k] >= 2
        kinds.append("merge+split" if merged and split else
                     "merge" if merged else "split" if split else "other")  # fmt: skip
    return kinds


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


def _summary(qs) -> dict:
    from rgbd_rbf.evaluation.segmentation import summarize_quality

    s = summarize_quality(qs)
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in s.items()}


def _table(results: dict[str, list], frames) -> str:
    lines = [
        "| scene kind | frames | objects | method | IoU≥0.5 | IoU≥0.8 | mean best IoU "
        "| merged objects | split objects |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for kind in (*KINDS, "all"):
        for method, runs in results.items():
            s = _summary([q for (q, _), f in zip(runs, frames, strict=True)
                          if kind in ("all", f.category)])  # fmt: skip
            if not s["frames"]:
                continue
            lines.append(
                f"| {kind} | {s['frames']} | {s['objects']} | {method} "
                f"| {s['matched_50']} ({s['rate_50']:.0%}) | {s['matched_80']} "
                f"({s['rate_80']:.0%}) | {s['mean_best_iou']:.3f} "
                f"| {s['under_segmented_objects']} | {s['over_segmented']} |"
            )
    return "\n".join(lines)


def _rotation(name, tuning, report, args, lccp) -> dict:
    """Tune on ``tuning``, report on ``report``: the rotation's JSON record."""
    from rgbd_rbf.segmentation import segment_frame

    print(f"\n== {name}: tune on {len(tuning)} frames, report on {len(report)} ==", flush=True)
    record: dict = {"tuning_frames": [f.name for f in tuning],
                    "report_frames": [f.name for f in report]}  # fmt: skip
    if args.no_tune:
        options: dict = {}
    else:
        t0 = time.perf_counter()
        options, tables = _tune_convexity(tuning)
        print(f"convexity chosen ({time.perf_counter() - t0:.0f} s): {options}", flush=True)
        record["stages"] = tables
    record["convexity_options"] = options
    sup_kw, conv_kw = _split(options)
    supports = {f.name: _supports(f, sup_kw) for f in tuning + report}
    results = {}
    labels = [segment_frame(f.xyz).labels for f in report]
    results["depth-gap"] = [(_quality(lab, f), lab) for lab, f in zip(labels, report, strict=True)]
    labels = [_convexity(f, supports[f.name], conv_kw) for f in report]
    results["convexity"] = [(_quality(lab, f), lab) for lab, f in zip(labels, report, strict=True)]
    if lccp is not None:
        best = LCCP_CHOSEN if args.no_tune else _tune_lccp(lccp, tuning, supports)
        print(f"PCL LCCP parameters: {best}", flush=True)
        record["lccp_params"] = list(best)
        labels = _lccp_run(lccp, report, [supports[f.name] for f in report], best)[0]
        results["pcl-lccp"] = [
            (_quality(lab, f), lab) for lab, f in zip(labels, report, strict=True)
        ]
    print(f"\n{name} report frames (not used for any choice of this rotation):\n")
    print(_table(results, report), flush=True)
    record["kinds"] = _kind_records(results, report)
    return record


def _kind_records(results, report) -> dict:
    """Per scene kind and method: the summary, and the default's failure kinds."""
    out = {}
    for kind in (*KINDS, "all"):
        picked = [k for k, f in enumerate(report) if kind in ("all", f.category)]
        if not picked:
            continue
        entry = {m: _summary([runs[k][0] for k in picked]) for m, runs in results.items()}
        failures: dict[str, int] = {}
        for k in picked:
            q, lab = results["convexity"][k]
            for kind_name in _failure_kinds(lab, report[k], q):
                failures[kind_name] = failures.get(kind_name, 0) + 1
        entry["convexity_failures"] = dict(sorted(failures.items()))
        out[kind] = entry
    return out


def _rotations_table(rotations: dict) -> str:
    """IoU ≥ 0.8 per scene kind and method: each rotation's report side, mean, worst."""
    lines = [
        "| scene kind | method | rotation 1 | rotation 2 | mean | worst |",
        "|---|---|---|---|---|---|",
    ]
    for kind in (*KINDS, "all"):
        for method in ("depth-gap", "convexity", "pcl-lccp"):
            cells = [rotations[r]["kinds"].get(kind, {}).get(method) for r in ("1", "2")]
            if None in cells:
                continue
            rates = [c["rate_80"] for c in cells]
            text = " | ".join(
                f"{c['rate_80']:.0%} ({c['matched_80']}/{c['objects']})" for c in cells
            )
            lines.append(
                f"| {kind} | {method} | {text} | {statistics.mean(rates):.0%} | {min(rates):.0%} |"
            )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA)
    parser.add_argument("--no-tune", action="store_true", help="use the committed defaults")
    parser.add_argument("--no-pcl", action="store_true", help="skip PCL supervoxels + LCCP")
    parser.add_argument("--json", type=Path, default=JSON_OUT, help="where the figures go")
    parser.add_argument("--cpu", type=int, default=0, help="the one core to run on")
    parser.add_argument("--containers", action="store_true", help="the container rule only")
    parser.add_argument("--parts", action="store_true", help="the part rule only")
    parser.add_argument("--parts-json", type=Path, default=PARTS_JSON_OUT,
                        help="where the part rule's figures go")  # fmt: skip
    args = parser.parse_args()
    _one_core(args.cpu)
    if args.containers:
        return _containers_rule(args)
    if args.parts:
        return _parts_rule(args)
    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available

    frames = _frames(args.data / MOSD)
    halves = {h: [f for f in frames if f.half == h] for h in (1, 2)}
    print(f"{len(frames)} mOSD frames: {len(halves[1])} on H1, {len(halves[2])} on H2")
    use_pcl = not args.no_pcl and pcl_lccp_available()
    if not use_pcl:
        print("PCL LCCP skipped: " + ("--no-pcl" if args.no_pcl else
              "no PCL headers (apt-get install -y libpcl-dev) or no g++"))  # fmt: skip
    out: dict = {"load_average_start": round(os.getloadavg()[0], 1), "tuned": not args.no_tune}
    rotations = _both_rotations(halves, args, use_pcl)
    with tempfile.TemporaryDirectory() as tmp:
        lccp = LccpHarness(HARNESS, Path(tmp)) if use_pcl else None
        print("\nIoU ≥ 0.8 on each rotation's report side:\n")
        print(_rotations_table(rotations))
        out["rotations"] = rotations
        first = rotations["1"]
        sup_kw, conv_kw = _split(first["convexity_options"])
        out["speed"] = _timed(halves[2], sup_kw, conv_kw, lccp, first.get("lccp_params"))
    out["recognition"] = _recognition(halves[1], halves[2], first["convexity_options"])
    out["ycb"] = _ycb(args.data, sup_kw, conv_kw)
    args.json.write_text(json.dumps(out, indent=1, default=_plain) + "\n")
    print(f"\nfigures written to {args.json}")


def _kind_counts(qualities, frames) -> dict[str, int]:
    """Objects matched at IoU ≥ 0.8 per scene kind."""
    return {kind: _score([q for q, f in zip(qualities, frames, strict=True)
                          if f.category == kind])[0]
            for kind in sorted({f.category for f in frames})}  # fmt: skip


def _containers_rule(args) -> None:
    """The container rule of the docstring: stage 6 per rotation, then its report side."""
    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available
    from rgbd_rbf.segmentation import segment_frame

    out = json.loads(args.json.read_text())
    if out.get("containers", {}).get("version") == 3:
        out["containers_third"] = out.pop("containers")
    frames = _frames(args.data / MOSD)
    halves = {h: [f for f in frames if f.half == h] for h in (1, 2)}
    record: dict = {
        "version": 4, "bend": BEND, "load_average_start": round(os.getloadavg()[0], 1),
        "rotations": {},
    }  # fmt: skip
    use_pcl = not args.no_pcl and pcl_lccp_available()
    with tempfile.TemporaryDirectory() as tmp:
        lccp = LccpHarness(HARNESS, Path(tmp)) if use_pcl else None
        for key, (tune, report) in {"1": (1, 2), "2": (2, 1)}.items():
            t0 = time.perf_counter()
            recorded = out["rotations"][key]
            grid = _bend_grid(out["containers_third"]["rotations"][key]["choice"])
            entry = _container_stage(halves[tune], recorded, grid)
            sup_kw, conv_kw = _split(recorded["convexity_options"])
            chosen = {**conv_kw, **entry["choice"]}
            supports = {f.name: _supports(f, sup_kw) for f in halves[report]}
            results: dict[str, list] = {"depth-gap": [], "convexity-before": [], "convexity": []}
            failures: dict[str, dict[str, int]] = {}
            for f in halves[report]:
                results["depth-gap"].append(_quality(segment_frame(f.xyz).labels, f))
                for method, options in (("convexity-before", {**conv_kw, **grid[0]}),
                                        ("convexity", chosen)):  # fmt: skip
                    labels = _convexity(f, supports[f.name], options)
                    results[method].append(_quality(labels, f))
                    _count_failures(failures.setdefault(method, {}), labels, f, results[method][-1])
            if lccp is not None:
                sups = [supports[f.name] for f in halves[report]]
                labels = _lccp_run(lccp, halves[report], sups, tuple(recorded["lccp_params"]))[0]
                results["pcl-lccp"] = [
                    _quality(lab, f) for lab, f in zip(labels, halves[report], strict=True)
                ]
            entry["report"] = {
                kind: {m: _summary([q for q, f in zip(qs, halves[report], strict=True)
                                    if kind in ("all", f.category)])
                       for m, qs in results.items()}
                for kind in (*KINDS, "all")
                if any(kind in ("all", f.category) for f in halves[report])
            }  # fmt: skip
            entry["report_failures"] = failures
            entry["seconds"] = round(time.perf_counter() - t0, 1)
            record["rotations"][key] = entry
            _print_container_report(key, entry)
    out["containers"] = record
    args.json.write_text(json.dumps(out, indent=1, default=_plain) + "\n")
    both = all(record["rotations"][k]["choice"]["container_depth"] > 0 for k in ("1", "2"))
    outcome = "becomes rotation 1's choice" if both else "stays off"
    print(f"\nthe join on both rotations: {both}; the package default {outcome}")
    print(f"figures written to {args.json}")


def _bend_grid(choice: dict) -> list[dict]:
    """The fourth container rule's grid of a rotation: off, its choice with the bend, without."""
    return [{"container_depth": 0.0}, {**choice, "container_bend": BEND}, dict(choice)]


def _count_failures(counts: dict[str, int], labels, frame, quality) -> None:
    for kind in _failure_kinds(labels, frame, quality):
        counts[kind] = counts.get(kind, 0) + 1


def _grid_point(tuning, supports, options) -> tuple[list, dict[str, int], int, float]:
    """One grid point on the tuning frames: qualities, failure kinds, matched at 0.8, mean IoU."""
    failures: dict[str, int] = {}
    qs = []
    for f, s in zip(tuning, supports, strict=True):
        labels = _convexity(f, s, options)
        qs.append(_quality(labels, f))
        _count_failures(failures, labels, f, qs[-1])
    matched, mean = _score(qs)
    return qs, failures, matched, mean


def _container_stage(tuning, recorded, grid) -> dict:
    """The container stage on one rotation's tuning half: the table, the admissible points,
    the choice (the fourth version's criterion: most objects, then the earlier point)."""
    sup_kw, conv_kw = _split(recorded["convexity_options"])
    supports = [_supports(f, sup_kw) for f in tuning]
    rows = []
    for k, point in enumerate(grid):
        qs, failures, matched, mean = _grid_point(tuning, supports, {**conv_kw, **point})
        rows.append({"point": point, "matched_80": matched, "mean_best_iou": round(mean, 4),
                     "per_kind": _kind_counts(qs, tuning),
                     "failures": dict(sorted(failures.items())), "order": k})  # fmt: skip
    off = rows[0]["per_kind"]
    for row in rows:
        row["admissible"] = all(row["per_kind"][k] >= off[k] for k in off)
    best = min((r for r in rows if r["admissible"]),
               key=lambda r: (-r["matched_80"], r["order"]))  # fmt: skip
    stage5 = recorded["stages"][4][0]
    print(f"  join off: {rows[0]['matched_80']} matched at 0.8, mean IoU "
          f"{rows[0]['mean_best_iou']}; recorded stage 5: {stage5['matched_80']}, "
          f"{stage5['mean_best_iou']}", flush=True)  # fmt: skip
    for row in rows:
        print(
            f"  {row['point']}: {row['matched_80']} at 0.8, mean IoU {row['mean_best_iou']}, "
            f"per kind {row['per_kind']}, failures {row['failures']}, "
            f"admissible {row['admissible']}",
            flush=True,
        )
    return {"stage": rows, "choice": best["point"],
            "recorded_stage5": {k: stage5[k] for k in ("matched_80", "mean_best_iou")}}  # fmt: skip


def _print_container_report(key: str, entry: dict) -> None:
    print(
        f"\nrotation {key}: chose {entry['choice']} ({entry['seconds']} s); report side, "
        "objects at IoU ≥ 0.8:"
    )
    for kind, methods in entry["report"].items():
        cells = ", ".join(f"{m} {s['matched_80']}/{s['objects']}" for m, s in methods.items())
        print(f"  {kind}: {cells}", flush=True)
    print(f"  failure kinds (all report frames): {entry['report_failures']}", flush=True)


_HALVES: dict = {}


def _both_rotations(halves, args, use_pcl) -> dict:
    """The two rotations, each in its own process on its own core (the same figures as one
    after the other: every step is deterministic)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    _HALVES.update(halves)  # the forked workers read the frames from here
    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(2, mp_context=context) as pool:
        jobs = {key: pool.submit(_rotation_job, key, args, use_pcl) for key in ("1", "2")}
        return {key: job.result() for key, job in jobs.items()}


def _rotation_job(key: str, args, use_pcl: bool) -> dict:
    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness

    if hasattr(os, "sched_setaffinity") and (os.cpu_count() or 1) > 1:
        os.sched_setaffinity(0, {int(key) - 1})
    tuning, report = (_HALVES[1], _HALVES[2]) if key == "1" else (_HALVES[2], _HALVES[1])
    with tempfile.TemporaryDirectory() as tmp:
        lccp = LccpHarness(HARNESS, Path(tmp)) if use_pcl else None
        return _rotation(f"rotation {key}", tuning, report, args, lccp)


def _plain(value):
    """JSON form of numpy scalars in the records."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value)}")


def _timed(report, sup_kw, options, lccp, lccp_params) -> dict:
    """`_speed` on rotation 1's report side, LCCP timed in the same run."""
    lccp_ms = None
    if lccp is not None:
        sup = [_supports(f, sup_kw) for f in report]
        lccp_ms = _lccp_run(lccp, report, sup, lccp_params, repeats=3)[1]  # min of 3, as ours
    return _speed(report, sup_kw, options, lccp_ms)


def _speed(report, sup_kw, options, lccp_ms) -> dict:
    """CPU time per frame of each method and the like-for-like ratios to LCCP."""
    ours = [_ours_ms(f, sup_kw, options) for f in report]
    figures = {
        "frames": len(report),
        "depth_gap_ms": statistics.median(_depth_gap_ms(f) for f in report),
        "supports_ms": statistics.median(s for s, _ in ours),
        "regions_ms": statistics.median(r for _, r in ours),
        "convexity_ms": statistics.median(s + r for s, r in ours),
        "load_average": round(os.getloadavg()[0], 1),
    }
    if lccp_ms is not None:
        figures["lccp_ms"] = statistics.median(lccp_ms)
        figures["supports_plus_lccp_ms"] = statistics.median(
            s + m for (s, _), m in zip(ours, lccp_ms, strict=True)
        )
        figures["ratio_with_supports"] = figures["convexity_ms"] / figures["supports_plus_lccp_ms"]
        figures["ratio_without_supports"] = figures["regions_ms"] / figures["lccp_ms"]
    figures = {k: round(v, 3) if isinstance(v, float) else v for k, v in figures.items()}
    print("\nCPU time per frame, one core, median over rotation 1's report frames:")
    for key, value in figures.items():
        print(f"  {key:28s} {value}")
    return figures


CLASS_OF = {"boxes": "box", "stacked_boxes": "box", "cylindric_objects": "cylinder"}


def _gt_signatures(frame):
    from rgbd_rbf import compute_signature

    flat_xyz, flat_rgb = frame.xyz.reshape(-1, 3), frame.rgb.reshape(-1, 3)
    ids = [k for k in np.unique(frame.truth) if k > 0]
    sigs = []
    for k in ids:
        idx = np.flatnonzero((frame.truth.ravel() == k) & np.isfinite(flat_xyz).all(axis=1))
        sigs.append(compute_signature(flat_xyz[idx], flat_rgb[idx]))
    return ids, sigs


def _recognition(tuning, report, convex_options) -> dict:
    """Recognition on the segmented regions of the report frames (see the docstring)."""
    from rgbd_rbf import RBFSetClassifier, recognize
    from rgbd_rbf.io import PointCloud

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
        c = counts["ground-truth masks"]
        for row in model.predict_set(np.array(_gt_signatures(f)[1])):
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
    return {m: {"objects": n, "true_class_in_set": h, "singleton_correct": s}
            for m, (n, h, s) in counts.items()}  # fmt: skip


def _ycb(data: Path, sup_kw, options) -> dict:
    """YCB frames 000001–000005: regions per frame of each method, supports removed."""
    from rgbd_rbf import CameraIntrinsics, read_rgbd, segment

    folder = data / "posecnn-demo-ycb-objects"
    if not folder.is_dir():
        print(f"YCB frames skipped: {folder} not found")
        return {}
    cam = CameraIntrinsics(
        fx=1066.778, fy=1067.487, cx=312.9869, cy=241.3109, width=640, height=480
    )
    out = {}
    for k in range(1, 6):
        frame = read_rgbd(folder / f"{k:06d}-depth.png", folder / f"{k:06d}-color.png",
                          intrinsics=cam, depth_encoding="ycb")  # fmt: skip
        scene = segment(frame, min_size=MIN_SIZE, **sup_kw, **options)
        gap = segment(frame, mode="depth-gap")
        out[f"{k:06d}"] = {"depth_gap_regions": gap.n_regions,
                           "convexity_regions": scene.n_regions,
                           "supports": [p.to_dict() for p in scene.planes]}  # fmt: skip
        print(f"YCB {k:06d}: depth-gap {gap.n_regions} regions, convexity {scene.n_regions}")
    return out


def _desk_mug_halves(data: Path) -> dict[int, list]:
    """``{1: D1, 2: D2}``: (name, frame, box) of every desk_1 frame annotated with the mug."""
    from rgbd_rbf.evaluation.containers import desk_mug_frames

    halves: dict[int, list] = {1: [], 2: []}
    for name, frame, box in desk_mug_frames(data):
        halves[1 if int(name.rsplit("_", 1)[1]) <= D1_LAST else 2].append((name, frame, box))
    return halves


def _mug_pieces(frames: list, options: dict) -> dict[str, int]:
    from rgbd_rbf import segment
    from rgbd_rbf.evaluation.containers import pieces_in_box

    out = {}
    for stem, frame, box in frames:
        scene = segment(frame, **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        out[stem] = pieces_in_box(scene.labels, box, valid)
    return out


def _rotation_options(recorded: dict, key: str) -> dict:
    """A rotation's stages 1–5 and its container choice, as one dict of options."""
    return {**recorded["rotations"][key]["convexity_options"],
            **recorded["containers"]["rotations"][key]["choice"]}  # fmt: skip


def _part_stage(tuning: list, desk: list, options: dict) -> dict:
    """The part grid on one rotation's tuning side: table, admissible points, the choice."""
    sup_kw, conv_kw = _split(options)
    supports = [_supports(f, sup_kw) for f in tuning]
    rows = []
    for k, point in enumerate(PART_GRID):
        qs, failures, matched, mean = _grid_point(tuning, supports, {**conv_kw, **point})
        pieces = _mug_pieces(desk, {**options, **point})
        rows.append({
            "point": point, "matched_80": matched, "mean_best_iou": round(mean, 4),
            "per_kind": _kind_counts(qs, tuning),
            "failures": dict(sorted(failures.items())),
            "desk_one_region": sum(n == 1 for n in pieces.values()), "desk_frames": len(pieces),
            "order": k,
        })  # fmt: skip
        print(f"  {point}: {matched} at 0.8, mean IoU {mean:.4f}, per kind "
              f"{rows[-1]['per_kind']}, desk mug one region {rows[-1]['desk_one_region']}/"
              f"{len(pieces)}", flush=True)  # fmt: skip
    off = rows[0]["per_kind"]
    for row in rows:
        row["admissible"] = all(row["per_kind"][kind] >= off[kind] for kind in off)
    best = min((r for r in rows if r["admissible"]),
               key=lambda r: (-r["matched_80"], -r["desk_one_region"], -r["mean_best_iou"],
                              r["order"]))  # fmt: skip
    return {"stage": rows, "choice": best["point"]}


def _part_report(report: list, desk: list, options: dict, choice: dict, lccp, lccp_params) -> dict:
    """The part rule's report side, once: per kind, every method; failure kinds; the desk mug."""
    from rgbd_rbf.segmentation import segment_frame

    sup_kw, conv_kw = _split(options)
    supports = {f.name: _supports(f, sup_kw) for f in report}
    methods = {"convexity-off": {**conv_kw, **PART_GRID[0]}, "convexity": {**conv_kw, **choice}}
    results: dict[str, list] = {"depth-gap": [], **{m: [] for m in methods}}
    failures: dict[str, dict[str, int]] = {}
    for f in report:
        results["depth-gap"].append(_quality(segment_frame(f.xyz).labels, f))
        for method, opts in methods.items():
            labels = _convexity(f, supports[f.name], opts)
            results[method].append(_quality(labels, f))
            _count_failures(failures.setdefault(method, {}), labels, f, results[method][-1])
    if lccp is not None:
        sups = [supports[f.name] for f in report]
        labels = _lccp_run(lccp, report, sups, tuple(lccp_params))[0]
        results["pcl-lccp"] = [_quality(lab, f)
                               for lab, f in zip(labels, report, strict=True)]  # fmt: skip
    per_kind = {
        kind: {m: _summary([q for q, f in zip(qs, report, strict=True)
                                    if kind in ("all", f.category)])
               for m, qs in results.items()}
        for kind in (*KINDS, "all")
        if any(kind in ("all", f.category) for f in report)
    }  # fmt: skip
    desk_off = _mug_pieces(desk, {**options, **PART_GRID[0]})
    desk_on = _mug_pieces(desk, {**options, **choice})
    return {
        "per_kind": per_kind, "failures": failures,
        "desk_mug": {"frames": len(desk_on),
                     "one_region_off": sum(n == 1 for n in desk_off.values()),
                     "one_region": sum(n == 1 for n in desk_on.values()),
                     "pieces_off": desk_off, "pieces": desk_on},
    }  # fmt: skip


def _part_ycb(data: Path, options: dict) -> dict:
    """Pieces of the hand-boxed YCB objects and regions per frame (report only)."""
    from rgbd_rbf import segment
    from rgbd_rbf.evaluation.containers import YCB_HAND_BOXES, pieces_in_box, ycb_frame

    out = {}
    for k in range(1, 6):
        name = f"{k:06d}"
        scene = segment(ycb_frame(data, name), **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        pieces = {obj: pieces_in_box(scene.labels, box, valid)
                  for (frame_name, obj), box in YCB_HAND_BOXES.items()
                  if frame_name == name}  # fmt: skip
        out[name] = {"regions": scene.n_regions, "pieces": pieces}
    return out


def _parts_rule(args) -> None:
    """The part rule of the docstring: its grid per rotation, then its report side."""
    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available

    start = time.perf_counter()
    recorded = json.loads(args.json.read_text())  # the earlier stages' choices
    frames = _frames(args.data / MOSD)
    halves = {h: [f for f in frames if f.half == h] for h in (1, 2)}
    desk = _desk_mug_halves(args.data)
    print(f"mOSD H1 {len(halves[1])}, H2 {len(halves[2])} frames; desk mug D1 {len(desk[1])}, "
          f"D2 {len(desk[2])} frames", flush=True)  # fmt: skip
    record: dict = {"grid": PART_GRID, "load_average_start": round(os.getloadavg()[0], 1),
                    "rotations": {}}  # fmt: skip
    use_pcl = not args.no_pcl and pcl_lccp_available()
    with tempfile.TemporaryDirectory() as tmp:
        lccp = LccpHarness(HARNESS, Path(tmp)) if use_pcl else None
        for key, (tune, report) in {"1": (1, 2), "2": (2, 1)}.items():
            t0 = time.perf_counter()
            options = _rotation_options(recorded, key)
            print(f"rotation {key}: tuning on H{tune} + D{tune}", flush=True)
            entry = _part_stage(halves[tune], desk[tune], options)
            lccp_params = recorded["rotations"][key].get("lccp_params")
            entry["report"] = _part_report(halves[report], desk[report], options,
                                           entry["choice"], lccp if lccp_params else None,
                                           lccp_params)  # fmt: skip
            entry["options"] = options
            entry["seconds"] = round(time.perf_counter() - t0, 1)
            record["rotations"][key] = entry
            _print_part_report(key, entry)
    both = all(record["rotations"][k]["choice"]["part_share"] > 0 for k in ("1", "2"))
    record["both_on"] = both
    record["ycb"] = {"off": _part_ycb(args.data, PART_GRID[0]),
                     **{f"rotation {k}": _part_ycb(args.data, {**record["rotations"][k]["options"],
                                                               **record["rotations"][k]["choice"]})
                        for k in ("1", "2")}}  # fmt: skip
    record["seconds"] = round(time.perf_counter() - start, 1)
    out = args.parts_json
    out.write_text(json.dumps(record, indent=1, default=_plain) + "\n")
    outcome = "becomes rotation 1's choice" if both else "stays off"
    print(f"\nthe join on both rotations: {both}; the package default {outcome}")
    print(f"figures written to {out}")


def _print_part_report(key: str, entry: dict) -> None:
    print(f"\nrotation {key}: chose {entry['choice']} ({entry['seconds']} s); report side, "
          "objects at IoU ≥ 0.8:")  # fmt: skip
    for kind, methods in entry["report"]["per_kind"].items():
        cells = ", ".join(f"{m} {s['matched_80']}/{s['objects']}" for m, s in methods.items())
        print(f"  {kind}: {cells}", flush=True)
    mug = entry["report"]["desk_mug"]
    print(f"  desk mug one region: {mug['one_region_off']} off, {mug['one_region']} with the "
          f"choice, of {mug['frames']}", flush=True)  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
