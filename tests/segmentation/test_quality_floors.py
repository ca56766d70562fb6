"""Quality floors of the default segmentation on every organized mOSD frame, per scene kind.

The default `rgbd_rbf.segment` (supports out, convexity regions) on the 82 organized mOSD
frames of ``../shared/data/osd-mosd-pcl``: per scene kind, the objects whose best region
reaches IoU ≥ 0.8 (the benchmark's measure, ``benchmarks/bench_clutter.py``) must not fall
below the counts the package gives today, so that a change that loses an object fails here.
The floors are today's figures, not targets; raise them when the segmentation improves.
"""

import csv

import numpy as np
import pytest

from rgbd_rbf import read_pcd, segment
from rgbd_rbf.evaluation.segmentation import segmentation_quality

#: scene kind → (objects, objects at IoU ≥ 0.8 with the defaults of 2026-12-20)
FLOORS = {
    "boxes": (74, 71),
    "stacked_boxes": (20, 18),
    "occluded_objects": (16, 15),
    "cylindric_objects": (80, 59),
    "mixed": (39, 34),
    "complex": (44, 30),
}


@pytest.fixture(scope="module")
def matched_per_kind(shared_data):
    root = shared_data / "osd-mosd-pcl"
    rows = []
    for index in sorted(root.glob("frames_index*.csv")):
        with index.open() as fh:
            rows.extend(csv.DictReader(fh))
    found: dict[str, list[int]] = {kind: [0, 0] for kind in FLOORS}
    for row in rows:
        cloud = read_pcd(root / row["file"])
        label = np.asarray(cloud.fields["label"]).astype(np.int64).reshape(cloud.xyz.shape[:2])
        truth = np.where(label >= 20, label // 10, 0)
        quality = segmentation_quality(segment(cloud).labels, truth)
        found[row["osd_category"]][0] += quality.n_objects
        found[row["osd_category"]][1] += quality.matched(0.8)
    return found


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("kind", sorted(FLOORS))
def test_default_segmentation_keeps_its_objects_per_scene_kind(matched_per_kind, kind):
    objects, floor = FLOORS[kind]
    assert matched_per_kind[kind][0] == objects  # the same frames as when the floor was set
    assert matched_per_kind[kind][1] >= floor, (kind, matched_per_kind[kind], floor)
