from __future__ import annotations

import struct
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.errors import FileFormatError, InputError, MissingExtraError
from rgbd_rbf.io import PointCloud, read_pcd, write_pcd
from rgbd_rbf.io._types import pack_rgb, unpack_rgb

ALL_TYPES = ["f4", "f8", "u1", "u2", "u4", "u8", "i1", "i2", "i4", "i8"]


def _header(fields, sizes, types, counts, width, height, data, points=None):
    points = width * height if points is None else points
    return (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(fields)}\nSIZE {' '.join(map(str, sizes))}\n"
        f"TYPE {' '.join(types)}\nCOUNT {' '.join(map(str, counts))}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {points}\nDATA {data}\n"
    ).encode("ascii")


def _xyz_file(tmp_path: Path, data: str = "binary", n: int = 4) -> Path:
    rng = np.random.default_rng(0)
    xyz = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    return write_pcd(tmp_path / f"cloud_{data}.pcd", PointCloud(xyz), data=data)


def _rich_cloud(organized: bool) -> PointCloud:
    """Every PCD type, a COUNT-3 field, NaN points, packed float rgb."""
    rng = np.random.default_rng(42)
    lead = (3, 4) if organized else (12,)
    xyz = rng.normal(size=(*lead, 3)).astype(np.float32)
    xyz[0, 0] = np.nan
    rgb = rng.integers(0, 256, size=(*lead, 3), dtype=np.uint8)
    fields: dict[str, np.ndarray] = {"x": xyz[..., 0], "y": xyz[..., 1], "z": xyz[..., 2]}
    fields["rgb"] = pack_rgb(rgb).view(np.float32)  # PCL's PointXYZRGB layout
    for t in ALL_TYPES:
        dtype = np.dtype(t)
        if dtype.kind == "f":
            fields[f"v_{t}"] = rng.normal(size=lead).astype(dtype)
        else:
            info = np.iinfo(dtype)
            fields[f"v_{t}"] = rng.integers(info.min, info.max, size=lead, dtype=dtype)
    fields["normal"] = rng.normal(size=(*lead, 3)).astype(np.float32)
    return PointCloud(xyz, rgb, fields)


