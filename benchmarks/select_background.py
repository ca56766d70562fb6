"""Background regions: a learned score beside the hand-set tests, chosen by a committed rule.

Run from the repository root (real captures in ../shared/data)::

    nice .venv/bin/python benchmarks/select_background.py [--data ../shared/data]

It writes ``benchmarks/select_background.json``; ``benchmarks/make_results.py`` renders it.

The question: can a score learned from a region's geometry and signature tell background
regions (walls, table pieces, papers, fragments) from objects better than the hand-set tests of
`rgbd_rbf.features.BackgroundRule` (each a threshold, combined by OR), under the same
constraint — at most 2 % of objects lost? Frames, region roles, the two filter rotations and
the score are ``benchmarks/bench_scenes.py``'s (shared through `rgbd_rbf.evaluation.scenes`).

Regions and their features
--------------------------
Every frame of ``bench_scenes`` (the 49 UW desk_1 frames, every organized mOSD frame) is
recognized once by `rgbd_rbf.recognition.FrameRecognizer` with every background test off and
the settings of a model trained by ``rgbd-rbf train`` with its defaults (the regions, their
geometry and signatures do not depend on which rows trained it; the label sets are not used
here). Each region's features, all of which the pipeline already has at no extra pass:

- what `rgbd_rbf.features.RegionGeometry` holds: ``depth`` (mean, m), ``extent`` (longest
  box side, m), ``top`` and ``base`` (above the support, m; NaN without a support),
  ``border`` (share of the bounding box's side on the camera's border), ``thickness``
  (shortest box side over longest), ``attached`` (share of the outline running into other
  regions without a depth gap);
- the 12-number signature (`rgbd_rbf.features.SIGNATURE_NAMES`: box sides, mass variances,
  mean colour, colour variances);
- ``pixels``: the region's pixel count in the label image.

Fixed transform (fitted on the rows a model is fitted on, stored as plain numbers):
``log(x + c)`` for the positive scales (``depth``, ``extent``, ``thickness``, ``size_1..3``,
``mass_1..3``, ``colour_var_1..3``, ``pixels``; ``c`` = 1 % of the column's median over the
fitted rows, so a zero stays finite), the other columns as they are; every column then
standardised (mean, standard deviation over the fitted rows; a constant column scaled by 1);
NaN replaced by 0 after standardising, and one indicator column (1 = missing) for every
column with a NaN among the fitted rows.

Candidates
----------
(a) ``hand``: the hand-set tests, their thresholds chosen by ``bench_scenes.select_rule`` (its
    :data:`GRID`, its criterion and tie-breaks, ≤ 0.02 of objects lost, its per-class
    constraint on the training rows).
(b) ``logistic``: logistic regression (scikit-learn ``LogisticRegression``, L2, ``C=1``,
    lbfgs, 2000 iterations) on the transformed features; label 1 = background (mOSD
    background and desk unlabelled regions), 0 = object; desk *part* regions (another region
    of a labelled box) are left out of the fit, as the score leaves them out. Row weights: the
    objects together weigh as much as the background rows, and mOSD background and desk
    unlabelled regions weigh half of that each (the score is their mean; the desk holds
    twenty times more such regions). A region is marked when its probability is at least the
    threshold. Storable as plain numbers (the transform, coefficients, intercept, threshold).
(c) ``probe``: ``HistGradientBoostingClassifier`` (scikit-learn defaults, ``random_state=0``),
    same features, rows, weights and threshold rule — reported only, never chosen: it shows
    where the frontier of these features lies, not something to ship.

SELECTION RULE (written and committed before any run of this script)
--------------------------------------------------------------------
- Filter rotations, region roles, *objects lost*, the score (mean of the share of mOSD
  background regions marked and the share of desk unlabelled regions marked) and the tuning
  / report sides are ``bench_scenes``'s: ``A`` tunes on the mOSD frames at even positions of
  each (split, scene category) list and on desk frames 1–49, and reports on the others; ``B``
  swaps the sides.
- Inner folds on each tuning side, 5, grouped by frame and scene: the tuning side's desk
  frames (a hand-held sweep: neighbours are near-duplicates), in order, in 5 contiguous
  blocks, block *k* in fold *k*; its mOSD frames, sorted by (split, scene category, frame
  number), dealt to folds 0–4 in turn. Every region of a frame is in its frame's fold.
- Out-of-fold (OOF) figures: each fold's regions are scored or marked by a candidate fitted
  on the other four folds. ``hand``: ``select_rule`` is run on the other four folds and its
  choice marks the held-out fold. ``logistic`` and ``probe``: fitted on the other four folds
  (transform too); the threshold is one number for the side: the lowest threshold at which
  (i) the pooled OOF objects lost ≤ 0.02 and (ii) under every fold's model, every training
  class loses ≤ 0.02 of its training rows (below). The candidate's OOF score is the score of
  the OOF marks (hand) or at that threshold (learned); no threshold meeting both: nothing is
  marked (score 0).
- Per-class constraint on training rows (the ``all`` layout's rows, every class the models
  are trained on, as ``bench_scenes``): crops have no scene depth, no support, no frame
  border, no neighbours and no label image, so ``depth``, ``top``, ``base``, ``border``,
  ``attached`` and ``pixels`` cannot be measured on them; a crop is scored with those set to
  the median of the object regions among the fitted rows (a typical object of the scenes:
  standing on the support, at a typical depth, as large in the image as a typical object) and
  with its measured ``extent`` (``size_1``), ``thickness`` (``size_3 / size_1``) and its 12
  signature numbers. For ``hand`` the constraint is ``select_rule``'s (only ``large``,
  ``small`` and ``thin`` apply to crops).
- Choice per rotation: the candidate, among ``hand`` and ``logistic``, with the higher OOF
  score (a tie goes to ``hand``, the simpler); the OOF objects lost is reported beside it.
- Refit on the whole tuning side: ``hand`` by ``select_rule`` on it; ``logistic`` and
  ``probe`` fitted on it with the OOF threshold, raised if needed to the lowest threshold at
  which the refitted model loses ≤ 0.02 of every training class's rows.
- Report side, looked at once: objects lost (pooled, mOSD, desk), mOSD background marked,
  desk unlabelled marked, desk parts marked, the unmarked background by kind — for every
  candidate, chosen or not. Target: ≥ 0.9 of background marked with ≤ 0.02 of objects lost.
- Also written (not used by the choice): each learned candidate's OOF frontier (the best OOF
  score at objects lost ≤ 0, 0.01, 0.02, 0.05, 0.1, without the per-class constraint), the
  whole-side refit's in-sample figures, the refitted logistic model as plain numbers.
- The package default is not changed by this script.
- History, for honesty: the report sides of both rotations were seen by ``bench_scenes``'s
  runs of the hand rule (four rule versions), so the ``hand`` report figures are of frames
  already looked at, and those looks shaped the hand-set tests this script's features
  include. The learned candidates' report figures are their first look at those frames.

First run (2026-12-21, 280 s, load ~1–2.5 on 2 cores; the code of the commit after the
rule's): ``A`` kept ``hand`` (OOF score 0.528 at 0.029 of objects lost — the grid's choice
inside the folds overshoots the budget out of fold — against ``logistic`` 0.407 at 0), ``B``
took ``logistic`` by 0.002 (0.452 at 0.017 lost, ``hand`` 0.450 at 0.023). Report sides:
``hand`` 0.484 / 0.514 at 0.040 / 0.041 lost, ``logistic`` 0.362 / 0.468 at 0.006 / 0,
``probe`` 0.684 / 0.872 at 0.017 / 0.023 (mOSD background 0.62 / 0.77, desk unlabelled
0.75 / 0.97). No candidate reaches ≥ 0.9 of background marked within 0.02 of objects lost.

Seen after that run, on the tuning sides and the training rows only: the logistic
threshold is set by the per-class constraint, not by the objects — without it the lowest
threshold within 0.02 of OOF objects lost is about 0.85 on both sides (OOF scores 0.855 /
0.806, the frontier's), with it 0.998 / 0.989. One training row decides: a ``soda_can``
crop of the desk frame 59 (object ``soda_can_6``) whose box is 0.50 m long (a can is about
0.12 m), which every fold's model scores as background (0.69–0.998); with 33 soda-can rows,
≤ 0.02 of them allows none. It is also the row that kept ``thin`` off in ``bench_scenes``.
A defect of that crop, not of either candidate, and ours: a box row's object is the largest
region inside the box (`rgbd_rbf.datasets`), and there the can, cut by the frame's right
border, is joined to the desk behind it (0.8–1.2 m deep), which outnumbers the can's pixels.
Left as it is: mending the box rows changes every model trained on the ``all`` layout.

ADDED AFTER THE FIRST RUN (report only; no choice reads them; the choices above are
deterministic and a second run must repeat them)
----------------------------------------------------------------------------------
- ``without_class_constraint``: each learned candidate refitted with the lowest threshold
  meeting the objects' budget alone (OOF), its OOF and report figures and its training
  classes' marked shares — a sensitivity figure for the crop above, not the rule's choice.
- ``scenes``: ``bench_scenes``'s label-set figures (found, false sets per frame, per
  rotation: the three desk blocks, mOSD both ways, each rotation's model trained by
  ``rgbd-rbf train`` as there) with every region classified (``keep``) and with the regions
  marked by each candidate, every frame by the candidate refitted on the filter rotation
  that did not tune on it. The desk target they speak to: ≤ 0.5 false label sets per frame
  with ≥ 0.9 of the labelled objects found.
- Second run (2026-12-21, 450 s with the label sets, load ~1.8): every choice, OOF, refit
  and report figure of the first run repeated exactly. Without the per-class constraint
  (sensitivity): ``logistic`` 0.818 / 0.861 on the report sides at 0.017 / 0.035 of objects
  lost, marking 1 of the 33 soda-can rows; ``probe`` 0.886 / 0.872 at 0.029 / 0.023. Label
  sets, desk blocks (mean · worst false sets per frame): every region classified 1.72 ·
  2.29, ``hand`` 0.89 · 1.06 (``bench_scenes``'s own figures), ``logistic`` 1.34 · 1.82,
  ``probe`` 0.48 · 0.75; found 0.836 (worst block 0.630) with every learned marking, 0.826
  with ``hand``.

SECOND RULE (written and committed before its run; the first rule's text and records above
are kept, and its choices are still computed and written)
------------------------------------------------------------------------------------------
- History, for honesty: the report sides of both rotations have now been seen by the learned
  candidates too (the two runs above, ``probe`` among them: 0.615 / 0.770 of mOSD background
  and 0.753 / 0.974 of desk unlabelled regions marked at 0.017 / 0.023 of objects lost, 0.48
  false label sets per desk frame, worst block 0.75). The figures this rule reports on them
  are therefore not first looks; the choice below reads OOF figures on the tuning sides only.
- A new candidate (d) ``trees``: scikit-learn ``GradientBoostingClassifier`` with
  ``n_estimators=200, max_depth=3, learning_rate=0.1, subsample=1.0, random_state=0`` and
  every other parameter at scikit-learn's default (log-loss), fixed now and not tuned on any
  side. Same features, fixed transform (fitted on the fitted rows), rows, row weights, inner
  folds, threshold rule (the lowest OOF threshold meeting the objects' budget and the
  per-class constraint under every fold's model; raised on the whole-side refit as for the
  other learned candidates) and crop imputation as ``logistic`` and ``probe``. Unlike
  ``probe`` it is a shipping candidate: its trees are plain arrays (the documented
  ``tree_`` arrays of each estimator, the initial log-odds, the learning rate) that
  `rgbd_rbf.features.BackgroundScore` evaluates in numpy, so the fitted score can be stored
  as plain numbers.
- Choice per rotation (the second rule's, written as ``chosen_second``): the candidate among
  ``hand``, ``logistic`` and ``trees`` with the highest OOF score; a tie goes to the
  simpler, in that order (``hand`` before ``logistic`` before ``trees``). ``probe`` stays
  reported only. The first rule's ``chosen`` is written beside it, unchanged.
- The package default: if ``trees`` is chosen on both rotations, the default background
  score of `rgbd_rbf.recognition.FrameRecognizer` in the convexity mode becomes a ``trees``
  score fitted by the same procedure on all frames of both sides: inner folds over all
  frames (the same grouping: desk frames in 5 contiguous blocks, mOSD frames dealt in turn),
  the threshold by the same OOF rule over all frames (objects' budget and per-class
  constraint under every fold's model), the model refitted on all frames and the threshold
  raised if needed to meet the per-class constraint under the refit; shipped as package data
  (``rgbd_rbf/features/data/background_score.npz``). The depth-gap mode keeps ``"keep"``;
  `rgbd_rbf.features.DEFAULT_BACKGROUND_RULE` stays available as an explicit
  ``background_rule``. Otherwise (``trees`` not chosen on both) the default is unchanged. The
  all-frames fit has no report side of its own: its figures are in-sample and OOF only.
- The scene figures (``scenes``) keep marking each frame by the refit of the rotation that
  did not tune on it, now for ``trees`` too; the shipped all-frames fit is not scored there.
- Third run, the second rule's (2026-12-21, 940 s wall at ``nice -n 19``, load 2.3–4.6 on
  2 cores shared with other work; the code of the commit after the rule's): every figure of
  ``hand``, ``logistic`` and ``probe`` and the first rule's choices repeated exactly. OOF
  scores, ``trees`` beside the others: ``A`` hand 0.528, logistic 0.407, trees 0.110 (at
  0 objects lost, threshold 0.99999) → ``hand``; ``B`` hand 0.450, logistic 0.452, trees
  0.584 (at 0.017 lost) → ``trees``. Not chosen on both rotations, so the package default is
  unchanged. Report sides, ``trees``: 0.009 / 0.502 at 0 / 0.006 of objects lost (mOSD
  background 0 / 0.31, desk unlabelled 0.02 / 0.69); desk label sets with its marks 1.36
  false sets per frame (worst block 1.65), against ``hand`` 0.89 and ``probe`` 0.48. The
  all-frames fit (written to the JSON, not shipped): threshold 0.981, OOF over all frames
  0.017 of objects lost, 0.80 of mOSD background and 0.94 of desk unlabelled marked; its
  numpy evaluation within 4e-16 of scikit-learn's.
- Seen after that run (tuning sides and training rows only; no choice reads it): on ``A``
  the trees' threshold is set by the per-class constraint, as the logistic one was — without
  it the lowest threshold within the objects' budget is 0.987 (OOF score 0.893, the
  frontier's at 0.02), where one ``cap`` training row in 44 (2.3 %) is marked; with it the
  threshold goes to 0.99999 and almost nothing is marked. Trees of depth 3 grown to single
  rows give probabilities near 0 or 1 for rows unlike the scene regions (the crops, with
  their imputed columns), so one crop decides. ``B``'s trees threshold is the objects'.
- Fourth run (2026-12-21, 589 s, load ~3.3; rules and code unchanged) after the desk boxes'
  training views were mended (``benchmarks/select_box_crops.py``: the 0.5 m soda-can view
  is gone) and the robust preset's bound re-chosen on them. The per-class constraint no
  longer holds the learned thresholds near 1. OOF scores: ``A`` hand 0.555, logistic 0.855,
  trees 0.892 (probe 0.891); ``B`` hand 0.466, logistic 0.807, trees 0.584 (probe 0.831).
  First rule: ``logistic`` on both rotations; second rule: ``trees`` on ``A``, ``logistic``
  on ``B`` — ``trees`` is not chosen on both, so under the second rule's clause the package
  default stays the hand-set tests. (No rule was written after seeing these figures.)
  Report sides (mOSD background · desk unlabelled marked, objects lost): logistic
  0.73 · 0.91 at 0.017 (A), 0.82 · 0.90 at 0.035 (B); trees 0.79 · 0.93 at 0.023 (A),
  0.31 · 0.69 at 0.006 (B); hand 0.29 · 0.67 at 0.029, 0.36 · 0.73 at 0.041. Desk label
  sets (mean · worst block false sets per frame): hand 0.50 · 0.82, logistic 0.40 · 0.59,
  trees 0.68 · 1.29, probe 0.16 · 0.25; found 0.836 with each. The all-frames ``trees`` fit
  (not shipped): threshold 0.981, OOF over all frames 0.80 · 0.94 marked at 0.017 lost.
- Fifth run (2026-12-21, 859 s, load ~2.5; rules and code unchanged) on the default
  segmentation with the container join and the robust preset with the form cues. OOF
  scores: ``A`` hand 0.717, logistic 0.934, trees 0.954 (probe 0.913); ``B`` hand 0.541,
  logistic 0.633, trees 0.774 (probe 0.865). First rule: ``logistic`` on both rotations;
  second rule: ``trees`` on both — so, by its clause, the all-frames ``trees`` fit ships as
  the convexity mode's default background score: threshold 0.9845, OOF over all 131 frames
  0.020 of objects lost, 0.86 of mOSD background and 0.94 of desk unlabelled regions marked;
  its numpy evaluation within 2.2e-16 of scikit-learn's. Report sides (mOSD background ·
  desk unlabelled marked, objects lost): trees 0.81 · 0.94 at 0.017 (A), 0.70 · 0.79 at
  0.006 (B); logistic 0.74 · 0.91 at 0.023, 0.67 · 0.64 at 0.006; hand 0.58 · 0.65 at 0.040,
  0.64 · 0.73 at 0.039. Desk label sets (mean · worst block false sets per frame): every
  region classified 0.83 · 1.35, hand 0.40 · 0.65, logistic 0.54 · 1.12, trees 0.46 · 0.94,
  probe 0.13 · 0.31; found 0.886 with each learned marking, 0.873 with hand.
- Sixth run (2026-12-22, 786 s, load ~2.7; rules and code unchanged) on the default
  segmentation with the part join (fewer regions: 2,546 on the 131 frames against 2,728).
  OOF scores: ``A`` hand 0.745, logistic 0.924, trees 0.941 (probe 0.899); ``B`` hand
  0.496, logistic 0.645, trees 0.788 (probe 0.843). First rule: ``logistic`` on both;
  second rule: ``trees`` on both, so the shipped score is refitted on all frames:
  threshold 0.9648, OOF over all frames 0.020 of objects lost, 0.84 of mOSD background and
  0.95 of desk unlabelled regions marked. Report sides (mOSD background · desk unlabelled
  marked, objects lost): trees 0.74 · 0.93 at 0.017 (A), 0.85 · 0.86 at 0.011 (B). Desk
  label sets (mean · worst block false sets per frame): every region classified 0.87 ·
  1.35, hand 0.49 · 0.59, trees 0.54 · 0.94, probe 0.21 · 0.50; found 0.875 with trees,
  0.873 with hand.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.ensemble import GradientBoostingClassifier, HistGradientBoostingClassifier
from sklearn.linear_model import LogisticRegression

import rgbd_rbf
from rgbd_rbf.datasets import compute_features, layout_rows, write_manifest
from rgbd_rbf.evaluation import scenes  # the frames, roles, rotations and hand-set grid
from rgbd_rbf.features import (
    SCORE_FEATURES,
    SIGNATURE_NAMES,
    BackgroundScore,
    RegionGeometry,
    ScoreTransform,
    box_thickness,
    score_features,
)

OUT = Path("benchmarks/select_background.json")
FOLDS = 5
MAX_LOST = scenes.MAX_LOST
GEOMETRY = ("depth", "extent", "top", "base", "border", "thickness", "attached")
FEATURES = SCORE_FEATURES  # (*GEOMETRY, *SIGNATURE_NAMES, "pixels")
UNMEASURED_ON_CROPS = ("depth", "top", "base", "border", "attached", "pixels")
LEARNED = ("logistic", "probe", "trees")
SECOND_RULE = ("hand", "logistic", "trees")  # simplest first: ties go to the earlier
TREES = {"n_estimators": 200, "max_depth": 3, "learning_rate": 0.1, "subsample": 1.0}
DEFAULT_SCORE = Path("src/rgbd_rbf/features/data/background_score.npz")  # written if it fires
CANDIDATES = ("hand", *LEARNED)
BUDGETS = (0.0, 0.01, 0.02, 0.05, 0.1)
LOG = Callable[[str], None]
Marker = Callable[["Side"], np.ndarray]


# ---------------------------------------------------------------------------------------------
# regions of every frame, their features and folds


@dataclass(frozen=True, eq=False)
class Side:
    """The regions of some frames: raw features ``X (N, F)``, roles, frames, folds."""

    X: np.ndarray
    regions: scenes.Regions
    frame: np.ndarray  # (N,) str
    fold: np.ndarray  # (N,) int, -1 outside the folds

    def subset(self, mask: np.ndarray) -> Side:
        g = self.regions.geometry
        geometry = RegionGeometry(**{f.name: getattr(g, f.name)[mask] for f in fields(g)})
        r = self.regions
        regions = scenes.Regions(geometry, r.source[mask], r.role[mask], r.fragment[mask])
        return Side(self.X[mask], regions, self.frame[mask], self.fold[mask])


def region_features(rec: scenes.Recognized) -> np.ndarray:
    """``(R, F)`` float64: one frame's regions in the order of :data:`FEATURES`."""
    n = len(rec.sets)
    pixels = np.bincount(rec.labels.ravel(), minlength=n + 1)[1 : n + 1]
    return score_features(rec.geometry, rec.signatures, pixels)


