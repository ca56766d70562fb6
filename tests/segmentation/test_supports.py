"""`remove_support_planes`: a floor, a table and a box top on exact synthetic geometry."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import SupportPlane, remove_support_planes


def _room(table_height=0.3, box_top=None):
    """A floor 0.6 m below the camera (rows 0–119 seen from above, 3 mm cells), a table top
    over rows 20–69, cols 20–139 (0.15 × 0.36 m), optionally a box top on it."""
    xyz = np.zeros((120, 160, 3), np.float32)
    xyz[..., 0] = (np.arange(160) - 80) * 0.003
    xyz[..., 2] = 1.4 - np.arange(120)[:, None] * 0.003  # lower rows are nearer
    xyz[..., 1] = 0.6
    xyz[20:70, 20:140, 1] = 0.6 - table_height
    if box_top is not None:
        r0, r1, c0, c1, h = box_top
        xyz[r0:r1, c0:c1, 1] = 0.6 - table_height - h
    return xyz


def test_the_floor_and_a_table_come_out():
    found = remove_support_planes(_room(), min_area=0.02)
    assert len(found.planes) == 2
    floor, table = found.planes
    assert floor.dominant and not table.dominant
    np.testing.assert_allclose(table.normal, [0, -1, 0], atol=1e-6)
    assert table.offset == pytest.approx(0.3, abs=1e-5)
    assert table.n_pixels == 50 * 120
    assert table.area == pytest.approx(50 * 120 * 0.003**2, rel=1e-3)
    assert not found.valid.any()
    np.testing.assert_allclose(found.up, floor.normal)


def test_a_box_top_smaller_than_min_area_stays():
    xyz = _room(box_top=(30, 60, 40, 90, 0.1))  # 30 × 50 cells: 0.0135 m²
    found = remove_support_planes(xyz, min_area=0.02)
    assert len(found.planes) == 2
    assert found.valid[30:60, 40:90].all()
    smaller = remove_support_planes(xyz, min_area=0.008)
    assert len(smaller.planes) == 3 and not smaller.valid[30:60, 40:90].any()


def test_max_planes_limits_what_is_removed():
    assert len(remove_support_planes(_room(), min_area=0.02, max_planes=1).planes) == 1
    none = remove_support_planes(_room(), max_planes=0)
    assert none.planes == () and none.valid.all()


def test_a_tilted_plane_is_no_support():
    xyz = _room()
    rows = np.arange(20, 70)[:, None]
    xyz[20:70, 20:140, 1] = 0.3 + (rows - 20) * 0.003 * np.tan(np.radians(30))
    found = remove_support_planes(xyz, min_area=0.02, max_tilt=10.0)
    assert len(found.planes) == 1 and found.valid[20:70, 20:140].all()


def _bowl_on_table(neck=2, trench=False):
    """`_room` with a square bowl on the table: a 3-px wall 5 cm high around a flat inner
    bottom 4 mm above the table (rows 38–51, cols 63–96), joined to the table only through
    a ``neck`` pixels wide break in the wall's near side; with ``trench`` the wall's far and
    left sides are a trench 5 cm deep instead (then the bottom is not enclosed)."""
    xyz = _room()
    table_y = 0.6 - 0.3
    xyz[35:55, 60:100, 1] = table_y - 0.05  # the wall
    xyz[38:52, 63:97, 1] = table_y - 0.004  # the inner bottom
    xyz[52:55, 80 - neck // 2 : 80 - neck // 2 + neck, 1] = table_y  # the neck, table height
    if trench:
        xyz[35:38, 60:100, 1] = xyz[35:52, 60:63, 1] = table_y + 0.05
    return xyz


def test_an_inner_bottom_enclosed_by_a_rim_is_not_the_tables():
    found = remove_support_planes(_bowl_on_table(), min_area=0.02)
    table = found.planes[1]
    assert found.valid[38:52, 63:97].all() and not table.mask[38:52, 63:97].any()
    assert table.mask[20:30, 20:140].all() and table.mask[60:70, 20:140].all()
    assert table.area == pytest.approx(table.n_pixels * 0.003**2, rel=1e-3)


def test_a_piece_joined_through_a_wide_opening_stays_the_tables():
    # a break of 6 px in the wall is no neck (NECK = 2 erodes 5 px): bottom and table are one
    found = remove_support_planes(_bowl_on_table(neck=6), min_area=0.02)
    assert not found.valid[38:52, 63:97].any()


def test_enclosed_above_one_gives_nothing_back_and_a_wider_neck_finds_the_piece():
    found = remove_support_planes(_bowl_on_table(), min_area=0.02, enclosed=1.01)
    assert not found.valid[38:52, 63:97].any()  # the rule off: the bottom is the table's
    found = remove_support_planes(_bowl_on_table(neck=6), min_area=0.02, neck=4)
    assert found.valid[40:50, 65:95].all()  # a 6 px opening is a neck of 4 px erosions


def test_a_piece_behind_a_neck_not_walled_all_round_stays_the_tables():
    # half the points around the piece lie below the table, not above: nothing encloses it
    found = remove_support_planes(_bowl_on_table(trench=True), min_area=0.02)
    assert not found.valid[40:50, 65:95].any()


def test_to_dict_reports_the_plane():
    table = remove_support_planes(_room(), min_area=0.02).planes[1]
    d = table.to_dict()
    assert d["n_pixels"] == 6000 and d["dominant"] is False
    assert d["area_m2"] == pytest.approx(0.054, rel=1e-3) and len(d["normal"]) == 3
    assert isinstance(table, SupportPlane)


@pytest.mark.real
@pytest.mark.shared
def test_ycb_frame_the_small_table_comes_out(shared_data):
    """The chair's writing tablet of YCB 000003 (objects on it) is removed besides the floor."""
    from rgbd_rbf.io import CameraIntrinsics, read_rgbd
    from rgbd_rbf.recognition.pipeline import frame_arrays

    folder = shared_data / "posecnn-demo-ycb-objects"
    cam = CameraIntrinsics(1066.778, 1067.487, 312.9869, 241.3109, 640, 480)
    frame = read_rgbd(
        folder / "000003-depth.png",
        folder / "000003-color.png",
        intrinsics=cam,
        depth_encoding="ycb",
    )
    found = remove_support_planes(frame_arrays(frame)[0])
    tablet = [p for p in found.planes[1:] if p.mask[440, 130] and p.mask[450, 300]]
    assert len(tablet) == 1  # two pixels of the tablet, left of the can and under the bowl
    # its band (0.041 m²) passes min_area; the bowl's inner bottom (~0.008 m²) then goes
    assert 0.025 <= tablet[0].area < 0.1
    assert not found.planes[0].mask[440, 130]  # the floor's plane is not the tablet's
    # the bowl's flat inner bottom lies within 4 mm of the tablet's plane, yet stays
    for r, c in ((349, 425), (340, 420), (360, 430)):
        assert not tablet[0].mask[r, c] and found.valid[r, c]


