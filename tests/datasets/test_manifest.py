from pathlib import Path

import pytest

from rgbd_rbf.datasets import (
    BoxRegion,
    LabelRegion,
    ManifestRow,
    load_manifest,
    load_sample_manifest,
    parse_region,
    sample_path,
    select_split,
    write_manifest,
)
from rgbd_rbf.datasets.manifest import path_kind
from rgbd_rbf.errors import InputError

CROP = "apple_1_1_100_crop.png"


@pytest.fixture
def uw_dir(test_data: Path) -> Path:
    return test_data / "uw"


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    ("spec", "expected"),
    [
        ("", None),
        ("20-29", LabelRegion(tuple(range(20, 30)))),
        ("20;21", LabelRegion((20, 21))),
        (" 40 ; 20-21 ", LabelRegion((20, 21, 40))),
        ("box:1,2,3,4", BoxRegion(1, 2, 3, 4)),
        ("BOX: 0, 0, 480, 640", BoxRegion(0, 0, 480, 640)),
    ],
)
def test_parse_region(spec, expected):
    assert parse_region(spec) == expected


@pytest.mark.parametrize(
    ("spec", "match"),
    [
        ("20-", "expected label values"),
        ("a;b", "expected label values"),
        ("29-20", "is empty"),
        ("box:1,2,3", "four integers"),
        ("box:5,0,5,10", "top < bottom"),
        ("box:-1,0,5,10", "0 <= top"),
    ],
)
def test_parse_region_rejects(spec, match):
    with pytest.raises(InputError, match=match):
        parse_region(spec)


def test_box_region_round_trips_through_str():
    box = BoxRegion(3, 4, 10, 20)
    assert parse_region(str(box)) == box
    assert box.slices == (slice(3, 10), slice(4, 20))


def test_path_kinds():
    assert path_kind(Path("a_crop.png"), None) == "uw-crop"
    assert path_kind(Path("a.ply"), None) == "object"
    assert path_kind(Path("a.pcd"), LabelRegion((20,))) == "labelled-frame"
    assert path_kind(Path("a.pcd"), BoxRegion(0, 0, 1, 1)) == "cloud-box"
    assert path_kind(Path("a_depth.png"), BoxRegion(0, 0, 1, 1)) == "rgbd-box"


@pytest.mark.parametrize(
    ("name", "region", "match"),
    [
        ("a_depth.png", None, "needs a region 'box:"),
        ("a_depth.png", LabelRegion((20,)), "needs a region 'box:"),
        ("a_crop.png", LabelRegion((20,)), "region must be empty"),
        ("a.xyz", None, "unknown kind of file"),
    ],
)
def test_path_kind_rejects(name, region, match):
    with pytest.raises(InputError, match=match):
        path_kind(Path(name), region)


def test_sample_manifest_reads_every_row():
    manifest = load_sample_manifest()
    assert manifest.report.n_skipped == 0
    assert len(manifest) == manifest.report.n_rows == 88
    kinds = {row.kind for row in manifest}
    assert kinds == {"uw-crop", "rgbd-box"}
    assert all(row.path.is_absolute() and row.path.is_file() for row in manifest)
    box_rows = [r for r in manifest if r.kind == "rgbd-box"]
    assert all(r.color is not None and r.color.is_file() for r in box_rows)
    assert manifest.rows[0].line == 2


def test_relative_paths_are_relative_to_the_manifest(tmp_path, uw_dir, monkeypatch):
    sub = tmp_path / "a" / "b"
    sub.mkdir(parents=True)
    (tmp_path / "data").mkdir()
    for name in ("_crop.png", "_depthcrop.png", "_maskcrop.png", "_loc.txt"):
        src = uw_dir / CROP.replace("_crop.png", name)
        (tmp_path / "data" / src.name).write_bytes(src.read_bytes())
    write(sub / "m.csv", f"path,label\n../../data/{CROP},apple\n")
    monkeypatch.chdir(uw_dir)  # the current folder does not matter
    row = load_manifest(sub / "m.csv", strict=True).rows[0]
    assert row.path.resolve() == (tmp_path / "data" / CROP).resolve()


BAD = """path,label,region
{crop},apple,
missing_crop.png,apple,
{crop},apple,20-
{crop},,
{pcd},cap,20-29
"""


def bad_manifest(tmp_path: Path, uw_dir: Path, test_data: Path) -> Path:
    text = BAD.format(crop=uw_dir / CROP, pcd=test_data / "pcd" / "cap_1_2_61.pcd")
    return write(tmp_path / "bad.csv", text)


def test_bad_rows_are_skipped_and_counted_with_line_numbers(tmp_path, uw_dir, test_data):
    manifest = load_manifest(bad_manifest(tmp_path, uw_dir, test_data))
    assert [r.line for r in manifest.rows] == [2, 6]
    report = manifest.report
    assert (report.n_rows, report.n_ok, report.n_skipped) == (5, 2, 3)
    lines = {p.line: p.message for p in report.problems}
    assert "not found" in lines[3]
    assert "expected label values" in lines[4]
    assert "empty 'label'" in lines[5]
    assert "line 3: " in str(report)