def fold_of_frames(recs: Sequence[scenes.Recognized]) -> dict[str, int]:
    """Each frame's inner fold (the rule's grouping: desk blocks, mOSD frames dealt in turn)."""
    desk = sorted((r.frame for r in recs if r.frame.kind == "desk"), key=lambda f: f.number)
    mosd = sorted(
        (r.frame for r in recs if r.frame.kind != "desk"),
        key=lambda f: (f.split, f.kind, f.number),
    )
    out = {}
    for k, block in enumerate(np.array_split(np.array(desk, dtype=object), FOLDS)):
        out.update({f.name: k for f in block})
    out.update({f.name: i % FOLDS for i, f in enumerate(mosd)})
    return out


def side_of(recs: Sequence[scenes.Recognized], folds: dict[str, int] | None = None) -> Side:
    X = np.concatenate([region_features(r) for r in recs])
    frame = np.concatenate([np.full(len(r.sets), r.frame.name) for r in recs])
    fold = np.array([-1 if folds is None else folds[f] for f in frame], dtype=int)
    return Side(X, scenes.Regions.of(recs), frame, fold)


def crop_features(signatures: np.ndarray) -> np.ndarray:
    """``(n, F)``: training rows as regions, the unmeasurable columns NaN (imputed later)."""
    n = len(signatures)
    X = np.full((n, len(FEATURES)), np.nan)
    X[:, FEATURES.index("extent")] = signatures[:, 0]
    X[:, FEATURES.index("thickness")] = box_thickness(signatures[:, :3])
    X[:, len(GEOMETRY) : len(GEOMETRY) + len(SIGNATURE_NAMES)] = signatures
    return X


