"""mOSD objects from segmented regions (``regions="segmented"``): matching, rows, reading."""

from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.cli import main
from rgbd_rbf.datasets import (
    BACKGROUND_LABEL,
    SegmentRegion,
    layout_rows,
    load_manifest,
    load_object,
    match_frame,
    match_regions,
    missed_objects,
    parse_region,
    write_manifest,
)
from rgbd_rbf.datasets import cache as cache_module
from rgbd_rbf.datasets.cache import DEFAULT_SETTINGS, cache_key
from rgbd_rbf.datasets.segmented import frame_segmentation, frame_truth, segmented_frame_rows
from rgbd_rbf.errors import InputError

# ------------------------------------------------------------------- matching (exact arrays)


def test_a_region_over_two_objects_is_the_larger_one_and_the_other_is_missed():
    truth = np.array([[2, 2, 2, 3, 3, 0]])
    merged = np.array([[1, 1, 1, 1, 1, 0]])
    m = match_regions(merged, truth)
    assert m.regions.tolist() == [1] and m.region_pixels.tolist() == [5]
    assert m.matched.tolist() == [2]
    assert m.iou.tolist() == [0.6]
    assert m.objects.tolist() == [2, 3] and m.missed.tolist() == [3]


def test_an_object_cut_in_halves_below_0_5_is_missed_and_both_parts_are_background():
    truth = np.array([[4, 4, 4, 4, 4, 0]])
    split = np.array([[1, 1, 2, 2, 2, 3]])
    m = match_regions(split, truth)
    assert m.matched.tolist() == [0, 4, 0]  # region 2: 3/5 of the object, IoU 0.6
    assert m.iou.tolist() == [0.4, 0.6, 0.0]
    assert m.missed.tolist() == [] and m.n_background == 2
    m = match_regions(np.array([[1, 1, 2, 2, 0, 0]]), truth)  # 2/5 and 2/5
    assert m.matched.tolist() == [0, 0] and m.missed.tolist() == [4]


def test_table_pixels_inside_a_region_count_against_its_iou():
    truth = np.array([[2, 2, 0, 0, 0]])
    m = match_regions(np.array([[1, 1, 1, 1, 1]]), truth)
    assert m.iou.tolist() == [0.4] and m.matched.tolist() == [0] and m.missed.tolist() == [2]


def test_an_exact_tie_goes_to_the_lower_region():
    # object 2 cut into two exact halves: IoU 0.5 with both regions; one match only
    m = match_regions(np.array([[1, 1, 2, 2]]), np.array([[2, 2, 2, 2]]))
    assert m.iou.tolist() == [0.5, 0.5]
    assert m.matched.tolist() == [2, 0] and m.missed.tolist() == []
    # a region of two objects of exactly half its size: the lower object
    m = match_regions(np.array([[1, 1, 1, 1]]), np.array([[3, 3, 2, 2]]))
    assert m.matched.tolist() == [2] and m.missed.tolist() == [3]


def test_no_region_and_no_object():
    m = match_regions(np.zeros((2, 2), int), np.zeros((2, 2), int))
    assert m.regions.size == m.objects.size == m.missed.size == 0
    m = match_regions(np.zeros((1, 2), int), np.array([[5, 0]]))
    assert m.missed.tolist() == [5] and m.n_background == 0


@pytest.mark.parametrize(
    ("labels", "truth", "kw", "message"),
    [
        (np.zeros((2, 2)), np.zeros((2, 2), int), {}, r"labels must be a \(H, W\) integer"),
        (np.zeros((2, 2), int), np.zeros(4, int), {}, r"truth must be a \(H, W\) integer"),
        (np.zeros((2, 2), int), np.zeros((2, 3), int), {}, "must have the same shape"),
        (-np.ones((2, 2), int), np.zeros((2, 2), int), {}, "labels must be >= 0"),
        (np.zeros((2, 2), int), np.zeros((2, 2), int), {"min_iou": 0.3}, r"min_iou must be in"),
    ],
)
def test_bad_arrays_are_refused(labels, truth, kw, message):
    with pytest.raises(InputError, match=message):
        match_regions(labels, truth, **kw)


# ------------------------------------------------------------------------- region syntax


def test_segment_region_cells():
    assert parse_region("segment:3,1523") == SegmentRegion(3, 1523)
    assert str(parse_region(" segment:12,40 ")) == "segment:12,40"
    with pytest.raises(InputError, match=r"expected segment:region,pixels with two integers"):
        parse_region("segment:3")
    with pytest.raises(InputError, match=r"must be >= 1"):
        parse_region("segment:0,10")


# ----------------------------------------------------------------------------- real frames

MOSD = "osd-mosd-pcl"


@pytest.fixture(scope="module")
def learn0(shared_data: Path) -> Path:
    return shared_data / MOSD / "learn" / "learn0.pcd"


