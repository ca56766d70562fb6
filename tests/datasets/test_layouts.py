from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.datasets import (
    combine_manifests,
    format_split_counts,
    layout_rows,
    load_manifest,
    load_object,
    parse_region,
    sample_path,
    split_counts,
    write_manifest_for_layout,
)
from rgbd_rbf.errors import InputError

# Counts stated in each folder's SOURCE.md.
EXPECTED = {
    "box": 74,
    "cylinder": 80,
    "apple": 405,  # 406 views, apple_1_1_22 has no mask
    "ball": 820,
    "bowl": 580,
    "banana": 100,
    "cap": 23 + 21,  # UW cap_1 clouds + desk_1 cap boxes
    "coffee_mug": 37,
    "soda_can": 34,
    "cereal_box": 1,
}

shared = [pytest.mark.shared, pytest.mark.real]


@pytest.fixture(scope="module")
def benchmark(shared_data: Path):
    return layout_rows(shared_data, "all")


@pytest.mark.shared
@pytest.mark.real
def test_every_labelled_object_is_listed(benchmark):
    counts = Counter(r.label for r in benchmark)
    assert dict(counts) == EXPECTED
    assert all(r.path.is_file() for r in benchmark)


@pytest.mark.shared
@pytest.mark.real
def test_mosd_keeps_its_own_learn_test(benchmark):
    mosd = [r for r in benchmark if r.label in ("box", "cylinder")]
    assert all(r.split == ("train" if r.path.parent.name == "learn" else "test") for r in mosd)
    by_split = split_counts(mosd)
    assert (by_split["box"]["train"], by_split["box"]["test"]) == (38, 36)
    assert (by_split["cylinder"]["train"], by_split["cylinder"]["test"]) == (38, 42)
    assert {r.region for r in mosd} >= {"20-29", "30-39"}
    assert len({r.object for r in mosd}) == len(mosd)  # no identity across frames


@pytest.mark.shared
@pytest.mark.real
def test_uw_turntable_split_by_video(benchmark):
    for label in ("apple", "ball", "bowl", "cap"):
        for row in (r for r in benchmark if r.label == label and r.kind != "rgbd-box"):
            video = int(row.view.split("_")[0])
            assert row.split == {1: "train", 2: "test", 4: "train"}[video]


def frames_by_split(rows, frame_of):
    out = {"train": [], "test": []}
    for row in rows:
        if row.split:
            out[row.split].append(frame_of(row))
    return out


@pytest.mark.shared
@pytest.mark.real
def test_no_neighbour_frames_on_both_sides(benchmark):
    banana = frames_by_split(
        [r for r in benchmark if r.label == "banana"], lambda r: int(r.view.split("_")[1])
    )
    assert min(banana["test"]) - max(banana["train"]) > 5
    assert (len(banana["train"]), len(banana["test"])) == (70, 25)
    desk = frames_by_split(
        [r for r in benchmark if r.kind == "rgbd-box"], lambda r: int(r.view.split("_")[-1])
    )
    # desk_1 keeps every other frame of the sweep: 49 → 55 leaves out 51 and 53
    assert max(desk["train"]) == 49 and min(desk["test"]) == 55
    for label in ("coffee_mug", "soda_can", "cap"):  # every desk class on both sides
        c = split_counts(r for r in benchmark if r.label == label and r.kind == "rgbd-box")
        assert c[label]["train"] > 0 and c[label]["test"] > 0


@pytest.mark.shared
@pytest.mark.real
def test_desk_boxes_are_0_based_inside_the_frame(benchmark, shared_data):
    desk = [r for r in benchmark if r.kind == "rgbd-box"]
    assert all(r.intrinsics == "uw" and r.color is not None for r in desk)
    boxes = [parse_region(r.region) for r in desk]
    assert min(b.left for b in boxes) == 0 and max(b.right for b in boxes) == 640
    assert all(b.bottom <= 480 for b in boxes)
    first = next(r for r in desk if r.view == "desk_1_3")
    assert first.region == "box:256,0,409,48"  # objects_index.csv: 257, 409, 1, 48 (1-based)


@pytest.mark.shared
@pytest.mark.real
def test_extrapolate_and_random_rules(shared_data):
    rows = layout_rows(shared_data, "uw-pcd", split_rule="extrapolate")
    caps = [r for r in rows if r.label == "cap"]
    assert {r.view.split("_")[0] for r in caps if r.split == "test"} == {"4"}
    assert [r.split for r in rows if r.label == "cereal_box"] == ["test"]
    rows = layout_rows(shared_data / "uw-rgbd-object-cv2015", "uw-objects", split_rule="random")
    counts = split_counts(rows)
    assert counts["ball"]["test"] == round(0.38 * 820)
    assert rows == layout_rows(shared_data, "uw-objects", split_rule="random")  # seeded


@pytest.mark.shared
@pytest.mark.real
def test_mosd_frame_object_loads(benchmark):
    row = next(r for r in benchmark if r.path.name == "test33.pcd")
    points, _ = load_object(row)
    assert len(points) >= 879 and np.isfinite(points).all()  # smallest mOSD object: 879


def test_layout_writer_on_the_sample(tmp_path):
    out = tmp_path / "m.csv"
    rows = write_manifest_for_layout(sample_path(), "uw-objects", out)
    manifest = load_manifest(out, strict=True)
    assert len(manifest) == len(rows) == 76  # apple, ball, bowl 21 views, banana 13
    assert not manifest.rows[0].path.is_relative_to(tmp_path)
    assert "../" in out.read_text().splitlines()[1]  # relative to the manifest's folder
    text = format_split_counts(rows)
    assert text.splitlines()[-1].split() == ["all", "56", "20", "0", "76"]
    both = combine_manifests([out, sample_path() / "manifest.csv"], tmp_path / "both.csv")
    assert len(both) == 76 + 88


def test_layout_errors(tmp_path):
    with pytest.raises(InputError, match="layout 'nope': expected one of mosd, uw-objects"):
        layout_rows(tmp_path, "nope")
    with pytest.raises(InputError, match="split rule 'bogus': expected one of default"):
        layout_rows(tmp_path, "mosd", split_rule="bogus")
    with pytest.raises(InputError, match="holds neither learn nor osd-mosd-pcl/learn"):
        layout_rows(tmp_path, "mosd")


@pytest.mark.parametrize(
    "listed",
    ["uw-objects/rgbd-dataset/apple/apple_1/apple_1_1_104_maskcrop.png", "link.png"],
    ids=["mask", "link"],
)
def test_layout_writer_never_writes_over_its_own_data(tmp_path, listed):
    """The library call refuses as the command does: a file the layout reads stays intact."""
    import shutil

    data = tmp_path / "data"
    shutil.copytree(sample_path(), data)
    mask = data / "uw-objects/rgbd-dataset/apple/apple_1/apple_1_1_104_maskcrop.png"
    (data / "link.png").symlink_to(mask)
    before = mask.read_bytes()
    with pytest.raises(InputError, match="is a file the uw-objects layout reads"):
        write_manifest_for_layout(data, "uw-objects", data / listed)
    assert mask.read_bytes() == before
    rows = write_manifest_for_layout(data, "uw-objects", data / "manifest_new.csv")
    assert len(rows) == 76  # a new file next to the data is written