def training_signatures(rows: Sequence[Any], work: Path) -> dict[str, np.ndarray]:
    """The 12-number signature of every training object (``all`` layout), per class."""
    manifest = work / "classes.csv"
    write_manifest([r for r in rows if r.label not in scenes.PROBE_LABELS], manifest)
    table = compute_features(manifest, progress=False)
    return {str(c): table.X[table.labels == c] for c in np.unique(table.labels)}


# ---------------------------------------------------------------------------------------------
# the learned scores


def transform_dict(t: ScoreTransform) -> dict[str, Any]:
    return {
        "features": list(FEATURES),
        "log_offset": [None if np.isnan(v) else float(v) for v in t.offset],
        "mean": t.mean.tolist(),
        "scale": t.scale.tolist(),
        "indicators": [FEATURES[j] for j in t.flagged],
    }


def fit_rows(side: Side) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(row mask, label 1 = background, weight) of the regions a score is fitted on."""
    role, source = side.regions.role, side.regions.source
    obj = role == "object"
    bg = (role == "background") & (source == "mosd")
    unl = (role == "unlabelled") & (source == "desk")
    w = np.zeros(len(role))
    for mask, total in ((obj, 1.0), (bg, 0.5), (unl, 0.5)):
        if mask.any():
            w[mask] = total / mask.sum()
    use = obj | bg | unl
    w = w / w[use].mean()
    return use, (bg | unl).astype(int), w


@dataclass(frozen=True, eq=False)
class Scorer:
    """A fitted learned score: transform, model, and the crop imputation."""

    kind: str
    transform: ScoreTransform
    model: Any
    impute: np.ndarray  # (F,) values for the columns crops cannot measure (NaN: measured)

    @classmethod
    def fit(cls, kind: str, side: Side) -> Scorer:
        use, y, w = fit_rows(side)
        X = side.X[use]
        transform = ScoreTransform.fit(X)
        Z = transform(X)
        if kind == "logistic":
            model: Any = LogisticRegression(C=1.0, max_iter=2000)
        elif kind == "trees":
            model = GradientBoostingClassifier(**TREES, random_state=0)
        else:
            model = HistGradientBoostingClassifier(random_state=0)
        model.fit(Z, y[use], sample_weight=w[use])
        objects = side.X[side.regions.role == "object"]
        impute = np.full(len(FEATURES), np.nan)
        for name in UNMEASURED_ON_CROPS:
            j = FEATURES.index(name)
            impute[j] = float(np.nanmedian(objects[:, j]))
        return cls(kind, transform, model, impute)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """``(N,)`` probability of background."""
        if len(X) == 0:
            return np.zeros(0)
        return np.asarray(self.model.predict_proba(self.transform(X))[:, 1], dtype=np.float64)

    def crops(self, crops: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Each training class's rows scored, the unmeasurable columns imputed."""
        out = {}
        for label, X in crops.items():
            filled = np.where(np.isnan(self.impute), X, self.impute)
            out[label] = self(filled)
        return out

    def as_dict(self) -> dict[str, Any]:
        assert self.kind == "logistic"
        return {
            "transform": transform_dict(self.transform),
            "coefficients": self.model.coef_[0].tolist(),
            "intercept": float(self.model.intercept_[0]),
            "crop_imputation": {
                n: float(self.impute[FEATURES.index(n)]) for n in UNMEASURED_ON_CROPS
            },
        }


