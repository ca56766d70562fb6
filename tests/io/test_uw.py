import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io.uw import UW_FOCAL, UWCrop, backproject_crop, read_uw_crop

pytestmark = pytest.mark.real

STEMS = [
    "apple_1_1_100", "apple_1_2_50", "apple_1_4_50", "banana_1_1_10", "banana_1_1_50",
    "banana_1_1_90", "ball_1_1_1", "ball_1_2_1", "ball_1_4_1", "bowl_1_1_1", "bowl_1_2_1",
    "bowl_1_4_1",
]  # fmt: skip


@pytest.fixture
def uw(test_data):
    return test_data / "uw"


def copy_view(src: Path, stem: str, dst: Path, skip=()) -> Path:
    for kind in ("crop.png", "depthcrop.png", "maskcrop.png", "loc.txt"):
        if kind not in skip and (src / f"{stem}_{kind}").exists():
            shutil.copy(src / f"{stem}_{kind}", dst / f"{stem}_{kind}")
    return dst / f"{stem}_crop.png"


@pytest.mark.parametrize("stem", STEMS)
def test_every_shipped_view_loads_consistently(uw, stem):
    crop = read_uw_crop(uw / f"{stem}_crop.png")
    h, w = crop.mask.shape
    assert isinstance(crop, UWCrop) and crop.mask_from_file
    assert crop.color.shape == (h, w, 3) and crop.color.dtype == np.uint8
    assert crop.depth.shape == (h, w) and crop.depth.dtype == np.float32
    assert crop.points.dtype == np.float64 and crop.colors.dtype == np.uint8
    assert len(crop.points) == len(crop.colors) == int(crop.object_mask.sum()) > 0
    assert np.isfinite(crop.points).all()
    # objects sit 0.6–1.2 m away; masks also hold far background (up to ~3.2 m)
    assert 0.6 < np.median(crop.points[:, 2]) < 1.2 and crop.points[:, 2].max() < 3.5


def test_values_match_the_files_and_the_uw_formula(uw):
    crop = read_uw_crop(uw / "apple_1_1_100_crop.png")
    raw = np.asarray(Image.open(uw / "apple_1_1_100_depthcrop.png"))
    mask = np.asarray(Image.open(uw / "apple_1_1_100_maskcrop.png"))
    x0, y0 = 271, 211  # the loc file, 1-based
    assert (uw / "apple_1_1_100_loc.txt").read_text().strip() == f"{x0},{y0}"
    assert crop.top_left == (y0 - 1, x0 - 1)
    np.testing.assert_array_equal(crop.mask, mask)
    np.testing.assert_array_equal(np.isnan(crop.depth), raw == 0)
    # depthToCloud.m on one pixel, 1-based (u, v) = (col + 1, row + 1)
    row, col = np.argwhere(mask & (raw > 0))[0]
    d = raw[row, col] / 1000.0
    expected = [(col + 1 + x0 - 1 - 320) * d / 570.3, (row + 1 + y0 - 1 - 240) * d / 570.3, d]
    np.testing.assert_allclose(crop.points[0], expected, rtol=1e-12)
    np.testing.assert_allclose(crop.organized_points[row, col], expected, rtol=1e-12)
    np.testing.assert_array_equal(crop.colors[0], crop.color[row, col])


def test_organized_points_are_nan_without_depth(uw):
    crop = read_uw_crop(uw / "ball_1_1_1_crop.png")
    xyz = crop.organized_points
    assert xyz.shape == (*crop.depth.shape, 3)
    np.testing.assert_array_equal(np.isnan(xyz).any(axis=2), np.isnan(crop.depth))


def test_backprojection_centre_and_axes():
    xyz = backproject_crop(np.full((2, 2), 2.0), (239, 319))
    np.testing.assert_allclose(xyz[0, 0], [0.0, 0.0, 2.0])
    np.testing.assert_allclose(xyz[1, 1], [2.0 / UW_FOCAL, 2.0 / UW_FOCAL, 2.0])  # x right, y down


