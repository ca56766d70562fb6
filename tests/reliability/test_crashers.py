"""Every input the fuzzers found crashing a reader, kept as a regression test.

Each was found by ``fuzz/run.py`` (smoke mutations or atheris); the expected outcome is the
documented error naming the file, raised before any allocation the file cannot back.
"""

from __future__ import annotations

import contextlib
import struct
import tracemalloc
import zlib

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.errors import FileFormatError
from rgbd_rbf.io import read_color, read_depth, read_pcd, read_ply, read_uw_crop


def _png(width: int, height: int, bit_depth: int = 16, colour_type: int = 0) -> bytes:
    """A PNG whose IHDR claims ``width × height`` but whose data is a few bytes."""

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
        )

    ihdr = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\x00" * 64)) + chunk(b"IEND", b""))  # fmt: skip


@contextlib.contextmanager
def _allocates_at_most(limit_bytes: int):
    """Fail if the block's traced peak allocation (numpy's included) exceeds ``limit_bytes``."""
    tracemalloc.start()
    try:
        yield
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < limit_bytes, f"peak allocation {peak} bytes"


# ------------------------------------------------------------------ PCD


def test_pcd_repeated_field_name(tmp_path):
    # smoke crasher: numpy's "field 'y' occurs more than once" (ValueError) escaped
    p = tmp_path / "dup.pcd"
    p.write_bytes(b"VERSION 0.7\nFIELDS x y y\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                  b"WIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 1\n")  # fmt: skip
    with pytest.raises(FileFormatError, match=r"dup\.pcd: PCD header FIELDS names 'y' more"):
        read_pcd(p)


# ------------------------------------------------------------------ PLY

_PLY_HEAD = (b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
             b"property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
             b"end_header\n")  # fmt: skip


def test_ply_value_out_of_range(tmp_path):
    # smoke crasher: plyfile's OverflowError ("out of bounds for uint8") escaped
    p = tmp_path / "big.ply"
    p.write_bytes(_PLY_HEAD + b"0 0 1 973300352096558 0 0\n")
    with pytest.raises(FileFormatError, match=r"big\.ply: cannot parse PLY \(OverflowError"):
        read_ply(p)


@pytest.mark.parametrize("count", [10**8, 10**12])
@pytest.mark.parametrize("fmt", [b"ascii", b"binary_little_endian"])
def test_ply_vertex_count_beyond_the_file(tmp_path, fmt, count):
    # plyfile allocates `count` records before reading (10**8 × 15 bytes would succeed,
    # lazily): refuse the claim first
    p = tmp_path / "liar.ply"
    claim = b"vertex %d" % count
    p.write_bytes(_PLY_HEAD.replace(b"ascii", fmt).replace(b"vertex 1", claim) + b"\x00" * 15)
    with (
        _allocates_at_most(4 << 20),
        pytest.raises(FileFormatError, match=rf"liar\.ply: .*vertex {count}\) need at least"),
    ):
        read_ply(p)


def test_ply_without_end_header(tmp_path):
    p = tmp_path / "open.ply"
    p.write_bytes(b"ply\nformat ascii 1.0\n" + b"comment x\n" * 7000)
    with pytest.raises(FileFormatError, match=r"open\.ply: no 'end_header' line"):
        read_ply(p)


# ------------------------------------------------------------------ images


def test_png_pillow_decompression_bomb_error(tmp_path):
    # smoke crasher: PIL.Image.DecompressionBombError (not an OSError) escaped
    p = tmp_path / "bomb.png"
    p.write_bytes(_png(1 << 17, 1 << 17))
    with pytest.raises(FileFormatError, match=r"bomb\.png: cannot decode .*DecompressionBomb"):
        read_depth(p)


def test_png_pillow_decompression_bomb_warning(tmp_path):
    # 10^8 pixels: Pillow only warns; the warning is our error, the pixels never allocated
    p = tmp_path / "warn.png"
    p.write_bytes(_png(10_000, 10_000))
    with (
        _allocates_at_most(4 << 20),
        pytest.raises(FileFormatError, match=r"warn\.png: .*(DecompressionBomb|claims)"),
    ):
        read_depth(p)


def test_png_beyond_our_pixel_cap(tmp_path):
    p = tmp_path / "wide.png"
    p.write_bytes(_png(70_000, 1_000))  # 7e7 pixels: under Pillow's limit, over ours
    with pytest.raises(FileFormatError, match=r"wide\.png: image header claims 70000 × 1000"):
        read_depth(p)


def test_png_size_beyond_what_the_file_holds(tmp_path):
    p = tmp_path / "tiny.png"
    p.write_bytes(_png(6_000, 6_000, bit_depth=8, colour_type=2))  # 36 Mpx RGB in 100 bytes
    with (
        _allocates_at_most(4 << 20),
        pytest.raises(FileFormatError, match=r"tiny\.png: .*more than the file can hold"),
    ):
        read_color(p)


def test_png_zero_size(tmp_path):
    p = tmp_path / "empty.png"
    p.write_bytes(_png(0, 5))
    with pytest.raises(FileFormatError, match=r"empty\.png: "):
        read_depth(p)


def test_formats_outside_the_list_are_not_tried(tmp_path):
    # EPS would start Ghostscript: the readers do not even try it
    p = tmp_path / "page.eps"
    p.write_bytes(b"%!PS-Adobe-3.0 EPSF-3.0\n%%BoundingBox: 0 0 10 10\nshowpage\n")
    with pytest.raises(FileFormatError, match=r"page\.eps: cannot decode the image"):
        read_color(p)


def test_damaged_tiff_warning_is_an_error(tmp_path):
    good = tmp_path / "good.tiff"
    Image.fromarray(np.full((4, 5), 1000, dtype=np.uint16)).save(good)
    raw = bytearray(good.read_bytes())
    # point the first IFD entry's value offset past the end of the file
    n_entries = struct.unpack_from("<H", raw, struct.unpack_from("<I", raw, 4)[0])[0]
    assert n_entries > 0
    first = struct.unpack_from("<I", raw, 4)[0] + 2
    struct.pack_into("<HHII", raw, first, 270, 2, 4000, 1 << 30)  # ImageDescription, ASCII
    bad = tmp_path / "bad.tiff"
    bad.write_bytes(bytes(raw))
    with pytest.raises(FileFormatError, match=r"bad\.tiff: cannot decode the image"):
        read_depth(bad)


@pytest.mark.real
def test_uw_depth_sibling_bomb(tmp_path, test_data):
    stem = "apple_1_1_100"
    for kind in ("crop.png", "maskcrop.png", "loc.txt"):
        (tmp_path / f"{stem}_{kind}").write_bytes(
            (test_data / "uw" / f"{stem}_{kind}").read_bytes()
        )
    (tmp_path / f"{stem}_depthcrop.png").write_bytes(_png(1 << 17, 1 << 17))
    with pytest.raises(FileFormatError, match=r"apple_1_1_100_depthcrop\.png: not a readable"):
        read_uw_crop(tmp_path / f"{stem}_crop.png")


# ------------------------------------------------------------------ feature tables


@pytest.mark.parametrize(
    "body",
    [
        b"a.png,apple,o,v,train,2," + b"x," * 11 + b"1\n",  # a non-number
        b"a.png,apple,o,v,train,2,1,2\n",  # too few columns
        b"a.png,apple,o,v,train,two," + b"1," * 11 + b"1\n",  # a non-integer line number
        b"\xff\xfe\x00garbage\n",  # not UTF-8
    ],
)
def test_damaged_feature_table(tmp_path, body):
    from rgbd_rbf.datasets import read_feature_table
    from rgbd_rbf.errors import InputError

    p = tmp_path / "features.csv"
    p.write_bytes(b"path,label,object,view,split,line," + b"f," * 11 + b"f\n" + body)
    with pytest.raises(InputError, match=r"features\.csv"):
        read_feature_table(p)
