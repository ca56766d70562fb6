from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import (
    DEPTH_ENCODINGS,
    KINECT_V1,
    CameraIntrinsics,
    RGBDFrame,
    read_color,
    read_depth,
    read_rgbd,
)

TIFF_DEPTH = "frame_20121214T142255.814212_depth.tiff"


def _png16(path, values):
    Image.fromarray(np.asarray(values, dtype=np.uint16)).save(path)
    return path


@pytest.mark.parametrize(
    ("encoding", "raw", "metres"),
    [
        ("mm", [0, 1500, 65535], [np.nan, 1.5, 65.535]),
        ("tum", [0, 5000, 7500], [np.nan, 1.0, 1.5]),
        ("ycb", [0, 10000, 7200], [np.nan, 1.0, 0.72]),
        # SUN: mm rotated left by 3 bits in the file; 1000 mm -> 8000
        ("sun", [0, 8000, (1500 << 3) & 0xFFFF], [np.nan, 1.0, 1.5]),
    ],
)
def test_integer_encodings(tmp_path, encoding, raw, metres):
    depth = read_depth(_png16(tmp_path / "d.png", [raw]), encoding)
    assert depth.dtype == np.float32 and depth.shape == (1, 3)
    np.testing.assert_allclose(depth[0], metres, rtol=1e-6)


def test_sun_rotation_wraps_high_bits(tmp_path):
    mm = 9870  # high bits of mm << 13 wrap into the low bits of the stored value
    stored = ((mm << 3) | (mm >> 13)) & 0xFFFF
    assert read_depth(_png16(tmp_path / "d.png", [[stored]]), "sun")[0, 0] == np.float32(9.87)


def test_nyu_pgm_is_little_endian_disparity(tmp_path):
    raw = np.array([[839, 1000, 2047]], dtype="<u2")
    p = tmp_path / "d.pgm"
    p.write_bytes(b"P5 3 1 65535\n" + raw.tobytes())  # little-endian, like NYU's files
    depth = read_depth(p, "nyu")
    np.testing.assert_allclose(depth[0, :2], 351.3 / (1092.5 - raw[0, :2]), rtol=1e-6)
    assert np.isnan(depth[0, 2])


def test_float_metres_tiff(tmp_path):
    p = tmp_path / "d.tiff"
    Image.fromarray(np.array([[0.0, 1.25, np.inf]], dtype=np.float32)).save(p)
    depth = read_depth(p, "m")
    assert np.isnan(depth[0, 0]) and depth[0, 1] == 1.25 and np.isnan(depth[0, 2])


def test_unknown_encoding_lists_valid_names(tmp_path):
    p = _png16(tmp_path / "d.png", [[1]])
    with pytest.raises(
        InputError, match="must be one of 'mm', 'tum', 'ycb', 'sun', 'nyu', 'm'; got 'cm'"
    ):
        read_depth(p, "cm")
    assert set(DEPTH_ENCODINGS) == {"mm", "tum", "ycb", "sun", "nyu", "m"}


def test_depth_must_be_16_bit(tmp_path):
    p = tmp_path / "rgb.png"
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(p)
    with pytest.raises(
        FileFormatError, match="expected a 16-bit single-channel depth image, got Pillow mode 'RGB'"
    ):
        read_depth(p)
    with pytest.raises(FileFormatError, match="encoding 'm' expects a 32-bit float image"):
        read_depth(p, "m")


def test_colour_modes_become_rgb(tmp_path):
    grey = tmp_path / "g.png"
    Image.fromarray(np.full((2, 3), 7, np.uint8)).save(grey)
    rgba = tmp_path / "a.png"
    Image.fromarray(np.full((2, 3, 4), 9, np.uint8)).save(rgba)
    np.testing.assert_array_equal(read_color(grey), np.full((2, 3, 3), 7))
    np.testing.assert_array_equal(read_color(rgba), np.full((2, 3, 3), 9))
    with pytest.raises(
        FileFormatError, match=r"expected an 8-bit colour image, got Pillow mode 'I;16'"
    ):
        read_color(_png16(tmp_path / "d.png", [[1]]))


