"""Scene honesty: what the recognizer states about every region of real cluttered frames.

Run from the repository root (real captures in ../shared/data; signatures cached)::

    nice .venv/bin/python benchmarks/bench_scenes.py [--data ../shared/data]

It writes ``benchmarks/bench_scenes.json``; ``benchmarks/make_results.py`` renders it.

A robot looking at a desk states a label set for every region of the frame. A set that holds
the object's label is what it is for; a non-empty set on anything else (the desk, papers, a
laptop, the window, a piece of a mug) is a false statement. The figures, per rotation:

- **found**: the share of labelled objects whose region's set holds their label;
- **false sets per frame**: non-empty sets on regions that are no labelled object, or that
  state a wrong label, divided by the frames;
- the false sets by kind (below), the regions per frame.

Models: each rotation's model is trained by ``rgbd-rbf train`` with its defaults (the preset
on the branch being measured) on every labelled object of the data folder (the ``all``
layout: UW turntable crops, UW cap clouds, mOSD box and cylinder objects, UW desk_1 boxes;
the one cereal-box cloud, a class with one view, is never trained) except the tested frames
and their neighbours. Frames are recognized by `rgbd_rbf.recognition.FrameRecognizer` with the
model's signature settings and the default segmentation.

Rotations
---------
UW Scenes desk_1 (49 frames of a hand-held sweep, boxes in ``desk_1.mat``, read with SciPy)
    The frames, in order, are cut into 3 contiguous blocks (17, 16, 16 frames). Rotation
    ``desk:block<b>`` tests block *b* with a model trained without the desk rows of that
    block and of every frame within 5 frame numbers of it (the gap of
    `rgbd_rbf.datasets.shift_rotations`: neighbouring frames are near-duplicates).
mOSD (organized frames with per-pixel ground truth)
    ``mosd:learn>test`` trains on the learn objects and reports on the test frames (boxes,
    cylinders, mixed, complex); ``mosd:test>learn`` the other way (boxes, stacked boxes,
    occluded objects, cylinders). The mixed and complex frames (test 44–64 even, no class per
    object, so never trained) are reported in both directions: their regions are never in
    either model's training.

Scoring
-------
Desk frame (boxes are 0-based, bottom/right exclusive after converting UW's 1-based
inclusive ones):

- a region *belongs* to a box when at least half of its pixels lie inside it (the box
  holding most of them when several do);
- a box's *object region* is the region belonging to it with the most pixels in the box;
  the object is **found** when that region's set holds the box's category;
- a non-empty set is **false** when its region belongs to no box (kind ``background``: the
  desk, papers, laptop, window …), when it is a box's object region and lacks the label
  (kind ``wrong``), or when it is another region of the box and lacks the label (kind
  ``part``: the inside of a mug, a handle cut off).

mOSD frame (`rgbd_rbf.datasets.match_regions`: a region is the ground-truth object it
overlaps at IoU ≥ 0.5, one to one):

- an object of a frame whose scene category names one class (boxes, stacked boxes → box;
  cylindric objects → cylinder) is **found** when its matched region's set holds the class;
- a non-empty set is **false** on a region that matches no object (kind ``fragment`` when
  most of its pixels belong to ground-truth objects: a piece of a split object; kind
  ``support`` otherwise: table pieces) or on a matched region of a classed frame that lacks
  the class (``wrong``). Objects of occluded, mixed and complex scenes have no class: their
  regions are counted as objects (neither found nor false).

Also reported: the share found by *any* region belonging to the box (a looser reading: a
piece of the mug may hold the label), why the others are not found (``no region``,
``marked``, ``empty`` set, ``wrong`` set) and the label sets stated falsely.

The false sets on regions that belong to no labelled object are also described by their
geometry (report only): ``small`` (longest side under 8 cm), ``low`` (top under 6 cm above
the support), ``object-sized`` (the rest).

Figures per rotation, their mean and the worst rotation, twice: with every region classified
(``background="keep"``, the pipeline before background regions were told apart) and with the
background regions marked before the classifier (``"mark"``, the default), each frame
marked by the rule of the filter rotation that did not tune on it (below).

Baseline, same regions, same signatures, same training rows (written before its first run):
split-conformal nearest-neighbour sets (``nearest_keep`` / ``nearest_mark``). Signatures in
the representation of `rgbd_rbf.evaluation.baselines.log_shape_1nn` (log of the size and mass
columns, standardised on the training rows); a class enters a region's set when the region's
distance to that class's nearest training sample is at most one threshold, the split-conformal
quantile at coverage 0.99 (the robust preset's target) of the training rows' distances to the
nearest sample of their own class in the *other* calibration groups
(`rgbd_rbf.datasets.calibration_groups`, as ``train`` calibrates). Empty sets where no class
is near: the baseline abstains too. Nothing is tuned on the scenes.

BACKGROUND-REGION RULE (written and committed before any run of this selection)
-------------------------------------------------------------------------------
What is chosen: the thresholds of `rgbd_rbf.features.BackgroundRule` (tests ``far``,
``large``, ``flat``, ``floating``, ``small``; see `rgbd_rbf.features.background`), from the
grid :data:`GRID` — every combination, each test from off to its most demanding value.

Region roles (the regions of the default segmentation; geometry as the pipeline measures it):

- mOSD: *object* = matches a ground-truth object at IoU ≥ 0.5; *background* = matches none
  (the issue's definition: regions matching no object are background).
- desk: *object* = a box's object region (Scoring above); *unlabelled* = belongs to no box
  (desk, papers, laptop, window, mouse …: nothing the data labels); *part* = another region of
  a box (neither counted as lost nor as dropped).

Two filter rotations, tuning / report sides:

- ``A`` tunes on the mOSD frames at even positions (0, 2, …) of each (split, scene category)
  list sorted by frame number — so boxes, stacked, occluded, cylinders, mixed and complex
  frames are on both sides — and on the desk frames 1–49; it reports on the other mOSD
  frames and desk frames 51–97. ``B`` swaps the sides.
- Criterion on the tuning side: *objects lost* = share of object regions (mOSD objects and
  desk object regions pooled) that the rule marks; the rule must lose ≤ 0.02 of them. Among
  those, the highest score = mean of (share of mOSD background regions marked, share of desk
  unlabelled regions marked); ties go to fewer objects lost, then fewer tests on, then the
  earlier grid point.
- Report side, looked at once: objects lost (mOSD, desk, pooled), mOSD background marked,
  desk unlabelled marked, the marks by reason, the unmarked background by kind (fragment /
  support). Targets (issue): ≥ 0.9 of background marked with ≤ 0.02 of objects lost.
- The package default (`rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`) is set to rotation A's
  choice, citing this run. In the scene figures with marking, a frame on A's tuning side is
  marked with B's choice and the other way round, so no frame is marked by a rule tuned on it.
- Cost: the pipeline's ``background`` stage (seconds per frame, `FrameRecognizer.timings`),
  median over all frames, beside the median whole frame, same run, with the load average.
- History, for honesty: the benchmark's scene figures without marking were run once (all
  rotations) before this rule was written; during development the candidate region
  properties were looked at on rotation A's tuning side only (mOSD even positions, desk
  frames 1–49), which is rotation B's report side.
- First run (2026-12-20, load ~9 on 2 cores): A chose ``max_depth`` 1.5, ``max_extent``
  0.4, ``min_height`` 0.04, ``max_base`` 0.25, ``min_extent`` 0.08 (tuning: 0.012 of objects
  lost, 0.59 of mOSD background and 0.61 of desk unlabelled regions marked); its report side:
  0.029 lost (mOSD 0.041, desk 0), 0.70 of mOSD background marked. B chose 1.5, 0.4, 0.03,
  off, 0.08; report side 0.012 lost, 0.57 marked. Defect seen after that run: ``min_extent``
  0.08 marks every training view of ``ball`` (longest side 4.5–6.9 cm) and about a fifth of
  ``apple``'s — classes the models know but no scene frame of the benchmark shows, so no
  tuning region stood for them. Those choices were not made defaults.

SECOND RULE (written and committed after the first run, before the second)
---------------------------------------------------------------------------
- Everything above stands, plus one constraint: the rule must mark ≤ 0.02 of the labelled
  objects of every class the models are trained on (the ``all`` layout's training rows, each
  measured by its signature as trained: ``size_1`` is the longest box side; only the two
  size tests, ``large`` and ``small``, apply to them — crops have no support and no scene
  depth). A known class is then never hidden by the size tests, whatever the scenes show.
- The report sides of both rotations were seen once in the first run, so the second run's
  report figures are of frames already looked at (their choices are still made on the
  tuning side only).
- Second rule's runs (2026-12-20): on the segmentation of that morning A chose 1.5, 0.6,
  0.04, 0.2, off (report side: 0.023 of objects lost, 0.20 of mOSD background marked) and B
  1.5, 0.6, 0.04, off, off (0.006, 0.15). After the segmentation defaults changed (more,
  smaller regions per desk frame) the same rule, run again, chose for A 1.5, 0.6, 0.05, 0.25,
  off and for B 1.5, 0.6, 0.04, 0.25, off; the package default follows A's new choice.

THIRD RULE (written and committed before its run)
-------------------------------------------------
- Three more tests of `rgbd_rbf.features.BackgroundRule` join the grid (see
  `rgbd_rbf.features.outline` for the two outline measurements): ``cut`` (``max_cut``: more
  than that share of the region's bounding-box side on the frame's border, the border of the
  readings widened by a band of 6 pixels on these 640 × 480 frames, the
  `rgbd_rbf.features.outline.BORDER_BAND` share of the larger side), ``thin``
  (``min_thickness``: the principal-axes box's shortest side below that share of its
  longest) and ``attached`` (``max_attached``: more than that share of the region's outline
  running into other regions with less than `rgbd_rbf.features.outline.ATTACHED_GAP` of
  depth between them). :data:`GRID` holds their values, each from off to its most
  demanding; the five earlier tests keep their values.
- Everything of the first and second rules stands: the two filter rotations A / B and their
  sides, the criterion and its tie-breaks, ≤ 0.02 of the tuning side's objects lost, and the
  per-class constraint, which now covers every test a training row can be measured by
  (``large``, ``small`` and ``thin``, from its signature's box sides; crops have no frame
  border, no neighbouring regions, no support and no scene depth).
- ``max_depth`` keeps its values: every labelled object of these frames lies within 1.2 m of
  the camera, so a lower threshold would be chosen for this data's sake, not for a robot's.
- History, for honesty: the report sides of both rotations were seen by the first and
  second rules' runs, so this run's report figures are of frames already looked at. The
  three new tests, the definition of the cut (the most cut side, relative to the bounding
  box), the band of 6 pixels and the attached gap of 2 cm (among 1, 2 and 4 cm) were chosen
  while looking at the region properties of rotation A's tuning side only (mOSD even
  positions, desk frames 1–49: rotation B's report side) and at the training rows' box-side
  ratios per class; other candidates looked at there and left out: the box's middle side
  over its longest (little beyond ``thin``), the share of the region's pixels in the band,
  the cut length over the whole bounding-box perimeter, the share of the outline behind a
  nearer surface (weaker than ``attached``). While the selection's code was written, it was
  tried on that same side's cached geometry (rotation A's tuning side, never a report
  side).
- Third rule's run (2026-12-20, load ~2–3 on 2 cores): A chose ``max_depth`` 1.5,
  ``max_extent`` 0.6, ``min_height`` 0.05, ``max_base`` 0.25, ``max_cut`` 0.85,
  ``max_attached`` 0.5 (``small`` and ``thin`` off; tuning: 0.017 of objects lost, 0.38 of
  mOSD background and 0.71 of desk unlabelled regions marked); its report side: 0.040 lost
  (mOSD 0.041, desk 0.04), 0.33 of mOSD background and 0.65 of desk unlabelled marked. B
  chose 1.5, 0.6, 0.03, off, off, 0.5, off, 0.4; report side 0.070 lost, 0.36 and 0.72
  marked. ``thin`` could not be on in either: one of the 33 soda-can training views has a
  box 0.036 as thick as it is long (the per-class constraint). The package default follows
  A's choice.
- Seen after that run (geometry only, each frame under the rule that did not tune on it):
  of the 19 objects marked on the report sides, 9 are ``cut`` — mostly mOSD objects at the
  far end of the table, where mOSD's clouds hold no readings beyond it (the top 65–155 rows
  of every frame), so the border of the readings is not the camera's, and the desk cap at
  the left edge of frames 25 and 27 — 6 ``flat`` (tops 3–5 cm above the support), 3
  ``attached`` (a box stacked on a box, a complex scene's neighbours) and 1 ``floating``.
  A next rule could bound how far inside the image the border of the readings may lie.
  The desk's remaining false sets (most named ``{coffee_mug}``, ``{cylinder}`` or
  ``{ball}``) lie mostly in the upper quarter of the image: objects the data does not
  label (a tissue box, a tape roll), the cables and sockets on the wall behind the desk
  (10–20 cm above it), paper stacks; object-like geometry, which only the classifier's
  rejection of unknown objects can leave unnamed.
- Run again (2026-12-20, load ~1) after the robust preset was re-chosen (``log-var``), same
  rule and code: the same choices for A and B (the rule reads geometry only); the scene
  figures in the JSON are this run's (desk: 0.826 of labelled objects found, worst block
  0.630; 0.89 false sets per frame, worst block 1.06).

FOURTH RULE (written and committed before its run)
--------------------------------------------------
- Only the ``cut`` measurement changes: the border is the camera's
  (`rgbd_rbf.features.frame_bounds`): on each side the image's edge, or the first line
  holding a reading when it lies within `rgbd_rbf.features.outline.BORDER_MARGIN` of the
  edge (35 pixels on these 640 × 480 frames). Rows and columns without readings farther in
  (mOSD's clouds hold none in their top 65–155 rows and right 62–86 columns, beyond the
  table) are no border, and a region ending there is not cut; the desk frames' 5–24 unread
  columns on the right stay the border, as before. The band (6 pixels), the attached gap and
  every other measurement are unchanged.
- The margin is set from the sensor before this run, not from any region's outcome: a
  Kinect-class camera's disparity image leaves about 8 columns unread, and registering depth
  onto the colour camera shifts it by ``f * b / z`` (525 px × 2.5 cm / 0.5 m ≈ 26 px at the
  near limit), so at most about 34 px of a side lack readings for the camera's sake.
- Everything else of the third rule stands: the same :data:`GRID`, the same filter rotations
  A / B and their sides, the criterion and its tie-breaks, ≤ 0.02 of the tuning side's
  objects lost, the per-class constraint; the package default follows A's choice (a test
  checks it).
- History, for honesty: the defect was found by looking at the objects the third rule marked
  on the report sides (their reasons, where they stand), so this run's report figures are of
  frames already looked at — by that look and by the three earlier runs.
- Fourth rule's run (2026-12-20, load ~1.8 on 2 cores): the same choices as the third for
  both rotations (A: 1.5, 0.6, 0.05, 0.25, off, 0.85, off, 0.5; B: 1.5, 0.6, 0.03, off, off,
  0.5, off, 0.4) and the same tuning figures; the desk frames' border did not move (their
  unread columns lie within the margin), so every desk figure is as before. A's report side
  is unchanged (0.040 of objects lost, 0.33 of mOSD background and 0.65 of desk unlabelled
  marked, the same counts of marks by reason, at ``max_cut`` 0.85). B's report side
  (``max_cut`` 0.5): 0.041 lost (mOSD 0.038, desk 0.05; third rule 0.070), 0.31 of mOSD
  background and 0.72 of desk unlabelled marked (third rule 0.36, 0.72). The target,
  ≤ 0.02 lost with ≥ 0.9 of background marked, is still far on both report sides.
- Run again (2026-12-20, load ~1.5) after the robust preset gained its novelty bound
  (``novelty_accept=0.5``, ``benchmarks/select_robust3.py``), same rule and code: every
  choice and every scene figure as before (the models trained on each rotation's side
  already had a conformal novelty threshold below the bound).
"""