def _bits(values: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(values).view(np.uint8)


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
@pytest.mark.parametrize("organized", [False, True])
def test_round_trip_is_exact(tmp_path, data, organized):
    cloud = _rich_cloud(organized)
    back = read_pcd(write_pcd(tmp_path / "c.pcd", cloud, data=data))
    assert back.is_organized == organized
    assert back.xyz.shape == cloud.xyz.shape
    np.testing.assert_array_equal(back.xyz, cloud.xyz)  # NaN == NaN here
    np.testing.assert_array_equal(back.rgb, cloud.rgb)
    assert list(back.fields) == list(cloud.fields)
    for name, values in cloud.fields.items():
        assert back.fields[name].dtype == values.dtype, name
        # compare bits: the packed float rgb may be NaN / denormal
        np.testing.assert_array_equal(_bits(back.fields[name]), _bits(values))
    np.testing.assert_array_equal(back.viewpoint, [0, 0, 0, 1, 0, 0, 0])


def test_write_adds_rgb_and_xyz_fields(tmp_path):
    xyz = np.array([[0.0, 0.0, 1.0], [1.0, 2.0, 3.0]], dtype=np.float32)
    rgb = np.array([[1, 2, 3], [250, 128, 0]], dtype=np.uint8)
    back = read_pcd(write_pcd(tmp_path / "c.pcd", PointCloud(xyz, rgb), data="ascii"))
    assert list(back.fields) == ["x", "y", "z", "rgb"]
    assert back.fields["rgb"].dtype == np.uint32
    np.testing.assert_array_equal(back.rgb, rgb)


def test_write_rejects_bad_arguments(tmp_path):
    cloud = PointCloud(np.zeros((1, 3), np.float32))
    with pytest.raises(InputError, match="data must be one of ascii, binary, binary_compressed"):
        write_pcd(tmp_path / "c.pcd", cloud, data="lzf")
    with pytest.raises(InputError, match="cloud must be a PointCloud, got ndarray"):
        write_pcd(tmp_path / "c.pcd", np.zeros((1, 3)))  # type: ignore[arg-type]
    bad = PointCloud(cloud.xyz, fields={"t": np.array(["a"])})
    with pytest.raises(InputError, match="field 't' has dtype <U1"):
        write_pcd(tmp_path / "c.pcd", bad)
    assert not (tmp_path / "c.pcd").exists()


def test_padding_fields_are_skipped_and_uint_rgba_unpacked(tmp_path):
    # PCL's PointXYZRGBA in binary: x y z _ rgba with a 4-byte pad field
    body = struct.pack("<fffIIfffII", 1, 2, 3, 0xDEAD, 0x00FF8000, 4, 5, 6, 0xBEEF, 0x000102)
    p = tmp_path / "pad.pcd"
    p.write_bytes(
        _header(
            ["x", "y", "z", "_", "rgba"],
            [4] * 5,
            ["F", "F", "F", "U", "U"],
            [1] * 5,
            2,
            1,
            "binary",
        )
        + body
    )
    cloud = read_pcd(p)
    assert list(cloud.fields) == ["x", "y", "z", "rgba"]
    np.testing.assert_array_equal(cloud.xyz, [[1, 2, 3], [4, 5, 6]])
    np.testing.assert_array_equal(cloud.rgb, [[255, 128, 0], [0, 1, 2]])


def test_old_header_defaults_and_ascii_rgb_as_integer(tmp_path):
    # v0.5-style: COLUMNS, no SIZE/TYPE/COUNT/WIDTH/HEIGHT; PCL writes float rgb as uint32 text
    p = tmp_path / "old.pcd"
    p.write_text("COLUMNS x y z rgb\nPOINTS 2\nDATA ascii\n0 0 1 16711680\n0 1 2 255\n")
    cloud = read_pcd(p)
    assert (cloud.width, cloud.height, cloud.is_organized, cloud.viewpoint) == (2, 1, False, None)
    np.testing.assert_array_equal(cloud.rgb, [[255, 0, 0], [0, 0, 255]])


def test_unpack_rgb_rejects_wrong_width():
    with pytest.raises(InputError, match="expected 4-byte packed colours, got dtype uint16"):
        unpack_rgb(np.zeros(2, np.uint16))
    np.testing.assert_array_equal(
        unpack_rgb(pack_rgb(np.array([[9, 8, 7]], np.uint8))), [[9, 8, 7]]
    )


# ----------------------------------------------------------------------------- real files


@pytest.mark.real
@pytest.mark.parametrize("name", ["milk.pcd", "milk_color.pcd"])
def test_real_binary_compressed_milk(test_data, name):
    cloud = read_pcd(test_data / "pcd" / name)
    assert cloud.xyz.shape == (13704, 3) and not cloud.is_organized
    assert cloud.n_valid == 13704
    z = cloud.xyz[:, 2]
    assert 0.70 < z.min() < 0.72 and 0.88 < z.max() < 0.90  # SOURCE.md: z 0.71-0.89 m
    if name == "milk_color.pcd":
        assert cloud.fields["rgba"].dtype == np.uint32
        assert cloud.rgb.shape == (13704, 3) and cloud.rgb.std() > 10
    else:
        assert cloud.rgb is None


@pytest.mark.real
def test_real_uw_ascii_with_float_rgb_and_pixel_fields(test_data):
    cloud = read_pcd(test_data / "pcd" / "cap_1_2_61.pcd")
    assert cloud.xyz.shape == (9599, 3)
    assert list(cloud.fields) == ["x", "y", "z", "rgb", "imX", "imY"]
    y = cloud.xyz[:, 1]  # UW frame: y is the viewing direction
    assert (y.min(), y.max()) == (pytest.approx(0.613), pytest.approx(0.813))
    np.testing.assert_allclose(cloud.rgb.mean(axis=0), [207, 205, 204], atol=1.5)
    # the UW projection of the SOURCE note: x = (imX - 320) * y / 570.3
    x_model = (cloud.fields["imX"] - 320) * y / 570.3
    np.testing.assert_allclose(cloud.xyz[:, 0], x_model, atol=2e-5)


@pytest.mark.real
def test_real_file_binary_round_trip(tmp_path, test_data):
    cloud = read_pcd(test_data / "pcd" / "milk_color.pcd")
    for data in ("binary", "ascii"):
        back = read_pcd(write_pcd(tmp_path / f"m_{data}.pcd", cloud, data=data))
        np.testing.assert_array_equal(back.xyz, cloud.xyz)
        np.testing.assert_array_equal(back.fields["rgba"], cloud.fields["rgba"])


# ----------------------------------------------------------------------------- damaged files


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_truncated_file(tmp_path, data):
    p = _xyz_file(tmp_path, data, n=50)
    raw = p.read_bytes()
    p.write_bytes(raw[: len(raw) - 40])
    with pytest.raises(FileFormatError, match=r"cloud_.*\.pcd: .*(truncated|holds \d+ values)"):
        read_pcd(p)


def test_truncated_header(tmp_path):
    p = tmp_path / "h.pcd"
    p.write_bytes(_xyz_file(tmp_path).read_bytes()[:60])
    with pytest.raises(FileFormatError, match="truncated PCD header: no 'DATA' line"):
        read_pcd(p)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (b"ply\nformat ascii 1.0\n", "not a PCD file: expected the header to start with"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\n", "not a PCD file: header line at byte 0 is not"),
    ],
)
def test_wrong_magic(tmp_path, content, match):
    p = tmp_path / "not.pcd"
    p.write_bytes(content)
    with pytest.raises(FileFormatError, match=match):
        read_pcd(p)