def lowest_threshold(
    objects: np.ndarray, class_scores: Sequence[dict[str, np.ndarray]], candidates: np.ndarray
) -> float:
    """The lowest of ``candidates`` (ascending) meeting both constraints (inf: none does).

    A region is marked when its score is at least the threshold; ``objects``: the objects'
    scores (their share marked ≤ :data:`MAX_LOST`); ``class_scores``: per model, each
    training class's scores (each class's share marked ≤ :data:`MAX_LOST`).
    """
    ok = _share_at_least(objects, candidates) <= MAX_LOST + 1e-12
    for per_class in class_scores:
        for scores in per_class.values():
            ok &= _share_at_least(scores, candidates) <= MAX_LOST + 1e-12
    hits = np.flatnonzero(ok)
    return float(candidates[hits[0]]) if hits.size else float("inf")


def _share_at_least(scores: np.ndarray, thresholds: np.ndarray) -> np.ndarray:
    """``(T,)``: share of ``scores`` at or above each threshold (0 for no scores)."""
    if scores.size == 0:
        return np.zeros(thresholds.shape)
    s = np.sort(scores)
    return (s.size - np.searchsorted(s, thresholds, side="left")) / s.size


def frontier(side: Side, scores: np.ndarray) -> dict[str, float]:
    """Best score at each objects-lost budget, over every threshold (no per-class check)."""
    role = side.regions.role
    t = np.append(np.unique(scores), np.inf)
    lost = _share_at_least(scores[role == "object"], t)
    bg = _share_at_least(scores[role == "background"], t)
    unl = _share_at_least(scores[role == "unlabelled"], t)
    score = (bg + unl) / 2
    return {str(b): round(float(score[lost <= b + 1e-12].max()), 4) for b in BUDGETS}