@pytest.mark.real
@pytest.mark.shared
def test_mosd_tuning_frame_keeps_box_tops(shared_data):
    cloud = read_pcd(shared_data / "osd-mosd-pcl/learn/learn22.pcd")
    truth = np.asarray(cloud.fields["label"]).reshape(cloud.xyz.shape[:2])
    found = remove_support_planes(cloud.xyz)
    removed = ~found.valid & (truth >= 20)
    assert removed.sum() < 0.05 * (truth >= 20).sum()


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"distance": -1.0}, "distance must be a positive distance"),
        ({"max_planes": -1}, "max_planes must be an integer ≥ 0"),
        ({"min_area": float("nan")}, "min_area must be ≥ 0 square metres"),
        ({"max_tilt": 95.0}, r"max_tilt must be an angle in \[0, 90\]"),
        ({"max_up_angle": -1.0}, r"max_up_angle must be an angle in \[0, 90\]"),
        ({"normal_step": 0}, "normal_step must be an integer ≥ 1"),
        ({"enclosed": -0.5}, r"enclosed must be a share ≥ 0 \(above 1: off\)"),
        ({"neck": 0}, r"neck must be an integer ≥ 1 \(pixels\)"),
    ],
)
def test_bad_options_raise(options, match):
    with pytest.raises(InputError, match=match):
        remove_support_planes(_room(), **options)


def test_bad_cloud_raises():
    with pytest.raises(InputError, match=r"xyz must be an organized \(H, W, 3\) cloud"):
        remove_support_planes(np.zeros((5, 3)))


def test_the_normals_facing_up_are_the_whole_grids_tested_exactly():
    from rgbd_rbf.segmentation._convexity_reference import gap_prefix_reference, normals_reference
    from rgbd_rbf.segmentation.supports import _facing_up

    rng = np.random.default_rng(0)
    h, w = 50, 70
    xyz = np.zeros((h, w, 3), np.float32)
    xyz[..., 0], xyz[..., 2] = np.meshgrid(np.linspace(-0.2, 0.2, w), np.linspace(1, 1.3, h))
    xyz[..., 1] = 0.3 + rng.normal(0, 0.001, (h, w)).astype(np.float32)
    xyz[20:30, 30:45, 1] -= np.linspace(0, 0.02, 15, dtype=np.float32)  # a slope, ~13°
    xyz[35, 20:50, 1] -= 0.02  # a step: a gap of 2 cm breaks the stretches across it
    valid = np.zeros((h, w), bool)
    valid[8:40, 12:61] = rng.random((32, 49)) > 0.03
    up = np.array([0.0, 1.0, 0.1])
    up /= np.linalg.norm(up)
    for step, tilt in ((3, 10.0), (2, 16.0), (6, 8.0)):
        rows, cols = gap_prefix_reference(xyz, valid, np.float32(0.01) ** 2)
        normals, has = normals_reference(xyz, rows, cols, step)
        listed = np.flatnonzero(has)
        want = listed[normals[has].astype(np.float64) @ up >= np.cos(np.radians(tilt))]
        got = _facing_up(xyz, valid, up, 0.01, step, tilt)
        assert want.size > 50 and want.size < has.sum()  # some face up, some do not
        np.testing.assert_array_equal(got, want)
    assert _facing_up(xyz, np.zeros((h, w), bool), up, 0.01, 3, 10.0).shape == (0,)