@pytest.mark.parametrize("data", ["binary", "binary_compressed", "ascii"])
def test_lying_point_count_refused_before_allocating(tmp_path, data):
    real = _xyz_file(tmp_path, data).read_bytes()
    p = tmp_path / "lie.pcd"
    p.write_bytes(
        real.replace(b"WIDTH 4", b"WIDTH 1000000000000").replace(
            b"POINTS 4", b"POINTS 1000000000000"
        )
    )
    tracemalloc.start()
    try:
        with pytest.raises(FileFormatError, match=r"lie\.pcd: .*POINTS 1000000000000"):
            read_pcd(p)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 5_000_000  # refused from the sizes, nothing the size of the claim allocated


def test_header_points_disagree_with_grid(tmp_path):
    p = tmp_path / "grid.pcd"
    p.write_bytes(_xyz_file(tmp_path, "ascii").read_bytes().replace(b"POINTS 4", b"POINTS 5"))
    with pytest.raises(FileFormatError, match=r"WIDTH 4 × HEIGHT 1 = 4, but POINTS 5"):
        read_pcd(p)


def test_ascii_with_extra_points_is_refused(tmp_path):
    p = tmp_path / "more.pcd"
    p.write_bytes(_xyz_file(tmp_path, "ascii").read_bytes() + b"1 2 3\n")
    with pytest.raises(
        FileFormatError, match=r"POINTS 4 with 3 values each \(12 values\), but the data holds 15"
    ):
        read_pcd(p)


def test_compressed_size_field_lies(tmp_path):
    p = _xyz_file(tmp_path, "binary_compressed")
    raw = p.read_bytes()
    at = raw.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n")
    compressed, _ = struct.unpack("<II", raw[at : at + 8])
    p.write_bytes(raw[:at] + struct.pack("<II", compressed, 47) + raw[at + 8 :])
    with pytest.raises(FileFormatError, match="= 48 bytes, but the compressed block expands to 47"):
        read_pcd(p)