def score_of(figures: dict[str, Any]) -> float:
    """The rule's score: mean of mOSD background marked and desk unlabelled marked."""
    return float(np.mean([figures["mosd_background_marked"], figures["desk_unlabelled_marked"]]))


# ---------------------------------------------------------------------------------------------
# the rule


def oof_hand(
    side: Side, sizes: dict[str, np.ndarray], log: LOG
) -> tuple[np.ndarray, list[dict[str, Any]]]:
    marked = np.zeros(len(side.frame), bool)
    chosen = []
    for k in range(FOLDS):
        held = side.fold == k
        rule, _, _ = scenes.select_rule(side.subset(~held).regions, sizes)
        marked[held] = rule.reasons(side.subset(held).regions.geometry) != ""
        chosen.append(scenes.rule_dict(rule))
        log(f"    hand fold {k}: {rule.active()}")
    return marked, chosen


def oof_learned(
    kind: str, side: Side, crops: dict[str, np.ndarray]
) -> tuple[np.ndarray, list[dict[str, np.ndarray]]]:
    scores = np.full(len(side.frame), np.nan)
    per_fold = []
    for k in range(FOLDS):
        held = side.fold == k
        scorer = Scorer.fit(kind, side.subset(~held))
        scores[held] = scorer(side.X[held])
        per_fold.append(scorer.crops(crops))
    return scores, per_fold


