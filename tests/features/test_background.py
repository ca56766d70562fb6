import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.features import (
    BACKGROUND_REASONS,
    BackgroundRule,
    RegionGeometry,
    box_thickness,
    region_geometry,
    support_from_plane,
)

FLOOR = (np.array([0.0, -1.0, 0.0]), 0.5)  # a support half a metre below the camera


def _geometry(depth=(1.0,), extent=(0.1,), top=(0.1,), base=(0.0,)):
    return RegionGeometry(*(np.asarray(v, float) for v in (depth, extent, top, base)))


def test_region_geometry_measures_each_region_on_its_own():
    points = np.array(
        [[0, 0.45, 1.0], [0, 0.40, 1.2], [0, 0.30, 2.0], [0, 0.49, 3.0], [0, 0.48, 3.0]],
        np.float32,
    )
    g = region_geometry(points, [0, 2, 5], [0.3, 0.2], FLOOR)
    assert g.depth == pytest.approx([1.1, 8 / 3])
    assert g.extent.tolist() == [0.3, 0.2]
    assert g.top == pytest.approx([0.10, 0.20], abs=1e-6)
    assert g.base == pytest.approx([0.05, 0.01], abs=1e-6)


def test_without_a_support_no_height_and_no_height_test():
    points = np.array([[0, 0, 1], [0, 0, 2]], np.float32)
    g = region_geometry(points, [0, 1, 2], [0.1, 0.1])
    assert np.isnan(g.top).all() and np.isnan(g.base).all()
    rule = BackgroundRule(min_height=0.5, max_base=0.01)
    assert rule.reasons(g).tolist() == ["", ""]


def test_each_test_gives_its_reason_and_the_first_one_wins():
    g = _geometry(
        depth=[5.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0],
        extent=[0.1, 1.0, 0.1, 0.1, 0.01, 0.1, 1.0],
        top=[0.1, 0.1, 0.01, 0.5, 0.1, 0.1, 0.01],
        base=[0.0, 0.0, 0.0, 0.4, 0.0, 0.0, 0.4],
    )
    rule = BackgroundRule(
        max_depth=3, max_extent=0.5, min_height=0.03, max_base=0.2, min_extent=0.05
    )
    assert rule.reasons(g).tolist() == ["far", "large", "flat", "floating", "small", "", "far"]
    assert rule.active() == BACKGROUND_REASONS[:5]
    assert BackgroundRule().reasons(g).tolist() == [""] * 7


def test_the_outline_and_thickness_tests_come_last_and_need_their_measurements():
    base = {"depth": [1.0] * 5, "extent": [0.1] * 5, "top": [0.1] * 5, "base": [0.0] * 5}
    g = RegionGeometry(
        *(np.asarray(v, float) for v in base.values()),
        border=np.array([0.0, 0.9, 0.9, 0.2, 0.0]),
        thickness=np.array([0.5, 0.5, 0.05, 0.05, 0.5]),
        attached=np.array([0.1, 0.9, 0.9, 0.9, 0.6]),
    )
    rule = BackgroundRule(max_cut=0.8, min_thickness=0.1, max_attached=0.5)
    assert rule.active() == ("cut", "thin", "attached") == BACKGROUND_REASONS[5:]
    assert rule.reasons(g).tolist() == ["", "cut", "cut", "thin", "attached"]
    lenient = BackgroundRule(max_cut=0.9, min_thickness=0.05, max_attached=0.9)
    assert lenient.reasons(g).tolist() == [""] * 5
    unmeasured = RegionGeometry(*(np.asarray(v, float) for v in base.values()))
    assert rule.reasons(unmeasured).tolist() == [""] * 5
    full = BackgroundRule(min_extent=0.2, max_cut=0.8)  # an earlier test wins
    assert full.reasons(g).tolist() == ["small"] * 5


def test_each_test_outcome_is_what_the_reasons_are_made_of():
    rng = np.random.default_rng(3)
    n = 200
    g = RegionGeometry(
        rng.uniform(0.5, 3, n), rng.uniform(0.01, 1, n), rng.uniform(0, 0.2, n),
        rng.uniform(0, 0.3, n), border=rng.uniform(0, 1, n), thickness=rng.uniform(0, 1, n),
        attached=rng.uniform(0, 1, n),
    )  # fmt: skip
    rule = BackgroundRule(1.5, 0.6, 0.05, 0.25, 0.05, 0.8, 0.1, 0.8)
    tests = rule.tests(g)
    assert all(t is not None for t in tests)
    marked = np.logical_or.reduce([t for t in tests if t is not None])
    assert ((rule.reasons(g) != "") == marked).all() and 0 < marked.mean() < 1
    assert BackgroundRule(max_cut=0.5).tests(g)[:5] == (None,) * 5
    assert len(tests) == len(BACKGROUND_REASONS)