def test_corrupt_lzf_payload(tmp_path):
    p = _xyz_file(tmp_path, "binary_compressed", n=200)
    raw = bytearray(p.read_bytes())
    at = raw.index(b"DATA binary_compressed\n") + len(b"DATA binary_compressed\n") + 8
    raw[at : at + 16] = b"\xff" * 16  # a back-reference before the start of the output
    p.write_bytes(bytes(raw))
    with pytest.raises(FileFormatError, match="corrupt LZF data"):
        read_pcd(p)


def test_unknown_data_kind(tmp_path):
    p = tmp_path / "kind.pcd"
    p.write_bytes(
        _xyz_file(tmp_path, "binary").read_bytes().replace(b"DATA binary", b"DATA binary_lz4")
    )
    with pytest.raises(
        FileFormatError,
        match="unknown PCD DATA kind 'binary_lz4'; expected one of ascii, binary, binary_comp",
    ):
        read_pcd(p)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (b"TYPE F F F", b"TYPE F F Q", "field 'z' has TYPE Q SIZE 4; expected F"),
        (b"SIZE 4 4 4", b"SIZE 4 4 2", "field 'z' has TYPE F SIZE 2"),
        (b"COUNT 1 1 1", b"COUNT 1 1", "FIELDS has 3 names but SIZE 3, TYPE 3, COUNT 2"),
        (b"FIELDS x y z", b"FIELDS x y w", r"no usable z field\(s\); fields are \['x', 'y', 'w'\]"),
        (b"WIDTH 4", b"WIDTH four", r"WIDTH must hold integers, got \['four'\]"),
        (b"VIEWPOINT 0 0 0 1 0 0 0", b"VIEWPOINT 0 0 0", "VIEWPOINT must be 7 numbers, got 3"),
        (
            b"VIEWPOINT 0 0 0 1 0 0 0",
            b"VIEWPOINT a b c d e f g",
            "VIEWPOINT must be 7 numbers, got",
        ),
        (b"VERSION 0.7", b"VERSION 0.7\nCOLOR yes", "unknown PCD header line 'COLOR yes'"),
        (b"HEIGHT 1", b"HEIGHT -1", r"HEIGHT must not be negative, got \['-1'\]"),
    ],
)
def test_bad_header_lines(tmp_path, old, new, match):
    p = tmp_path / "bad.pcd"
    p.write_bytes(_xyz_file(tmp_path, "binary").read_bytes().replace(old, new))
    with pytest.raises(FileFormatError, match=match):
        read_pcd(p)


def test_header_without_fields(tmp_path):
    p = tmp_path / "nofields.pcd"
    p.write_text("VERSION 0.7\nWIDTH 1\nPOINTS 1\nDATA ascii\n1\n")
    with pytest.raises(FileFormatError, match="PCD header has no FIELDS line"):
        read_pcd(p)


def test_bad_ascii_value(tmp_path):
    p = tmp_path / "val.pcd"
    p.write_bytes(
        _header(["x", "y", "z", "label"], [4] * 4, ["F", "F", "F", "U"], [1] * 4, 1, 1, "ascii")
        + b"0 0 1 abc\n"
    )
    with pytest.raises(FileFormatError, match="ASCII value of field 'label' is not a valid uint32"):
        read_pcd(p)