def class_shares(per_class: dict[str, np.ndarray], threshold: float) -> dict[str, float]:
    return {c: round(float(np.mean(s >= threshold)), 4) for c, s in per_class.items()}


def second_choice(oof: dict[str, Any]) -> str:
    """The second rule's choice: highest OOF score, ties to the simpler (earlier)."""
    best = max(oof[k]["score"] for k in SECOND_RULE)
    return next(k for k in SECOND_RULE if oof[k]["score"] == best)


def refit_threshold(
    scorer: Scorer, crops: dict[str, np.ndarray], oof_threshold: float
) -> tuple[float, float, dict[str, np.ndarray]]:
    """(threshold, class floor, class scores): the OOF threshold raised for the classes."""
    per_class = scorer.crops(crops)
    everything = np.concatenate([np.unique(s) for s in per_class.values()])
    candidates = np.unique(np.append(everything, [oof_threshold, np.inf]))
    floor = lowest_threshold(np.zeros(0), [per_class], candidates)
    return max(oof_threshold, floor), floor, per_class


def run_rotation(
    name: str, tune: Side, report: Side, sizes: dict[str, np.ndarray],
    crops: dict[str, np.ndarray], log: LOG,
) -> tuple[dict[str, Any], dict[str, Marker]]:  # fmt: skip
    """One filter rotation: OOF on the tuning side, the choice, the refit, the report.

    Returns the figures and each candidate's refitted marker (regions -> marks).
    """
    out: dict[str, Any] = {"name": name, "tuning_regions": len(tune.frame)}
    log(f"{name}: hand rule, {FOLDS} inner folds")
    t0 = time.perf_counter()
    marked, fold_rules = oof_hand(tune, sizes, log)
    oof = {"hand": scenes.filter_figures(tune.regions, marked)}
    oof["hand"]["fold_rules"] = fold_rules
    thresholds: dict[str, float] = {}
    unconstrained: dict[str, float] = {}  # sensitivity: no per-class constraint
    loose_oof: dict[str, Any] = {}
    for kind in LEARNED:
        log(f"{name}: {kind}, {FOLDS} inner folds")
        scores, fold_crops = oof_learned(kind, tune, crops)
        candidates = np.append(np.unique(scores), np.inf)
        objects = scores[tune.regions.role == "object"]
        t = lowest_threshold(objects, fold_crops, candidates)
        thresholds[kind] = t
        unconstrained[kind] = lowest_threshold(objects, [], candidates)
        loose_oof[kind] = scenes.filter_figures(tune.regions, scores >= unconstrained[kind])
        loose_oof[kind]["score"] = round(score_of(loose_oof[kind]), 4)
        oof[kind] = scenes.filter_figures(tune.regions, scores >= t)
        oof[kind]["threshold"] = None if np.isinf(t) else round(t, 6)
        oof[kind]["frontier"] = frontier(tune, scores)
    for fig in oof.values():
        fig["score"] = round(score_of(fig), 4)
    out["oof"] = oof
    chosen = "logistic" if oof["logistic"]["score"] > oof["hand"]["score"] else "hand"
    out["chosen"] = chosen
    out["chosen_second"] = second_choice(oof)
    log(f"{name}: OOF score hand {oof['hand']['score']}, logistic {oof['logistic']['score']}, "
        f"probe {oof['probe']['score']}, trees {oof['trees']['score']}: first rule {chosen}, "
        f"second rule {out['chosen_second']}")  # fmt: skip

    rule, in_sample, _ = scenes.select_rule(tune.regions, sizes)
    refit: dict[str, Any] = {"hand": {"rule": scenes.rule_dict(rule), "tuning": in_sample}}
    report_marks = {"hand": rule.reasons(report.regions.geometry) != ""}
    markers: dict[str, Marker] = {"hand": lambda side: rule.reasons(side.regions.geometry) != ""}
    sensitivity: dict[str, Any] = {}
    for kind in LEARNED:
        scorer = Scorer.fit(kind, tune)
        t, floor, per_class = refit_threshold(scorer, crops, thresholds[kind])
        tuning = scenes.filter_figures(tune.regions, scorer(tune.X) >= t)
        refit[kind] = {
            "threshold": None if np.isinf(t) else round(t, 6),
            "raised_for_classes": bool(floor > thresholds[kind]),
            "tuning": tuning,
            "class_marked": class_shares(per_class, t),
        }
        if kind == "logistic":
            refit[kind]["model"] = scorer.as_dict()
        report_marks[kind] = scorer(report.X) >= t
        markers[kind] = lambda side, scorer=scorer, t=t: scorer(side.X) >= t
        loose = unconstrained[kind]
        sensitivity[kind] = {
            "threshold": None if np.isinf(loose) else round(loose, 6),
            "oof": loose_oof[kind],
            "class_marked": class_shares(per_class, loose),
            "report": scenes.filter_figures(report.regions, scorer(report.X) >= loose),
        }
        sensitivity[kind]["report"]["score"] = round(score_of(sensitivity[kind]["report"]), 4)
    out["refit"] = refit
    out["without_class_constraint"] = sensitivity
    out["report"] = {}
    for kind, marks in report_marks.items():
        fig = scenes.filter_figures(report.regions, marks)
        fig["score"] = round(score_of(fig), 4)
        out["report"][kind] = fig
    out["seconds"] = round(time.perf_counter() - t0, 1)
    return out, markers