def test_corrupt_png(tmp_path, test_data):
    raw = (test_data / "images" / "TUM_depth.png").read_bytes()
    cut = tmp_path / "cut.png"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(FileFormatError, match=r"cut\.png: cannot decode the image"):
        read_depth(cut, "tum")
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 100)
    with pytest.raises(FileFormatError, match=r"junk\.png: cannot decode the image"):
        read_color(junk)


def test_colour_depth_size_mismatch(tmp_path, test_data):
    small = tmp_path / "small.png"
    Image.fromarray(np.zeros((240, 320, 3), np.uint8)).save(small)
    with pytest.raises(
        InputError, match=r"small\.png is \(240, 320\) \(H, W\) but depth image .* is \(480, 640\)"
    ):
        read_rgbd(test_data / "images" / "SUN_depth.png", small, depth_encoding="sun")


def test_rgbdframe_validation():
    depth = np.ones((2, 3), np.float32)
    with pytest.raises(
        InputError, match=r"colour image is \(3, 2\) \(H, W\) but depth is \(2, 3\)"
    ):
        RGBDFrame(depth, np.zeros((3, 2, 3), np.uint8), CameraIntrinsics(1.0, 1.0, 0.0, 0.0))
    with pytest.raises(
        InputError, match=r"intrinsics are for \(H, W\) = \(480, 640\) but depth is \(2, 3\)"
    ):
        RGBDFrame(depth, None, KINECT_V1)
    with pytest.raises(
        InputError, match=r"depth must be a \(H, W\) float array in metres, got uint16"
    ):
        RGBDFrame(depth.astype(np.uint16), None, CameraIntrinsics(1.0, 1.0, 0.0, 0.0))
    with pytest.raises(InputError, match=r"color must be \(H, W, 3\) uint8 RGB, got float32"):
        RGBDFrame(depth, np.zeros((2, 3, 3), np.float32), CameraIntrinsics(1.0, 1.0, 0.0, 0.0))
    with pytest.raises(InputError, match="intrinsics must be a CameraIntrinsics, got tuple"):
        RGBDFrame(depth, None, (525, 525, 1, 1))  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- real frames


@pytest.mark.real
@pytest.mark.parametrize(
    ("name", "encoding", "lo", "hi", "valid"),
    [
        # ranges from the SOURCE notes of ../shared/data
        ("TUM_depth.png", "tum", 1.46, 9.33, 0.808),
        ("SUN_depth.png", "sun", 1.06, 9.87, 0.818),
        ("NYU_depth.pgm", "nyu", 1.39, 6.69, 0.928),
        (TIFF_DEPTH, "mm", 0.671, 1.713, 0.884),
        ("000002-depth.png", "ycb", 0.72, 3.53, 0.714),
    ],
)
def test_real_depth_encodings(test_data, name, encoding, lo, hi, valid):
    depth = read_depth(test_data / "images" / name, encoding)
    assert depth.shape == (480, 640) and depth.dtype == np.float32
    assert lo - 0.01 <= np.nanmin(depth) and np.nanmax(depth) <= hi + 0.01
    assert np.isfinite(depth).mean() == pytest.approx(valid, abs=0.002)


@pytest.mark.real
def test_real_rgbd_frame(test_data):
    d = test_data / "images"
    frame = read_rgbd(d / "SUN_depth.png", d / "SUN_color.jpg", depth_encoding="sun")
    assert frame.shape == (480, 640) and frame.intrinsics is KINECT_V1
    assert frame.color.shape == (480, 640, 3) and frame.color.dtype == np.uint8
    assert 1.0 < float(np.nanmedian(frame.depth)) < 10.0