def test_strict_makes_the_first_bad_row_fatal(tmp_path, uw_dir, test_data):
    path = bad_manifest(tmp_path, uw_dir, test_data)
    with pytest.raises(InputError, match=r"bad\.csv: line 3: file .*missing_crop\.png not found"):
        load_manifest(path, strict=True)


def test_missing_crop_sibling_is_a_bad_row(tmp_path, uw_dir):
    crop = tmp_path / CROP
    crop.write_bytes((uw_dir / CROP).read_bytes())
    path = write(tmp_path / "m.csv", f"path,label\n{crop},apple\n")
    with pytest.raises(InputError, match=r"line 2: .*sibling apple_1_1_100_depthcrop\.png"):
        load_manifest(path, strict=True)


def test_missing_manifest_and_bad_header(tmp_path):
    with pytest.raises(InputError, match=r"manifest .*nope\.csv not found"):
        load_manifest(tmp_path / "nope.csv")
    path = write(tmp_path / "h.csv", "file,class\nx,y\n")
    with pytest.raises(InputError, match="line 1: expected a header with columns 'path,label'"):
        load_manifest(path)


def test_a_nul_byte_is_refused_on_every_python(tmp_path):
    path = tmp_path / "nul.csv"
    path.write_bytes(b"path,label\nk.pcd,milk\n\x00x.pcd,cup\n")
    with pytest.raises(InputError, match=r"nul\.csv: line 3: holds a NUL byte, not CSV text"):
        load_manifest(path)


def test_a_field_over_the_csv_limit_is_an_input_error(tmp_path):
    path = write(tmp_path / "long.csv", "path,label\n" + "x" * 200_000 + ",cup\n")
    with pytest.raises(InputError, match=r"long\.csv: line \d+: not valid CSV \(field larger"):
        load_manifest(path)


def test_bad_options_are_bad_rows(tmp_path, test_data):
    pcd = test_data / "pcd" / "cap_1_2_61.pcd"
    text = f"path,label,coords,intrinsics,depth_encoding\n{pcd},cap,up,,\n{pcd},cap,,foo,\n"
    text += f"{pcd},cap,,,weird\n"
    report = load_manifest(write(tmp_path / "m.csv", text)).report
    messages = [p.message for p in report.problems]
    assert "expected 'camera' or 'uw'" in messages[0]
    assert "expected a preset (kinect_v1, uw) or an existing JSON file" in messages[1]
    assert "depth_encoding 'weird'" in messages[2]


def test_depth_frame_colour_by_sibling_name_or_column(tmp_path):
    desk = sample_path() / "uw-scenes-v1" / "rgbd-dataset" / "desk" / "desk_1"
    depth = desk / "desk_1_25_depth.png"
    text = f'path,label,region\n{depth},cap,"box:0,0,10,10"\n'
    row = load_manifest(write(tmp_path / "m.csv", text), strict=True).rows[0]
    assert row.color == desk / "desk_1_25.png"
    lone = tmp_path / "frame.png"
    lone.write_bytes(depth.read_bytes())
    text = f'path,label,region\n{lone},cap,"box:0,0,10,10"\n'
    with pytest.raises(InputError, match="no colour image; give a 'color' column"):
        load_manifest(write(tmp_path / "n.csv", text), strict=True)
    text = f'path,label,region,color\n{lone},cap,"box:0,0,10,10",{desk / "desk_1_25.png"}\n'
    assert load_manifest(write(tmp_path / "o.csv", text)).rows[0].color == desk / "desk_1_25.png"


def test_write_manifest_round_trip(tmp_path):
    manifest = load_sample_manifest()
    out = write_manifest(manifest.rows, tmp_path / "copy" / "m.csv")
    text = out.read_text()
    assert text.splitlines()[0] == "path,label,object,view,split,region,color,intrinsics"
    assert str(sample_path()) not in text.splitlines()[1] or Path(sample_path()).is_absolute()
    again = load_manifest(out, strict=True)
    assert [(r.path.resolve(), r.label, r.split, r.region) for r in again] == [
        (r.path.resolve(), r.label, r.split, r.region) for r in manifest
    ]


def test_select_split_rule():
    a = ManifestRow(Path("a.pcd"), "x")
    b = ManifestRow(Path("b.pcd"), "x", split="train")
    c = ManifestRow(Path("c.pcd"), "x", split="test")
    # no row has a split: every split uses every row
    assert select_split([a], "train") == [a] == select_split([a], "test")
    # some rows have one: rows without a split are used by neither
    assert select_split([a, b, c], "train") == [b]
    assert select_split([a, b, c], "test") == [c]
    assert select_split([a, b, c], None) == [a, b, c]