# ---------------------------------------------------------------------------------------------
# running


def recognize_all(data: Path, rows: Sequence[Any], work: Path, log: LOG) -> list[scenes.Recognized]:
    """Every frame of ``bench_scenes`` recognized once (every test off)."""
    rotation = scenes.rotations(data)[0]
    log("training one model for its signature settings")
    _, model = scenes.train_model(rows, rotation, work)
    frames = scenes.desk_frames(data) + scenes.mosd_frames(data)
    return scenes.recognize_frames(model, frames, log)


def scene_sets(
    data: Path, rows: Sequence[Any], markers: dict[str, dict[str, Marker]], log: LOG
) -> dict[str, Any]:
    """Found and false label sets of ``bench_scenes``'s rotations under each candidate.

    Each frame is marked by the candidate refitted on the filter rotation that did not tune
    on it (report only; no choice reads these figures).
    """
    modes = ("keep", *CANDIDATES)
    rotations = []
    with tempfile.TemporaryDirectory(prefix="select_background_sets_") as tmp:
        for rotation in scenes.rotations(data):
            log(f"{rotation.name}: label sets")
            _, model = scenes.train_model(rows, rotation, Path(tmp))
            recs = scenes.recognize_frames(model, rotation.frames, lambda _: None)
            entry: dict[str, Any] = {"name": rotation.name}
            for mode in modes:
                marks = [
                    np.zeros(len(r.sets), bool)
                    if mode == "keep"
                    else markers["B" if r.frame.side == "A" else "A"][mode](side_of([r]))
                    for r in recs
                ]
                entry[mode] = scenes.score_rotation(rotation.name, recs, marks)
            rotations.append(entry)
    summary = {
        mode: {
            source: scenes.summary([r[mode] for r in rotations if r["name"].startswith(source)])
            for source in ("desk", "mosd")
        }
        for mode in modes
    }
    return {"rotations": rotations, "summary": summary}