def test_arrays_are_read_only(uw):
    crop = read_uw_crop(uw / "ball_1_1_1_crop.png")
    with pytest.raises(ValueError, match="read-only"):
        crop.depth[0, 0] = 1.0


def test_missing_mask_is_an_error_unless_optional(uw):
    with pytest.raises(FileFormatError, match=r"apple_1_1_22_maskcrop\.png: missing"):
        read_uw_crop(uw / "apple_1_1_22_crop.png")
    crop = read_uw_crop(uw / "apple_1_1_22_crop.png", mask="optional")
    assert not crop.mask_from_file and crop.mask.all()
    assert len(crop.points) == int(np.isfinite(crop.depth).sum())


@pytest.mark.parametrize("kind", ["depthcrop.png", "loc.txt", "crop.png"])
def test_missing_sibling_names_the_file(uw, tmp_path, kind):
    crop_path = copy_view(uw, "ball_1_1_1", tmp_path, skip=(kind,))
    with pytest.raises(FileFormatError, match=rf"ball_1_1_1_{kind.replace('.', '[.]')}: missing"):
        read_uw_crop(crop_path, mask="optional")


def test_path_must_be_a_crop_png(uw):
    with pytest.raises(InputError, match=r"'\*_crop\.png' file; got .*depthcrop"):
        read_uw_crop(uw / "ball_1_1_1_depthcrop.png")


def test_bad_mask_option(uw):
    with pytest.raises(InputError, match="mask must be 'require' or 'optional'; got 'yes'"):
        read_uw_crop(uw / "ball_1_1_1_crop.png", mask="yes")


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("271;211\n", r"expected one line 'x,y'"),
        ("", r"expected one line 'x,y'"),
        ("12,a", r"expected one line 'x,y'"),
        ("0,5\n", "does not fit the 640×480 frame"),
        ("630,211\n", "does not fit the 640×480 frame"),
    ],
)
def test_malformed_loc_file(uw, tmp_path, text, match):
    crop_path = copy_view(uw, "ball_1_1_1", tmp_path)
    (tmp_path / "ball_1_1_1_loc.txt").write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_uw_crop(crop_path)


@pytest.mark.parametrize("kind", ["depthcrop.png", "maskcrop.png"])
def test_size_mismatch(uw, tmp_path, kind):
    crop_path = copy_view(uw, "ball_1_1_1", tmp_path)
    image = Image.open(tmp_path / f"ball_1_1_1_{kind}")
    image.crop((0, 0, image.width - 1, image.height)).save(tmp_path / f"ball_1_1_1_{kind}")
    with pytest.raises(FileFormatError, match=rf"{kind.replace('.', '[.]')}: size .* differs"):
        read_uw_crop(crop_path)


def test_eight_bit_depth_is_rejected(uw, tmp_path):
    crop_path = copy_view(uw, "ball_1_1_1", tmp_path)
    depth = np.asarray(Image.open(tmp_path / "ball_1_1_1_depthcrop.png"))
    Image.fromarray((depth // 8).astype(np.uint8)).save(tmp_path / "ball_1_1_1_depthcrop.png")
    with pytest.raises(
        FileFormatError, match="expected 16-bit depth in millimetres; got dtype uint8"
    ):
        read_uw_crop(crop_path)


def test_unreadable_image(uw, tmp_path):
    crop_path = copy_view(uw, "ball_1_1_1", tmp_path)
    crop_path.write_bytes(b"not a png")
    with pytest.raises(FileFormatError, match=r"ball_1_1_1_crop\.png: not a readable image"):
        read_uw_crop(crop_path)


@pytest.mark.shared
def test_every_shared_view_loads(shared_data):
    root = shared_data / "uw-rgbd-object-cv2015" / "rgbd-dataset"
    paths = sorted(root.rglob("*_crop.png"))
    assert len(paths) == 1906
    # a spread of views keeps the test fast; the benchmark script reads all of them
    for path in paths[::40]:
        crop = read_uw_crop(path, mask="optional")
        assert len(crop.points) > 100
