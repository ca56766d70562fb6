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
and their neighbours. Frames are recognized by `rgbd_rbf.pipeline.FrameRecognizer` with the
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

Figures per rotation, their mean and the worst rotation. Speed is not measured here.
"""

from __future__ import annotations

import argparse
import csv
import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.io

import rgbd_rbf
from rgbd_rbf.datasets import ManifestRow, layout_rows, match_regions, write_manifest
from rgbd_rbf.io import read_frame, read_pcd
from rgbd_rbf.persistence import load_predictor_and_metadata
from rgbd_rbf.pipeline import FrameRecognizer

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
PROBE_LABELS = ("cereal_box",)  # one view: a class no model can learn
CLASSLESS = ("occluded_objects", "mixed", "complex")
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
    """One report frame: where it is, its kind and its ground truth."""

    name: str
    kind: str  # desk, or the mOSD scene category
    path: Path
    color: Path | None = None
    number: int = 0  # desk frame number
    split: str = ""  # mOSD learn/test
    label: str = ""  # the class of every object of a classed mOSD frame
    boxes: tuple[Box, ...] = field(default=())


def desk_frames(data: Path) -> list[SceneFrame]:
    """The 49 desk_1 frames shipped, in order, with their boxes from ``desk_1.mat``."""
    root = data / DESK / DESK_FRAMES
    cells = scipy.io.loadmat(root.parent / "desk_1.mat", squeeze_me=True, struct_as_record=False)[
        "bboxes"
    ]
    frames = []
    for number in range(1, len(cells) + 1):
        depth = root / f"desk_1_{number}_depth.png"
        if not depth.is_file():
            continue  # the folder ships the odd frames
        cell = cells[number - 1]
        structs = [] if isinstance(cell, np.ndarray) and cell.size == 0 else np.atleast_1d(cell)
        boxes = tuple(
            Box(str(s.category), int(s.top) - 1, int(s.bottom), int(s.left) - 1, int(s.right))
            for s in structs
        )
        frames.append(
            SceneFrame(
                f"desk_1_{number}", "desk", depth, depth.with_name(f"desk_1_{number}.png"),
                number=number, boxes=boxes,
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
    return sorted(frames, key=lambda f: (f.split, f.number))


def load_frame(frame: SceneFrame) -> Any:
    if frame.kind == "desk":
        return read_frame(frame.path, frame.color, "uw", depth_encoding="mm")
    return read_pcd(frame.path)


def mosd_truth(cloud: Any) -> np.ndarray:
    """``(H, W) int64``: the ground-truth object of every pixel of an mOSD cloud, 0 = none."""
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


def train_model(rows: Sequence[ManifestRow], rotation: SceneRotation, work: Path) -> Path:
    """Write the rotation's manifest and train it with ``rgbd-rbf train`` (its defaults)."""
    chosen = [
        replace(r, split="train" if rotation.train(r) and r.label not in PROBE_LABELS else "")
        for r in rows
    ]
    slug = rotation.name.replace(":", "_").replace(">", "-")
    manifest, model = work / f"{slug}.csv", work / f"{slug}.npz"
    write_manifest(chosen, manifest)
    command = [sys.executable, "-m", "rgbd_rbf", "train", str(manifest), "-o", str(model), "-q"]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return model


# ---------------------------------------------------------------------------------------------
# scoring


@dataclass
class Tally:
    """Counts of one rotation (or one group of its frames)."""

    frames: int = 0
    regions: int = 0
    objects: int = 0  # labelled objects that could be found (a classed object)
    found: int = 0
    unclassed: int = 0  # objects of classless mOSD scenes
    missed: int = 0  # labelled objects with no region (segmentation)
    false: Counter[str] = field(default_factory=Counter)

    def add(self, other: Tally) -> None:
        self.frames += other.frames
        self.regions += other.regions
        self.objects += other.objects
        self.found += other.found
        self.unclassed += other.unclassed
        self.missed += other.missed
        self.false.update(other.false)

    def figures(self) -> dict[str, Any]:
        false = sum(self.false.values())
        return {
            "frames": self.frames,
            "regions_per_frame": _ratio(self.regions, self.frames),
            "objects": self.objects,
            "found": self.found,
            "found_share": _ratio(self.found, self.objects),
            "missed_by_segmentation": self.missed,
            "unclassed_objects": self.unclassed,
            "false_sets": false,
            "false_per_frame": _ratio(false, self.frames),
            "false_kinds": dict(sorted(self.false.items())),
        }


def _ratio(a: float, b: float) -> float | None:
    return None if b == 0 else round(a / b, 4)