def fit_default(
    recs: Sequence[scenes.Recognized], crops: dict[str, np.ndarray], log: LOG
) -> tuple[dict[str, Any], BackgroundScore]:
    """The ``trees`` score fitted by the rule's procedure on all frames of both sides."""
    every = side_of(recs, fold_of_frames(recs))
    log(f"all frames: trees, {FOLDS} inner folds")
    scores, fold_crops = oof_learned("trees", every, crops)
    objects = scores[every.regions.role == "object"]
    oof_t = lowest_threshold(objects, fold_crops, np.append(np.unique(scores), np.inf))
    scorer = Scorer.fit("trees", every)
    t, floor, per_class = refit_threshold(scorer, crops, oof_t)
    score = BackgroundScore.from_gradient_boosting(scorer.transform, scorer.model, t)
    exported = score.probability(every.X)
    deviation = float(np.max(np.abs(exported - scorer(every.X))))
    assert deviation <= 1e-12, deviation  # the numpy trees are scikit-learn's
    oof = scenes.filter_figures(every.regions, scores >= oof_t)
    oof["score"] = round(score_of(oof), 4)
    tuning = scenes.filter_figures(every.regions, exported >= t)
    tuning["score"] = round(score_of(tuning), 4)
    figures = {
        "frames": len(recs),
        "regions": len(every.frame),
        "oof_threshold": None if np.isinf(oof_t) else round(oof_t, 6),
        "threshold": None if np.isinf(t) else round(t, 6),
        "raised_for_classes": bool(floor > oof_t),
        "oof": oof,
        "in_sample": tuning,
        "class_marked": class_shares(per_class, t),
        "max_deviation_from_sklearn": deviation,
    }
    return figures, score


def run(args: argparse.Namespace, log: LOG) -> dict[str, Any]:
    started = time.perf_counter()
    rows = layout_rows(args.data, "all")
    with tempfile.TemporaryDirectory(prefix="select_background_") as tmp:
        recs = recognize_all(args.data, rows, Path(tmp), log)
        sizes = scenes.training_sizes(rows, Path(tmp))
        signatures = training_signatures(rows, Path(tmp))
    crops = {c: crop_features(s) for c, s in signatures.items()}
    out, markers = [], {}
    for side in ("A", "B"):
        tuning = [r for r in recs if r.frame.side == side]
        reporting = [r for r in recs if r.frame.side != side]
        tune, report = side_of(tuning, fold_of_frames(tuning)), side_of(reporting)
        result, markers[side] = run_rotation(side, tune, report, sizes, crops, log)
        result["tuning_frames"] = len(tuning)
        result["report_frames"] = len(reporting)
        result["fold_regions"] = np.bincount(tune.fold, minlength=FOLDS).tolist()
        out.append(result)
    label_sets = scene_sets(args.data, rows, markers, log)
    default, score = fit_default(recs, crops, log)
    fires = all(r["chosen_second"] == "trees" for r in out)
    default["clause_fired"] = fires
    if fires:
        DEFAULT_SCORE.parent.mkdir(parents=True, exist_ok=True)  # package data, new when it fires
        score.save(DEFAULT_SCORE)
        default["written"] = str(DEFAULT_SCORE)
    return {
        "benchmark": "select_background",
        "date": datetime.date.today().isoformat(),
        "version": rgbd_rbf.__version__,
        "python": platform.python_version(),
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "features": list(FEATURES),
        "folds": FOLDS,
        "max_lost": MAX_LOST,
        "training_rows": {c: len(s) for c, s in signatures.items()},
        "trees_parameters": {**TREES, "random_state": 0},
        "rotations": out,
        "scenes": label_sets,
        "default": default,
        "seconds": round(time.perf_counter() - started, 1),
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