from __future__ import annotations

import argparse
import csv
import datetime
import itertools
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io
from sklearn.neighbors import NearestNeighbors

import rgbd_rbf
from rgbd_rbf.datasets import (
    ManifestRow,
    calibration_groups,
    compute_features,
    layout_rows,
    match_regions,
    write_manifest,
)
from rgbd_rbf.evaluation import conformal_quantile, log_shape_1nn
from rgbd_rbf.features import BACKGROUND_REASONS, BackgroundRule, RegionGeometry, box_thickness
from rgbd_rbf.io import read_frame, read_pcd
from rgbd_rbf.recognition import FrameRecognizer

OUT = Path("benchmarks/bench_scenes.json")
DESK = "uw-rgbd-scenes-v1-desk1-cv2015"
DESK_FRAMES = "rgbd-dataset/desk/desk_1"
MOSD = "osd-mosd-pcl"
MOSD_INDEXES = (
    "frames_index.csv",
    "frames_index_learn17-32.csv",
    "frames_index_test44-64-even.csv",
)
DESK_BLOCKS = 3
GAP = 5  # frame numbers either side of a tested desk block left out of training
DESK_SIDE_A_LAST = 49  # desk frames 1-49 are on filter rotation A's tuning side
PROBE_LABELS = ("cereal_box",)  # one view: a class no model can learn
MAX_LOST = 0.02
BASELINE_COVERAGE = 0.99
SMALL, LOW = 0.08, 0.06  # metres: how the remaining false sets are described (report only)
FALSE_KINDS = ("background", "part", "wrong", "fragment", "support")
NOT_FOUND_KINDS = ("no region", "marked", "empty", "wrong")
GEOMETRY_KINDS = ("small", "low", "object-sized")
GRID: dict[str, tuple[float | None, ...]] = {
    "max_depth": (None, 4.0, 3.0, 2.5, 2.0, 1.5),
    "max_extent": (None, 0.8, 0.6, 0.5, 0.4),
    "min_height": (None, 0.02, 0.03, 0.04, 0.05),
    "max_base": (None, 0.3, 0.25, 0.2, 0.15, 0.1),
    "min_extent": (None, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08),
    "max_cut": (None, 0.95, 0.85, 0.7, 0.5),
    "min_thickness": (None, 0.04, 0.08, 0.12, 0.16),
    "max_attached": (None, 0.7, 0.6, 0.5, 0.4, 0.3),
}
"""The background rule's grid: each test from off to its most demanding threshold (metres;
``max_cut``, ``min_thickness`` and ``max_attached`` are shares)."""
LOG = Callable[[str], None]


