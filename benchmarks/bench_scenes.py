"""Scene honesty: what the recognizer states about every region of real cluttered frames.

Run from the repository root (real captures in ../shared/data; signatures cached)::

    nice .venv/bin/python benchmarks/bench_scenes.py [--data ../shared/data]

It writes ``benchmarks/bench_scenes.json``; ``benchmarks/make_results.py`` renders it. With
``--preset robust-surface --out benchmarks/bench_scenes_surface.json`` the models are trained
with that preset instead (the surface cues of each region, not the default): a report beside
the default's, which no choice reads.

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
- Run again (2026-12-21, load ~2) after the desk boxes' training views were mended (every
  support surface removed before the box is segmented, ``benchmarks/select_box_crops.py``)
  and the robust preset's bound re-chosen on them (``novelty_accept=0.25``), same rule and
  code. The per-class constraint no longer holds ``thin`` off (the 0.5 m soda-can view is
  gone): A chose 1.5, 0.4, 0.04, 0.25, off, 0.95, 0.08, 0.4 (tuning: 0.017 of objects lost,
  0.39 of mOSD background and 0.74 of desk unlabelled marked; report: 0.029 lost, mOSD
  0.032, desk 0.02, 0.29 and 0.67 marked); B 1.5, 0.4, 0.03, off, off, 0.5, 0.08, 0.4
  (report: 0.041 lost, 0.36 and 0.73 marked). The package default follows A's new choice.
  Desk, each frame marked by the rule that did not tune on it: 0.836 of labelled objects
  found (worst block 0.630), 0.504 false label sets per frame (worst block 0.82; before
  0.89 and 1.06); with every region classified 1.30 (before 1.72). Report sides already seen
  by the earlier runs.
- Run again (2026-12-21, load ~2.8) once the default segmentation joins a container's inside
  to its outside (the container join of ``benchmarks/bench_clutter.py``'s fourth container
  rule), same rule and code: mOSD has fewer background regions (33 and 31 on the two sides,
  was 61 and 52: insides and fragments joined). A chose 1.5, 0.4, 0.05, 0.25, off, 0.85,
  0.08, 0.5 (tuning: 0.017 of objects lost, 0.73 of mOSD background and 0.73 of desk
  unlabelled marked; report: 0.040 lost, mOSD 0.040, desk 0.04, 0.58 and 0.66 marked); B
  as before, 1.5, 0.4, 0.03, off, off, 0.5, 0.08, 0.4 (report: 0.039 lost, 0.64 and 0.73
  marked). The package default follows A's new choice. Scene figures, each frame marked by
  the rule that did not tune on it: desk 0.836 of labelled objects found (worst block 0.630,
  as before), 0.40 false label sets per frame (before 0.38); mOSD 0.708 found (before 0.661),
  0.13 false sets per frame (before 0.21). Report sides already seen by the earlier runs.
- Run again (2026-12-21, load ~1) with the robust preset's form cues (a fifth group at a
  quarter weight), same rule and code: every choice as in the run before (the rule reads
  geometry only). Scene figures, the JSON's: desk 0.873 of labelled objects found (worst
  block 0.741), 0.40 false label sets per frame (worst block 0.65); mOSD 0.700 found, 0.14
  false sets per frame. Report sides already seen by the earlier runs.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import tempfile
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.neighbors import NearestNeighbors

import rgbd_rbf
from rgbd_rbf.datasets import (
    calibration_groups,
    compute_features,
    layout_rows,
)
from rgbd_rbf.evaluation import conformal_quantile, log_shape_1nn
from rgbd_rbf.evaluation.scenes import (
    GRID,
    Recognized,
    Regions,
    class_marked,
    filter_figures,
    recognize_frames,
    rotations,
    rule_dict,
    score_rotation,
    select_rule,
    summary,
    train_model,
    training_sizes,
)
from rgbd_rbf.features import BACKGROUND_REASONS, BackgroundRule

OUT = Path("benchmarks/bench_scenes.json")
BASELINE_COVERAGE = 0.99
LOG = Callable[[str], None]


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
# the background rule (the grid and its selection: rgbd_rbf.evaluation.scenes.background_grid)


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
            manifest, model = train_model(rows, rotation, Path(tmp), args.preset)
            recs = recognize_frames(model, rotation.frames, log)
            nearest = NearestSets.fit(manifest)
            # the baseline's own twelve numbers (a model of the surface cues has 17)
            baseline = [replace(r, sets=nearest.sets(r.signatures[:, :12])) for r in recs]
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
        "model": "rgbd-rbf train, "
        + ("default preset" if args.preset is None else f"--preset {args.preset}"),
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
    parser.add_argument("--preset", help="train's preset (default: train's own)")
    args = parser.parse_args()
    result = run(args, lambda text: print(text, file=sys.stderr, flush=True))
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
