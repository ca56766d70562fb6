"""Real cluttered scenes with ground truth: frames, region roles, scoring, the background grid.

What the scene benchmarks share (``benchmarks/bench_scenes.py`` states the protocol and the
background rule; ``benchmarks/select_background.py`` compares a learned score with it):

- the frames: the UW desk_1 sweep and its labelled boxes (`desk_frames`), the organized mOSD
  frames and their per-pixel objects (`mosd_frames`), each on one side of the two filter
  rotations ``A`` / ``B``; the rotations that test them (`rotations`) with a model trained
  by ``rgbd-rbf train`` without them (`train_model`);
- every region of a frame recognized with its geometry and role — object, part, unlabelled,
  background (`recognize_frames`, `Recognized`) — and the regions of many frames stacked
  (`Regions`), with the background selection's figures (`filter_figures`);
- labelled objects found and false label sets per rotation (`score_rotation`, `summary`);
- the hand-set background tests' grid (:data:`GRID`) and its selection within a budget of
  objects lost (`select_rule`, `class_marked`, `rule_dict`, `training_sizes`).

Examples
--------
>>> from rgbd_rbf.evaluation.scenes import GRID, MAX_LOST
>>> list(GRID)[:3], MAX_LOST
(['max_depth', 'max_extent', 'min_height'], 0.02)
"""

from rgbd_rbf.evaluation.scenes._frames import (
    PROBE_LABELS,
    desk_frames,
    mosd_frames,
    rotations,
    train_model,
)
from rgbd_rbf.evaluation.scenes._grid import (
    GRID,
    MAX_LOST,
    class_marked,
    rule_dict,
    select_rule,
    training_sizes,
)
from rgbd_rbf.evaluation.scenes._regions import (
    Recognized,
    Regions,
    filter_figures,
    recognize_frames,
)
from rgbd_rbf.evaluation.scenes._scoring import score_rotation, summary

__all__ = [
    "GRID",
    "MAX_LOST",
    "PROBE_LABELS",
    "Recognized",
    "Regions",
    "class_marked",
    "desk_frames",
    "filter_figures",
    "mosd_frames",
    "recognize_frames",
    "rotations",
    "rule_dict",
    "score_rotation",
    "select_rule",
    "summary",
    "train_model",
    "training_sizes",
]