def desk_tally(labels: np.ndarray, sets: Sequence[tuple[str, ...]], boxes: Iterable[Box]) -> Tally:
    """Score one desk frame (see Scoring in the module docstring)."""
    boxes = list(boxes)
    n = len(sets)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    inside = np.zeros((n, len(boxes)), np.int64)
    for j, b in enumerate(boxes):
        inside[:, j] = np.bincount(
            labels[b.top : b.bottom, b.left : b.right].ravel(), minlength=n + 1
        )[1:]
    owner = np.full(n, -1)
    if boxes:
        best = inside.argmax(axis=1)
        held = inside[np.arange(n), best]
        owner = np.where(2 * held >= np.maximum(sizes, 1), best, -1)
    tally = Tally(frames=1, regions=n, objects=len(boxes))
    main = {}
    for j, b in enumerate(boxes):
        mine = np.flatnonzero(owner == j)
        if mine.size == 0:
            tally.missed += 1
            continue
        main[j] = int(mine[np.argmax(inside[mine, j])])
        tally.found += b.label in sets[main[j]]
    for r, labels_r in enumerate(sets):
        if not labels_r:
            continue
        j = int(owner[r])
        if j < 0:
            tally.false["background"] += 1
        elif boxes[j].label not in labels_r:
            tally.false["wrong" if main.get(j) == r else "part"] += 1
    return tally


def mosd_tally(
    labels: np.ndarray,
    sets: Sequence[tuple[str, ...]],
    truth: np.ndarray,
    label: str,
) -> Tally:
    """Score one mOSD frame (see Scoring in the module docstring)."""
    match = match_regions(labels, truth)
    n = len(sets)
    tally = Tally(frames=1, regions=n)
    n_objects = match.objects.size
    if label:
        tally.objects = n_objects
        tally.missed = match.missed.size
    else:
        tally.unclassed = n_objects
    on_objects = np.bincount(labels.ravel(), weights=(truth > 0).ravel(), minlength=n + 1)[1:]
    for r, (obj, labels_r) in enumerate(zip(match.matched, sets, strict=True)):
        if obj and label:
            tally.found += label in labels_r
        if not labels_r:
            continue
        if not obj:
            fragment = 2 * on_objects[r] >= match.region_pixels[r]
            tally.false["fragment" if fragment else "support"] += 1
        elif label and label not in labels_r:
            tally.false["wrong"] += 1
    return tally


# ---------------------------------------------------------------------------------------------
# running


def recognize_frames(
    model_path: Path, frames: Sequence[SceneFrame], log: LOG
) -> list[tuple[SceneFrame, np.ndarray, list[tuple[str, ...]]]]:
    """Recognize every frame with the model file's settings; (frame, labels, sets) each."""
    model, metadata = load_predictor_and_metadata(model_path)
    features = metadata.get("features", {})
    settings = {k: features[k] for k in ("units", "colour") if k in features}
    recognizer = FrameRecognizer(model, **settings)
    out = []
    for frame in frames:
        objects = recognizer(load_frame(frame))
        assert recognizer.labels is not None
        out.append((frame, recognizer.labels.copy(), [o.label_set for o in objects]))
        log(f"  {frame.name}: {len(objects)} regions")
    return out


def score(frame: SceneFrame, labels: np.ndarray, sets: Sequence[tuple[str, ...]]) -> Tally:
    if frame.kind == "desk":
        return desk_tally(labels, sets, frame.boxes)
    cloud = read_pcd(frame.path)
    return mosd_tally(labels, sets, mosd_truth(cloud), frame.label)


def group_of(frame: SceneFrame) -> str:
    return frame.kind


def run_rotation(rotation: SceneRotation, rows: Sequence[ManifestRow], work: Path, log: LOG) -> Any:
    log(f"{rotation.name}: training")
    model = train_model(rows, rotation, work)
    total, groups = Tally(), {}
    for frame, labels, sets in recognize_frames(model, rotation.frames, log):
        tally = score(frame, labels, sets)
        total.add(tally)
        groups.setdefault(group_of(frame), Tally()).add(tally)
    return {
        "name": rotation.name,
        "frames": [f.name for f in rotation.frames],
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


def run(args: argparse.Namespace, log: LOG) -> dict[str, Any]:
    rows = layout_rows(args.data, "all")
    chosen = [r for r in rotations(args.data) if not args.only or r.name in args.only]
    with tempfile.TemporaryDirectory(prefix="bench_scenes_") as tmp:
        results = [run_rotation(r, rows, Path(tmp), log) for r in chosen]
    desk = [r for r in results if r["name"].startswith("desk:")]
    mosd = [r for r in results if r["name"].startswith("mosd:")]
    return {
        "benchmark": "bench_scenes",
        "date": datetime.date.today().isoformat(),
        "version": rgbd_rbf.__version__,
        "python": platform.python_version(),
        "load_average": [round(v, 2) for v in os.getloadavg()],
        "model": "rgbd-rbf train, default preset",
        "segmentation": "default (convexity)",
        "rotations": results,
        "summary": {
            "desk": summary(desk) if desk else None,
            "mosd": summary(mosd) if mosd else None,
        },
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--only", nargs="*", help="run only these rotations (by name)")
    args = parser.parse_args()
    result = run(args, lambda text: print(text, file=sys.stderr, flush=True))
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