# ---------------------------------------------------------------------------------------------
# frames


@dataclass(frozen=True)
class Box:
    """A labelled box of a desk frame: rows ``top:bottom``, columns ``left:right`` (0-based)."""

    label: str
    top: int
    bottom: int
    left: int
    right: int


@dataclass(frozen=True)
class SceneFrame:
    """One report frame: where it is, its kind, its ground truth and its filter side."""

    name: str
    kind: str  # desk, or the mOSD scene category
    path: Path
    color: Path | None = None
    number: int = 0  # frame number
    split: str = ""  # mOSD learn/test
    label: str = ""  # the class of every object of a classed mOSD frame
    boxes: tuple[Box, ...] = field(default=())
    side: str = ""  # the filter rotation that tunes on it: "A" or "B"

    @property
    def source(self) -> str:
        return "desk" if self.kind == "desk" else "mosd"


def desk_frames(data: Path) -> list[SceneFrame]:
    """The 49 desk_1 frames shipped, in order, with their boxes from ``desk_1.mat``."""
    root = data / DESK / DESK_FRAMES
    mat = scipy.io.loadmat(root.parent / "desk_1.mat", squeeze_me=True, struct_as_record=False)
    frames = []
    for number, cell in enumerate(mat["bboxes"], start=1):
        depth = root / f"desk_1_{number}_depth.png"
        if not depth.is_file():
            continue  # the folder ships the odd frames
        structs = [] if isinstance(cell, np.ndarray) and cell.size == 0 else np.atleast_1d(cell)
        boxes = tuple(
            Box(str(s.category), int(s.top) - 1, int(s.bottom), int(s.left) - 1, int(s.right))
            for s in structs
        )
        frames.append(
            SceneFrame(
                f"desk_1_{number}", "desk", depth, depth.with_name(f"desk_1_{number}.png"),
                number=number, boxes=boxes, side="A" if number <= DESK_SIDE_A_LAST else "B",
            )
        )  # fmt: skip
    return frames