@pytest.mark.shared
@pytest.mark.real
def test_a_real_frame_gives_one_row_per_region_with_the_ground_truth_object_id(learn0):
    labels = frame_segmentation(learn0)
    truth = frame_truth(learn0)
    rows = segmented_frame_rows(learn0, "box", "train")
    regions = np.unique(labels[labels > 0])
    assert len(rows) == regions.size
    match = match_frame(learn0)
    assert sorted(match.objects.tolist()) == sorted(np.unique(truth[truth > 0]).tolist())
    for row, region in zip(rows, regions, strict=True):
        cell = parse_region(row.region)
        assert cell == SegmentRegion(int(region), int(np.sum(labels == region)))
        points, colors = load_object(row)
        assert len(points) == len(colors) == cell.pixels  # every region pixel has a point
        if row.label == "box":
            k = int(row.object.split("#")[1])
            inside = truth[labels == region]
            union = np.sum((labels == region) | (truth == k))
            assert np.sum(inside == k) / union >= 0.5
        else:
            assert row.label == BACKGROUND_LABEL and row.split == ""


@pytest.mark.shared
@pytest.mark.real
def test_a_region_whose_size_changed_is_refused(learn0):
    row = segmented_frame_rows(learn0, "box", "train")[0]
    cell = parse_region(row.region)
    stale = replace(row, region=str(SegmentRegion(cell.label, cell.pixels + 1)))
    with pytest.raises(InputError, match=r"learn0.pcd: region .*segmentation changed"):
        load_object(stale)


@pytest.mark.shared
@pytest.mark.real
def test_the_cache_key_of_a_region_follows_the_segmentation(learn0, monkeypatch):
    row = segmented_frame_rows(learn0, "box", "train")[0]
    before = cache_key(row, DEFAULT_SETTINGS, learn0.parent)
    monkeypatch.setattr(cache_module, "segmentation_digest", lambda path: "another")
    assert cache_key(row, DEFAULT_SETTINGS, learn0.parent) != before


@pytest.fixture(scope="module")
def segmented(shared_data: Path):
    return layout_rows(shared_data, "mosd", regions="segmented")


@pytest.mark.shared
@pytest.mark.real
def test_every_ground_truth_object_is_either_one_segmented_row_or_missed(shared_data, segmented):
    truth = layout_rows(shared_data, "mosd")
    missed = missed_objects(shared_data)
    objects = [r for r in segmented if r.label != BACKGROUND_LABEL]
    ids = Counter(r.object for r in objects)
    assert max(ids.values()) == 1  # one signature per object
    assert set(ids) | {r.object for r in missed} == {r.object for r in truth}
    assert not set(ids) & {r.object for r in missed}
    by_id = {r.object: r for r in truth}
    for row in objects:  # the class and split the dataset gives the object
        assert (row.label, row.split, row.view) == (
            by_id[row.object].label,
            by_id[row.object].split,
            by_id[row.object].view,
        )
    assert {r.region for r in missed} <= {r.region for r in truth}


@pytest.mark.shared
@pytest.mark.real
def test_background_regions_are_never_trained(segmented):
    background = [r for r in segmented if r.label == BACKGROUND_LABEL]
    assert background  # the default segmentation leaves some (table edges, clutter)
    assert {r.split for r in background} <= {"test", ""}
    assert all(r.split == ("test" if r.view.startswith("test") else "") for r in background)
    assert len({r.object for r in background}) == len(background)


@pytest.mark.shared
@pytest.mark.real
def test_the_random_rule_never_trains_background(shared_data, segmented):
    rows = layout_rows(shared_data, "mosd", regions="segmented", split_rule="random")
    assert [r.object for r in rows] == [r.object for r in segmented]
    assert {r.split for r in rows if r.label == BACKGROUND_LABEL} == {"test"}
    assert {r.split for r in rows if r.label != BACKGROUND_LABEL} == {"train", "test"}


@pytest.mark.shared
@pytest.mark.real
def test_segmented_manifest_round_trips_and_the_cli_says_what_was_missed(
    shared_data, segmented, tmp_path, capsys
):
    out = tmp_path / "seg.csv"
    write_manifest(segmented, out)
    assert [r.region for r in load_manifest(out, strict=True).rows] == [r.region for r in segmented]
    cli_out = tmp_path / "cli.csv"
    args = ["manifest", str(shared_data), "--layout", "mosd", "--regions", "segmented"]
    assert main([*args, "-o", str(cli_out)]) == 0
    text = capsys.readouterr().out
    n_missed = len(missed_objects(shared_data))
    assert f"{n_missed} ground-truth objects matched by no region" in text
    assert cli_out.read_text() == out.read_text()


def test_unknown_region_source_is_refused(tmp_path):
    with pytest.raises(InputError, match=r"regions 'masks': expected one of ground-truth"):
        layout_rows(tmp_path, "mosd", regions="masks")
