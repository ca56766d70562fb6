"""Which pixels of a labelled box are its object: the rule that picks the box rows' crops.

Run from the repository root (real captures in ../shared/data)::

    nice .venv/bin/python benchmarks/select_box_crops.py [--data ../shared/data]
        [--out benchmarks/select_box_crops.json]

The UW Scenes desk_1 frames label each object with a box (``box:`` rows of the
``uw-scenes-v1`` layout, 92 rows); a box row's training view is some of the pixels inside the
box. Until now (``largest``): the frame's dominant plane removed, the box's pixels segmented at
depth gaps, the largest region. Where that region runs out of the box's object into what lies
behind it, the training view is not the object: the ``soda_can_6`` view of frame 59 is 0.50 m
long (the can, cut by the frame's right border, joined to the desk behind it), and
``coffee_mug_5``'s views of frames 59–71 are 0.28–0.34 m. That was seen on the ``largest``
crops (their geometry only, no result of any model) before this rule was written.

Candidates (committed with this rule, before its run)
-----------------------------------------------------
``largest``
    As above (the reader until this rule's run: :func:`~rgbd_rbf.segmentation.remove_support_plane`
    with a 0.015 m band, nothing removed below it, then the largest depth-gap region; written
    out here so that the script gives the same figures after the package's reader moved).
``planes``
    The same, but the supports removed are every support surface of the frame, as the
    default pipeline removes them (:func:`rgbd_rbf.segmentation.remove_support_planes`,
    default parameters) instead of the dominant plane alone.
``segmented``
    The frame's default segmentation (:func:`rgbd_rbf.segment`, default parameters: what the
    recognizer sees at run time); the region with the most pixels inside the box; its pixels
    inside the box.

The rule (only the box rows' own geometry; no model is trained, no label set is looked at)
---------------------------------------------------------------------------------------------
A crop is *implausible* when the diagonal of its points' PCA-aligned extent (the signature's
box, metres) is above ``1.4`` × the box's own diagonal at the crop's median depth
(``width·z/fx``, ``height·z/fy``, the UW camera): an object seen whole inside a tight box is
no deeper than it is wide, so its 3-D diagonal is at most about √3/√2 ≈ 1.22 of the box's
(1.4 leaves room for depth noise and a box drawn a little loose). A crop with no point is
*empty*. The candidate with the fewest implausible plus empty rows is chosen; ties go to the
earlier in the list above (``largest`` first: nothing changes without a gain).

Also written, not read by the choice: per candidate and row, the pixels, the median depth,
the extent diagonal and its ratio to the box's, and the pixel overlap (IoU) with the
``largest`` crop.

What the choice changes, and what it does not: the chosen reader becomes the package's
``box:`` reader (`rgbd_rbf.datasets`). That changes every model trained on the ``all``
layout, so every benchmark that trains one (``shift_protocol``, ``bench_scenes``,
``select_background``) is rerun after it, to report; none of their figures enters this rule.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rgbd_rbf import read_frame, segment
from rgbd_rbf.datasets import layout_rows, parse_region
from rgbd_rbf.datasets.samples import largest_region_in_box, row_intrinsics
from rgbd_rbf.geometry import backproject
from rgbd_rbf.segmentation import remove_support_plane, remove_support_planes

CANDIDATES = ("largest", "planes", "segmented")
MAX_RATIO = 1.4


def _frame(row):  # (xyz (H, W, 3) float32, colour (H, W, 3) uint8, the Frame)
    frame = read_frame(
        row.path, row.color, row_intrinsics(row), depth_encoding=row.depth_encoding or "mm"
    )
    return backproject(frame.depth, frame.intrinsics), frame.color, frame


def _crop_masks(row, cache) -> dict[str, np.ndarray]:
    box = parse_region(row.region)
    key = str(row.path)
    if key not in cache:
        xyz, colour, frame = _frame(row)
        planes = remove_support_planes(xyz).valid
        dominant, _ = remove_support_plane(xyz, distance=0.015, remove_below=False)
        cache.clear()
        cache[key] = (xyz, colour, planes, dominant, np.asarray(segment(frame).labels))
    xyz, colour, planes, dominant, labels = cache[key]
    rows, cols = box.slices
    masks = {}
    masks["largest"] = xyz[largest_region_in_box(xyz, dominant, box)].astype(np.float64)
    masks["planes"] = xyz[largest_region_in_box(xyz, planes, box)].astype(np.float64)
    inside = np.zeros(labels.shape, dtype=bool)
    inside[rows, cols] = True
    counts = np.bincount(labels[inside].ravel(), minlength=1)
    counts[0] = 0
    chosen = np.zeros(labels.shape, dtype=bool)
    if counts.max() > 0:
        chosen = inside & (labels == counts.argmax())
    masks["segmented"] = xyz[chosen].astype(np.float64)
    return masks


def _extent_diagonal(points: np.ndarray) -> float:
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    return float(np.linalg.norm(np.ptp(centred @ axes.T, axis=0)))


def _row_figures(row, points: np.ndarray, reference: np.ndarray) -> dict:
    if len(points) == 0:
        return {"pixels": 0, "empty": True, "implausible": False}
    box = parse_region(row.region)
    intrinsics = row_intrinsics(row)
    depth = float(np.median(points[:, 2]))
    box_diagonal = float(
        np.hypot(
            (box.right - box.left) * depth / intrinsics.fx,
            (box.bottom - box.top) * depth / intrinsics.fy,
        )
    )
    diagonal = _extent_diagonal(points)
    ours = {tuple(p) for p in np.round(points, 6)}
    theirs = {tuple(p) for p in np.round(reference, 6)}
    union = len(ours | theirs)
    return {
        "pixels": len(points),
        "empty": False,
        "median_depth_m": round(depth, 4),
        "diagonal_m": round(diagonal, 4),
        "box_diagonal_m": round(box_diagonal, 4),
        "ratio": round(diagonal / box_diagonal, 4),
        "implausible": bool(diagonal > MAX_RATIO * box_diagonal),
        "iou_with_largest": round(len(ours & theirs) / union, 4) if union else 0.0,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_box_crops.json"))
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = [r for r in layout_rows(args.data, "uw-scenes-v1") if r.region.startswith("box:")]
    cache: dict = {}
    per_row = []
    for row in rows:
        masks = _crop_masks(row, cache)
        per_row.append(
            {
                "frame": row.path.name,
                "label": row.label,
                "object": row.object,
                "region": row.region,
                **{c: _row_figures(row, masks[c], masks["largest"]) for c in CANDIDATES},
            }
        )
    summary = {}
    for c in CANDIDATES:
        implausible = sum(r[c]["implausible"] for r in per_row)
        empty = sum(r[c]["empty"] for r in per_row)
        summary[c] = {"implausible": implausible, "empty": empty, "score": implausible + empty}
    chosen = min(CANDIDATES, key=lambda c: (summary[c]["score"], CANDIDATES.index(c)))
    result = {
        "what": __doc__.splitlines()[0],
        "date": time.strftime("%Y-%m-%d"),
        "rule": {"max_ratio": MAX_RATIO, "candidates": list(CANDIDATES)},
        "rows": len(per_row),
        "summary": summary,
        "chosen": chosen,
        "seconds": round(time.perf_counter() - start, 1),
        "per_row": per_row,
    }
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    for c in CANDIDATES:
        print(c, summary[c])
    print("chosen:", chosen)
    return 0


if __name__ == "__main__":
    sys.exit(main())