def mosd_frames(data: Path) -> list[SceneFrame]:
    """Every organized mOSD frame listed by the folder's indexes (sorted by split, number)."""
    frames = []
    for name in MOSD_INDEXES:
        with (data / MOSD / name).open(newline="", encoding="utf-8") as handle:
            for row in csv.DictReader(handle):
                path = data / MOSD / row["file"]
                frames.append(
                    SceneFrame(
                        path.stem, row["osd_category"], path, split=row["split"],
                        number=int(path.stem.removeprefix(row["split"])),
                        label=row["implied_object_class"],
                    )
                )  # fmt: skip
    frames.sort(key=lambda f: (f.split, f.kind, f.number))
    sided = []
    for _, group in itertools.groupby(frames, key=lambda f: (f.split, f.kind)):
        sided += [replace(f, side="AB"[i % 2]) for i, f in enumerate(group)]
    return sorted(sided, key=lambda f: (f.split, f.number))


def load_frame(frame: SceneFrame) -> Any:
    if frame.kind == "desk":
        return read_frame(frame.path, frame.color, "uw", depth_encoding="mm")
    return read_pcd(frame.path)


def mosd_truth(path: Path) -> np.ndarray:
    """``(H, W) int64``: the ground-truth object of every pixel of an mOSD frame, 0 = none."""
    cloud = read_pcd(path)
    label = np.asarray(cloud.fields["label"]).astype(np.int64).reshape(cloud.xyz.shape[:2])
    return np.where(label >= 20, label // 10, 0)


# ---------------------------------------------------------------------------------------------
# rotations and models


@dataclass(frozen=True)
class SceneRotation:
    """Frames tested together, and which rows of the ``all`` layout train their model."""

    name: str
    frames: tuple[SceneFrame, ...]
    train: Callable[[ManifestRow], bool]


def desk_blocks(frames: Sequence[SceneFrame]) -> list[list[SceneFrame]]:
    """The desk frames in ``DESK_BLOCKS`` contiguous blocks (the first ones one longer)."""
    return [list(b) for b in np.array_split(np.array(frames, dtype=object), DESK_BLOCKS)]


def _desk_number(row: ManifestRow) -> int | None:
    view = row.view
    return int(view.rsplit("_", 1)[1]) if view.startswith("desk_1_") else None


def _mosd_split(row: ManifestRow) -> str | None:
    stem = Path(row.path).stem
    for split in ("learn", "test"):
        if stem.startswith(split) and stem.removeprefix(split).isdigit():
            return split
    return None


def rotations(data: Path) -> list[SceneRotation]:
    """The desk blocks, then both mOSD directions (see the module docstring)."""
    out = []
    for b, block in enumerate(desk_blocks(desk_frames(data)), start=1):
        lo, hi = block[0].number - GAP, block[-1].number + GAP

        def desk_train(row: ManifestRow, lo: int = lo, hi: int = hi) -> bool:
            number = _desk_number(row)
            return number is None or not lo <= number <= hi

        out.append(SceneRotation(f"desk:block{b}", tuple(block), desk_train))
    mosd = mosd_frames(data)
    classless = [f for f in mosd if f.kind in ("mixed", "complex")]
    for learn, test in (("learn", "test"), ("test", "learn")):
        report = [f for f in mosd if f.split == test and f not in classless] + classless

        def mosd_train(row: ManifestRow, learn: str = learn) -> bool:
            split = _mosd_split(row)
            return split is None or split == learn

        out.append(SceneRotation(f"mosd:{learn}>{test}", tuple(report), mosd_train))
    return out


def train_model(
    rows: Sequence[ManifestRow], rotation: SceneRotation, work: Path
) -> tuple[Path, Path]:
    """Write the rotation's manifest, train it with ``rgbd-rbf train``: (manifest, model)."""
    chosen = [
        replace(r, split="train" if rotation.train(r) and r.label not in PROBE_LABELS else "")
        for r in rows
    ]
    slug = rotation.name.replace(":", "_").replace(">", "-")
    manifest, model = work / f"{slug}.csv", work / f"{slug}.npz"
    write_manifest(chosen, manifest)
    command = [sys.executable, "-m", "rgbd_rbf", "train", str(manifest), "-o", str(model), "-q"]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return manifest, model


# ---------------------------------------------------------------------------------------------
# the baseline: nearest-neighbour label sets, split-conformal


@dataclass(frozen=True, eq=False)
class NearestSets:
    """1-NN sets on the log-shape standardised signature (see the module docstring)."""

    transform: Any
    classes: np.ndarray
    index: dict[str, Any]  # class -> NearestNeighbors on its training rows
    threshold: float

    @classmethod
    def fit(cls, manifest: Path) -> NearestSets:
        table = compute_features(manifest, progress=False).select("train")
        transform = log_shape_1nn()[:-1].fit(table.X)
        Z, y = transform.transform(table.X), np.asarray(table.y).astype(str)
        groups = calibration_groups(table.objects, table.views)
        classes = np.unique(y)
        scores = np.empty(len(y))
        for g in np.unique(groups):  # each group's distance to its class in the other groups
            held = groups == g
            for c in np.unique(y[held]):
                rows, rest = held & (y == c), ~held & (y == c)
                if not rest.any():
                    scores[rows] = np.inf
                    continue
                d, _ = NearestNeighbors(n_neighbors=1).fit(Z[rest]).kneighbors(Z[rows])
                scores[rows] = d[:, 0]
        threshold = conformal_quantile(scores, 1.0 - BASELINE_COVERAGE)
        index = {c: NearestNeighbors(n_neighbors=1).fit(Z[y == c]) for c in classes}
        return cls(transform, classes, index, float(threshold))

    def sets(self, X: np.ndarray) -> list[tuple[str, ...]]:
        if len(X) == 0:
            return []
        Z = self.transform.transform(X)
        near = np.column_stack([self.index[c].kneighbors(Z)[0][:, 0] for c in self.classes])
        return [tuple(str(c) for c in self.classes[row <= self.threshold]) for row in near]


# ---------------------------------------------------------------------------------------------
# recognition and region roles


@dataclass(frozen=True, eq=False)
class Recognized:
    """One recognized frame: every region classified, with its geometry and role."""

    frame: SceneFrame
    labels: np.ndarray  # (H, W) int32
    sets: list[tuple[str, ...]]
    signatures: np.ndarray  # (R, 12)
    geometry: RegionGeometry
    roles: np.ndarray  # (R,) str: object, background, unlabelled, part
    owner: np.ndarray  # (R,) int: desk box / mOSD object index, -1 none
    main: np.ndarray  # (R,) bool: the object region of its box / object
    fragment: np.ndarray  # (R,) bool: mOSD, most pixels on ground-truth objects
    n_truth: int  # labelled objects of the frame: desk boxes, mOSD ground-truth objects
    background_seconds: float
    seconds: float


def recognize_frames(model_path: Path, frames: Sequence[SceneFrame], log: LOG) -> list[Recognized]:
    """Recognize every frame with the model file's settings, no region marked."""
    model = rgbd_rbf.TrainedModel.load(model_path, predict_only=True)  # its own settings
    # every test off: all regions classified, their geometry measured
    recognizer = FrameRecognizer(model, background_rule=BackgroundRule())
    out = []
    for frame in frames:
        objects = recognizer(load_frame(frame))
        assert recognizer.labels is not None and recognizer.geometry is not None
        labels = recognizer.labels.copy()
        n = len(objects)
        if frame.kind == "desk":
            roles, n_truth = desk_roles(labels, n, frame.boxes), len(frame.boxes)
        else:
            truth = mosd_truth(frame.path)
            roles, n_truth = mosd_roles(labels, n, truth), int(np.unique(truth).size - 1)
        out.append(
            Recognized(
                frame, labels, [o.label_set for o in objects],
                np.array([o.signature for o in objects]).reshape(n, -1),
                recognizer.geometry, *roles,
                n_truth, recognizer.timings["background"], sum(recognizer.timings.values()),
            )
        )  # fmt: skip
        log(f"  {frame.name}: {n} regions")
    return out


Roles = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def desk_roles(labels: np.ndarray, n: int, boxes: Iterable[Box]) -> Roles:
    """Roles of a desk frame's regions (Scoring in the module docstring)."""
    boxes = list(boxes)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    inside = np.zeros((n, len(boxes)), np.int64)
    for j, b in enumerate(boxes):
        window = labels[b.top : b.bottom, b.left : b.right].ravel()
        inside[:, j] = np.bincount(window, minlength=n + 1)[1:]
    owner = np.full(n, -1)
    if boxes:
        best = inside.argmax(axis=1)
        owner = np.where(2 * inside[np.arange(n), best] >= np.maximum(sizes, 1), best, -1)
    main = np.zeros(n, bool)
    for j in range(len(boxes)):
        mine = np.flatnonzero(owner == j)
        if mine.size:
            main[mine[np.argmax(inside[mine, j])]] = True
    roles = np.where(main, "object", np.where(owner >= 0, "part", "unlabelled"))
    return roles, owner, main, np.zeros(n, bool)


def mosd_roles(labels: np.ndarray, n: int, truth: np.ndarray) -> Roles:
    """Roles of an mOSD frame's regions: matched objects and background."""
    match = match_regions(labels, truth)
    index = {int(o): k for k, o in enumerate(match.objects)}
    owner = np.array([index.get(int(o), -1) if o else -1 for o in match.matched], dtype=int)
    on_objects = np.bincount(labels.ravel(), weights=(truth > 0).ravel(), minlength=n + 1)[1:]
    fragment = (owner < 0) & (2 * on_objects >= match.region_pixels)
    roles = np.where(owner >= 0, "object", "background")
    return roles, owner, owner >= 0, fragment


# ---------------------------------------------------------------------------------------------
# scoring


@dataclass
class Tally:
    """Counts of one rotation (or one group of its frames)."""

    frames: int = 0
    regions: int = 0
    marked: int = 0  # regions marked as background (not classified)
    objects: int = 0  # labelled objects that could be found (a classed object)
    found: int = 0
    lost: int = 0  # labelled objects whose region was marked
    unclassed: int = 0  # objects of classless mOSD scenes
    missed: int = 0  # labelled objects with no region (segmentation)
    found_any: int = 0  # desk: some region of the box holds the label
    false: Counter[str] = field(default_factory=Counter)
    not_found: Counter[str] = field(default_factory=Counter)  # why: marked, empty, wrong
    false_labels: Counter[str] = field(default_factory=Counter)  # the sets stated falsely
    false_geometry: Counter[str] = field(default_factory=Counter)  # of the unowned false ones

    def add(self, other: Tally) -> None:
        for name in ("frames", "regions", "marked", "objects", "found", "lost", "unclassed"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.missed += other.missed
        self.found_any += other.found_any
        for name in ("false", "not_found", "false_labels", "false_geometry"):
            getattr(self, name).update(getattr(other, name))

    def figures(self) -> dict[str, Any]:
        false = sum(self.false.values())
        return {
            "frames": self.frames,
            "regions_per_frame": _ratio(self.regions, self.frames),
            "classified_per_frame": _ratio(self.regions - self.marked, self.frames),
            "objects": self.objects,
            "found": self.found,
            "found_share": _ratio(self.found, self.objects),
            "found_by_any_region_share": _ratio(self.found_any, self.objects),
            "not_found_kinds": {k: self.not_found[k] for k in NOT_FOUND_KINDS},
            "lost_to_marking": self.lost,
            "missed_by_segmentation": self.missed,
            "unclassed_objects": self.unclassed,
            "false_sets": false,
            "false_per_frame": _ratio(false, self.frames),
            "false_kinds": {k: self.false[k] for k in FALSE_KINDS},
            "false_labels": dict(self.false_labels.most_common()),
            "false_background_geometry": {k: self.false_geometry[k] for k in GEOMETRY_KINDS},
        }


def _ratio(a: float, b: float) -> float | None:
    return None if b == 0 else round(a / b, 4)


def tally(rec: Recognized, marked: np.ndarray) -> Tally:
    """Score one frame, the ``marked`` regions given the empty set (Scoring, docstring)."""
    frame, n = rec.frame, len(rec.sets)
    sets = [() if m else s for s, m in zip(rec.sets, marked, strict=True)]
    out = Tally(frames=1, regions=n, marked=int(marked.sum()))
    labels = [b.label for b in frame.boxes] if frame.kind == "desk" else None
    classed = frame.kind == "desk" or bool(frame.label)
    n_objects = rec.n_truth
    if classed:
        out.objects, out.missed = n_objects, n_objects - int(rec.main.sum())
        out.not_found["no region"] = out.missed
    else:
        out.unclassed = n_objects
    held = set()  # boxes / objects some region of which holds the label
    for r in range(n):
        truth = "" if rec.owner[r] < 0 else (labels[rec.owner[r]] if labels else frame.label)
        if truth and truth in sets[r]:
            held.add(int(rec.owner[r]))
        if rec.main[r] and truth:
            out.found += truth in sets[r]
            out.lost += bool(marked[r])
            if truth not in sets[r]:
                why = "marked" if marked[r] else ("wrong" if sets[r] else "empty")
                out.not_found[why] += 1
        if not sets[r]:
            continue
        if rec.owner[r] < 0:
            kind = "background" if labels is not None else "support"
            out.false["fragment" if rec.fragment[r] else kind] += 1
            out.false_geometry[geometry_kind(rec.geometry, r)] += 1
        elif truth and truth not in sets[r]:
            out.false["wrong" if rec.main[r] else "part"] += 1
        else:
            continue
        out.false_labels["{" + ", ".join(sets[r]) + "}"] += 1
    out.found_any = len(held) if classed else 0
    return out


def geometry_kind(geometry: RegionGeometry, r: int) -> str:
    """What a falsely named region is like (reported only, never tuned on)."""
    if geometry.extent[r] < SMALL:
        return "small"  # longest side under 8 cm: a fragment, or a small object
    if geometry.top[r] < LOW:
        return "low"  # less than 6 cm above the support
    return "object-sized"


def score_rotation(name: str, recs: Sequence[Recognized], marks: Sequence[np.ndarray]) -> Any:
    total, groups = Tally(), {}
    for rec, marked in zip(recs, marks, strict=True):
        t = tally(rec, marked)
        total.add(t)
        groups.setdefault(rec.frame.kind, Tally()).add(t)
    return {
        "name": name,
        "all": total.figures(),
        "groups": {k: g.figures() for k, g in sorted(groups.items())},
    }


def summary(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Mean over rotations and the worst rotation of the two headline figures."""
    found = [r["all"]["found_share"] for r in results if r["all"]["found_share"] is not None]
    false = [r["all"]["false_per_frame"] for r in results]
    worst_found = min(results, key=lambda r: r["all"]["found_share"] or 0.0)
    worst_false = max(results, key=lambda r: r["all"]["false_per_frame"])
    return {
        "found_share_mean": round(float(np.mean(found)), 4) if found else None,
        "found_share_worst": worst_found["all"]["found_share"],
        "found_share_worst_rotation": worst_found["name"],
        "false_per_frame_mean": round(float(np.mean(false)), 4),
        "false_per_frame_worst": worst_false["all"]["false_per_frame"],
        "false_per_frame_worst_rotation": worst_false["name"],
    }


# ---------------------------------------------------------------------------------------------
# the background rule


@dataclass(frozen=True, eq=False)
class Regions:
    """The regions of a set of frames, stacked: geometry, source and role, ``(N,)`` each."""

    geometry: RegionGeometry
    source: np.ndarray
    role: np.ndarray
    fragment: np.ndarray

    @classmethod
    def of(cls, recs: Sequence[Recognized]) -> Regions:
        def stack(name: str) -> np.ndarray:
            return np.concatenate([getattr(r.geometry, name) for r in recs])

        geometry = RegionGeometry(**{f.name: stack(f.name) for f in fields(RegionGeometry)})
        source = np.concatenate([np.full(len(r.sets), r.frame.source) for r in recs])
        return cls(
            geometry,
            source,
            np.concatenate([r.roles for r in recs]),
            np.concatenate([r.fragment for r in recs]),
        )


def filter_figures(regions: Regions, marked: np.ndarray) -> dict[str, Any]:
    """Objects lost and background marked (the selection's and the report's figures)."""
    obj = regions.role == "object"
    mosd, desk = regions.source == "mosd", regions.source == "desk"
    bg, unl = regions.role == "background", regions.role == "unlabelled"

    def share(mask: np.ndarray) -> float | None:
        return None if not mask.any() else round(float(marked[mask].mean()), 4)

    kept_bg = bg & ~marked
    return {
        "objects": int(obj.sum()),
        "objects_lost": share(obj),
        "mosd_objects_lost": share(obj & mosd),
        "desk_objects_lost": share(obj & desk),
        "mosd_background": int(bg.sum()),
        "mosd_background_marked": share(bg),
        "desk_unlabelled": int(unl.sum()),
        "desk_unlabelled_marked": share(unl),
        "desk_parts_marked": share(regions.role == "part"),
        "kept_background_kinds": {
            "fragment": int((kept_bg & regions.fragment).sum()),
            "support": int((kept_bg & ~regions.fragment).sum()),
        },
    }


def grid_rules() -> list[BackgroundRule]:
    """Every point of :data:`GRID`, in grid order."""
    return [
        BackgroundRule(**dict(zip(GRID, p, strict=True))) for p in itertools.product(*GRID.values())
    ]


def class_marked(rule: BackgroundRule, sizes: dict[str, np.ndarray]) -> dict[str, float]:
    """Share of each training class's objects that the tests measurable on its rows mark.

    ``sizes``: each class's ``(n, 3)`` box sides in metres (``size_1..3`` of its signatures);
    the size tests (``large``, ``small``) and ``thin`` apply.
    """
    return {label: round(float(_class_marks(rule, s).mean()), 4) for label, s in sizes.items()}


def _class_marks(rule: BackgroundRule, sizes: np.ndarray) -> np.ndarray:
    n = len(sizes)
    geometry = RegionGeometry(
        np.zeros(n), sizes[:, 0], np.full(n, np.nan), np.full(n, np.nan),
        thickness=box_thickness(sizes),
    )  # fmt: skip
    sized = BackgroundRule(
        max_extent=rule.max_extent, min_extent=rule.min_extent, min_thickness=rule.min_thickness
    )
    return sized.reasons(geometry) != ""


def _test_masks(
    geometry: RegionGeometry, sizes: dict[str, np.ndarray]
) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
    """Each grid value's marks, per test in grid order: (on the regions, on the classes' rows).

    A rule marks a region when any of its tests holds (`BackgroundRule.reasons`), so a grid
    point's marks are the union of its values' masks.
    """
    rows = np.concatenate(list(sizes.values()))
    regions, classes = [], []
    for name, values in GRID.items():
        rules = [BackgroundRule(**{name: v}) for v in values]
        regions.append([r.reasons(geometry) != "" for r in rules])
        classes.append([_class_marks(r, rows) for r in rules])
    return regions, classes


def select_rule(
    regions: Regions, sizes: dict[str, np.ndarray]
) -> tuple[BackgroundRule, dict[str, Any], dict[str, Any]]:
    """The rule's choice on a tuning side: (rule, its figures, the frontier by loss budget)."""
    best: tuple[Any, ...] | None = None
    frontier: dict[float, float] = {}
    region_masks, class_masks = _test_masks(regions.geometry, sizes)
    per_class = np.cumsum([0] + [len(s) for s in sizes.values()])
    roles = [regions.role == r for r in ("object", "background", "unlabelled")]
    obj = roles[0]

    def share(marked: np.ndarray, mask: np.ndarray) -> float:  # as filter_figures rounds it
        return round(float(marked[mask].mean()), 4) if mask.any() else 0.0

    for order, point in enumerate(itertools.product(*(range(len(v)) for v in GRID.values()))):
        on = [k for k, i in enumerate(point) if i]
        hidden = _union([class_masks[k][point[k]] for k in on], int(per_class[-1]))
        marked_share = np.add.reduceat(hidden, per_class[:-1], dtype=float) / np.diff(per_class)
        if np.round(marked_share, 4).max() > MAX_LOST:
            continue  # a known class hidden by the tests its rows are measured by
        marked = _union([region_masks[k][point[k]] for k in on], obj.size)
        lost, bg, unl = (share(marked, m) for m in roles)
        score = float(np.mean([bg, unl]))
        for budget in (0.0, 0.01, 0.02, 0.05, 0.1):
            if lost <= budget:
                frontier[budget] = max(frontier.get(budget, 0.0), float(score))
        if lost > MAX_LOST:
            continue
        key = (-score, lost, len(on), order)
        if best is None or key < best[0]:
            best = (key, point)
    assert best is not None  # the all-off point loses nothing
    rule = BackgroundRule(**{name: GRID[name][i] for name, i in zip(GRID, best[1], strict=True)})
    fig = filter_figures(regions, rule.reasons(regions.geometry) != "")
    return rule, fig, {str(k): round(v, 4) for k, v in sorted(frontier.items())}


def _union(masks: Sequence[np.ndarray], n: int) -> np.ndarray:
    """``(n,)`` bool: where any of ``masks`` holds (none: nowhere)."""
    out = np.zeros(n, bool)
    for mask in masks:
        out |= mask
    return out


def rule_dict(rule: BackgroundRule) -> dict[str, float | None]:
    return {name: getattr(rule, name) for name in GRID}


def training_sizes(rows: Sequence[ManifestRow], work: Path) -> dict[str, np.ndarray]:
    """Box sides (``size_1..3``, metres, ``(n, 3)``) of every training object, per class."""
    manifest = work / "classes.csv"
    write_manifest([r for r in rows if r.label not in PROBE_LABELS], manifest)
    table = compute_features(manifest, progress=False)
    return {str(c): table.X[table.labels == c, :3] for c in np.unique(table.labels)}


def run_filter(
    recs: Sequence[Recognized], sizes: dict[str, np.ndarray]
) -> tuple[dict[str, Any], dict[str, BackgroundRule]]:
    """Both filter rotations: choice on the tuning side, figures on the report side."""
    out, rules = [], {}
    for side in ("A", "B"):
        tune = Regions.of([r for r in recs if r.frame.side == side])
        report = Regions.of([r for r in recs if r.frame.side != side])
        rule, tuned, frontier = select_rule(tune, sizes)
        tuned["class_marked"] = class_marked(rule, sizes)
        reasons = rule.reasons(report.geometry)
        figures = filter_figures(report, reasons != "")
        marks = Counter(reasons[reasons != ""])
        figures["marked_by_reason"] = {k: marks[k] for k in BACKGROUND_REASONS}
        rules[side] = rule
        out.append(
            {
                "name": side,
                "tuning_frames": sorted({r.frame.name for r in recs if r.frame.side == side}),
                "rule": rule_dict(rule),
                "tuning": tuned,
                "tuning_frontier": frontier,
                "report": figures,
            }
        )
    return {"grid": {k: list(v) for k, v in GRID.items()}, "rotations": out}, rules


# ---------------------------------------------------------------------------------------------
# running


def run(args: argparse.Namespace, log: LOG) -> dict[str, Any]:
    rows = layout_rows(args.data, "all")
    results: list[tuple[str, list[Recognized], list[Recognized], float]] = []
    with tempfile.TemporaryDirectory(prefix="bench_scenes_") as tmp:
        for rotation in rotations(args.data):
            log(f"{rotation.name}: training")
            manifest, model = train_model(rows, rotation, Path(tmp))
            recs = recognize_frames(model, rotation.frames, log)
            nearest = NearestSets.fit(manifest)
            baseline = [replace(r, sets=nearest.sets(r.signatures)) for r in recs]
            results.append((rotation.name, recs, baseline, nearest.threshold))
        sizes = training_sizes(rows, Path(tmp))
    seen: dict[str, Recognized] = {}
    for _, recs, _, _ in results:
        for rec in recs:
            seen.setdefault(rec.frame.name, rec)  # geometry and roles do not depend on the model
    background, rules = run_filter(list(seen.values()), sizes)
    scenes = []
    for name, recs, baseline, threshold in results:
        keep = [np.zeros(len(r.sets), bool) for r in recs]
        blind = [rules["B" if r.frame.side == "A" else "A"] for r in recs]
        mark = [rule.reasons(r.geometry) != "" for r, rule in zip(recs, blind, strict=True)]
        scenes.append(
            {
                "name": name,
                "frames": [r.frame.name for r in recs],
                "keep": score_rotation(name, recs, keep),
                "mark": score_rotation(name, recs, mark),
                "nearest_keep": score_rotation(name, baseline, keep),
                "nearest_mark": score_rotation(name, baseline, mark),
                "nearest_threshold": round(threshold, 4),
            }
        )
    return {
        "benchmark": "bench_scenes",
        "date": datetime.date.today().isoformat(),
        "version": rgbd_rbf.__version__,
        "python": platform.python_version(),
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "model": "rgbd-rbf train, default preset",
        "segmentation": "default (convexity)",
        "rotations": scenes,
        "summary": {
            mode: {
                src: summary([s[mode] for s in scenes if s["name"].startswith(src)])
                for src in ("desk", "mosd")
            }
            for mode in ("keep", "mark", "nearest_keep", "nearest_mark")
        },
        "background_rule": background,
        "cost": {
            "background_ms_median": round(
                1e3 * statistics.median(r.background_seconds for r in seen.values()), 3
            ),
            "frame_ms_median": round(1e3 * statistics.median(r.seconds for r in seen.values()), 1),
            "frames": len(seen),
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args()
    result = run(args, lambda text: print(text, file=sys.stderr, flush=True))
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