def test_box_thickness_is_the_shortest_side_over_the_longest():
    assert box_thickness([[0.4, 0.3, 0.02]]).tolist() == pytest.approx([0.05])
    assert np.isnan(box_thickness([[0.0, 0.0, 0.0]])).all()
    with pytest.raises(InputError, match=r"sizes must be an \(R, 3\) array of box sides"):
        box_thickness([0.1, 0.1, 0.1])


def test_region_geometry_keeps_the_border_and_thickness_it_is_given():
    points = np.array([[0, 0, 1.0], [0, 0, 2.0]], np.float32)
    g = region_geometry(
        points, [0, 1, 2], [0.1, 0.1], border=[0.0, 1.0], thickness=[0.3, 0.2], attached=[0, 1]
    )
    assert g.border.tolist() == [0.0, 1.0] and g.thickness.tolist() == [0.3, 0.2]
    assert g.attached.tolist() == [0.0, 1.0]
    assert region_geometry(points, [0, 1, 2], [0.1, 0.1]).border is None
    with pytest.raises(InputError, match=r"border must hold one value per region \(2\); got 1"):
        region_geometry(points, [0, 1, 2], [0.1, 0.1], border=[0.5])


def test_thresholds_are_strict_bounds():
    g = _geometry(depth=[2.0], extent=[0.5], top=[0.03], base=[0.2])
    rule = BackgroundRule(max_depth=2.0, max_extent=0.5, min_height=0.03, max_base=0.2)
    assert rule.reasons(g).tolist() == [""]
    assert BackgroundRule(min_extent=0.5).reasons(g).tolist() == [""]


def test_support_from_plane_orients_the_plane_and_refuses_walls():
    normal, offset = support_from_plane([0.0, 1.0, 0.0], -0.5)
    assert normal.tolist() == [0.0, -1.0, 0.0] and offset == 0.5
    tilted = support_from_plane([0.0, -np.cos(0.9), -np.sin(0.9)], 0.8)  # 52° from up
    assert tilted is not None
    assert support_from_plane([0.0, -np.cos(1.2), -np.sin(1.2)], 0.8) is None  # 69°
    assert support_from_plane([1.0, 0.0, 0.0], 0.3) is None


@pytest.mark.parametrize("value", [0, -0.1, "1", float("nan"), True])
def test_rule_thresholds_must_be_positive_metres(value):
    with pytest.raises(InputError, match=r"BackgroundRule\.min_height must be a positive number"):
        BackgroundRule(min_height=value)


@pytest.mark.parametrize("value", [0, -0.1, 1.5, float("nan"), False])
def test_rule_shares_must_lie_in_zero_one(value):
    with pytest.raises(InputError, match=r"BackgroundRule\.max_cut must be a share in \(0, 1\]"):
        BackgroundRule(max_cut=value)
    assert BackgroundRule(max_cut=1.0, min_thickness=0.5).active() == ("cut", "thin")
    with pytest.raises(InputError, match=r"BackgroundRule\.max_attached must be a share"):
        BackgroundRule(max_attached=2)


def test_region_geometry_errors():
    pts = np.zeros((4, 3), np.float32)
    with pytest.raises(InputError, match=r"points must be a \(M, 3\) float array"):
        region_geometry(np.zeros((4, 2)), [0, 4], [0.1])
    with pytest.raises(InputError, match="starts must run from 0 to the number of points"):
        region_geometry(pts, [0, 3], [0.1])
    with pytest.raises(InputError, match="every region must hold at least one point"):
        region_geometry(pts, [0, 2, 2, 4], [0.1, 0.1, 0.1])
    with pytest.raises(InputError, match="extents must hold one value per region"):
        region_geometry(pts, [0, 2, 4], [0.1])


def test_region_geometry_uses_the_scratch_buffer_it_is_given():
    points = np.array([[0, 0.45, 1.0], [0, 0.40, 1.2], [0, 0.30, 2.0]], np.float32)
    scratch = np.full(8, np.nan, np.float32)
    g = region_geometry(points, [0, 2, 3], [0.3, 0.2], FLOOR, out=scratch)
    assert g.top == pytest.approx([0.10, 0.20], abs=1e-6)
    assert scratch[:3] == pytest.approx([0.05, 0.10, 0.20], abs=1e-6)
    small = np.zeros(1, np.float32)  # too short, or another dtype: a fresh array instead
    assert region_geometry(points, [0, 2, 3], [0.3, 0.2], FLOOR, out=small).top[1] == pytest.approx(
        0.2
    )


def test_the_default_rule_is_the_scene_benchmarks_choice_for_rotation_a():
    import json
    from dataclasses import fields
    from pathlib import Path

    from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE

    run = Path(__file__).parents[2] / "benchmarks" / "bench_scenes.json"
    rotations = json.loads(run.read_text(encoding="utf-8"))["background_rule"]["rotations"]
    (chosen,) = [r["rule"] for r in rotations if r["name"] == "A"]
    assert {f.name: getattr(DEFAULT_BACKGROUND_RULE, f.name) for f in fields(BackgroundRule)} == {
        f.name: chosen.get(f.name) for f in fields(BackgroundRule)
    }