@pytest.mark.parametrize("data", ["ascii", "binary_compressed"])
def test_nan_only_cloud_is_refused_unless_asked(tmp_path, data):
    xyz = np.full((2, 3, 3), np.nan, dtype=np.float32)
    p = write_pcd(tmp_path / "empty.pcd", PointCloud(xyz), data=data)
    with pytest.raises(FileFormatError, match=r"empty\.pcd: holds no valid point: all 6 points"):
        read_pcd(p)
    cloud = read_pcd(p, require_points=False)
    assert cloud.is_organized and cloud.n_valid == 0


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_organized_points_at_the_origin_are_no_reading(tmp_path, data):
    xyz = np.ones((2, 3, 3), np.float32)
    xyz[0, 1] = 0.0  # a driver that writes no NaN: the pixel without a reading
    xyz[1, 2] = (0.0, 0.0, 2.0)  # on the optical axis: a reading
    back = read_pcd(write_pcd(tmp_path / "c.pcd", PointCloud(xyz), data=data))
    assert back.valid.tolist() == [[True, False, True], [True, True, True]]
    assert np.isnan(back.xyz[0, 1]).all() and back.xyz[1, 2].tolist() == [0.0, 0.0, 2.0]
    assert back.fields["z"][0, 1] == 0.0  # the file's own values stay as stored
    flat = read_pcd(write_pcd(tmp_path / "f.pcd", PointCloud(xyz.reshape(-1, 3)), data=data))
    assert flat.n_valid == 6  # an object's cloud: a point at the origin is a point


def test_organized_cloud_of_zeros_is_blank(tmp_path):
    p = write_pcd(tmp_path / "zeros.pcd", PointCloud(np.zeros((2, 3, 3), np.float32)))
    with pytest.raises(FileFormatError, match=r"zeros\.pcd: .*NaN x, y or z or lie at \(0, 0, 0\)"):
        read_pcd(p)
    assert read_pcd(p, require_points=False).n_valid == 0


def test_zero_point_cloud(tmp_path):
    p = write_pcd(
        tmp_path / "zero.pcd", PointCloud(np.zeros((0, 3), np.float32)), data="binary_compressed"
    )
    with pytest.raises(FileFormatError, match="holds no valid point: all 0 points"):
        read_pcd(p)
    assert read_pcd(p, require_points=False).xyz.shape == (0, 3)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nothere\.pcd: no such file"):
        read_pcd(tmp_path / "nothere.pcd")


def test_header_with_two_widths(tmp_path):
    p = tmp_path / "w.pcd"
    p.write_bytes(_xyz_file(tmp_path, "ascii").read_bytes().replace(b"WIDTH 4", b"WIDTH 4 4"))
    with pytest.raises(FileFormatError, match=r"WIDTH must hold one integer, got \['4', '4'\]"):
        read_pcd(p)


def test_header_without_width_or_points(tmp_path):
    p = tmp_path / "nw.pcd"
    p.write_text("VERSION 0.7\nFIELDS x y z\nDATA ascii\n0 0 1\n")
    with pytest.raises(FileFormatError, match="PCD header has neither WIDTH nor POINTS"):
        read_pcd(p)


# ----------------------------------------------------------------------------- python-lzf extra


@pytest.fixture
def without_lzf(monkeypatch):
    """Simulate an install without the 'lzf' extra: ``import lzf`` raises ImportError."""
    monkeypatch.setitem(sys.modules, "lzf", None)


@pytest.mark.real
def test_reading_compressed_without_lzf_names_the_extra(test_data, without_lzf):
    path = test_data / "pcd" / "milk.pcd"
    with pytest.raises(MissingExtraError, match=r"milk\.pcd: reading a binary_compressed .*"
                       r"pip install 'rgbd-rbf\[lzf\]'"):  # fmt: skip
        read_pcd(path)


def test_writing_compressed_without_lzf_names_the_extra(tmp_path, without_lzf):
    cloud = PointCloud(np.zeros((2, 3), np.float32))
    with pytest.raises(MissingExtraError, match=r"writing a binary_compressed .*'lzf'"):
        write_pcd(tmp_path / "c.pcd", cloud, data="binary_compressed")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("data", ["ascii", "binary"])
def test_other_encodings_need_no_lzf(tmp_path, without_lzf, data):
    xyz = np.array([[0.0, 0.1, 1.0]], np.float32)
    p = write_pcd(tmp_path / "c.pcd", PointCloud(xyz), data=data)
    assert np.array_equal(read_pcd(p).xyz, xyz)


def test_importing_the_reader_does_not_import_lzf():
    code = "import sys, rgbd_rbf.io.pcd, rgbd_rbf.cli; print('lzf' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
