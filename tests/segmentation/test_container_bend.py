"""The container join's bend test: an inside bows away from the camera, its rim towards it."""

import inspect

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.segmentation import SupportPlane, segment_convex
from rgbd_rbf.segmentation._container_kernels import plan_moments
from rgbd_rbf.segmentation._containers import (
    _parabola,
    join_containers,
    plan_axes,
    plan_moments_reference,
)
from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference

#: the support: camera y points down, heights are −y + 0.1 (metres); the plan is (x, z)
PLANE = np.array([0.0, -1.0, 0.0, 0.1], np.float32)
#: depth, width, share, rim, above, min_step of the join, then the bend
JOIN = (0.08, 1.25, 0.9, 0.01, 0.0, 0.0)


def _container(bow=12.8, height=50, width=60):
    """An outside wall (2, 1 m away, columns 10–49) below an inside (1) 5 cm behind it.

    Seen from above, the wall bows towards the camera and the inside away from it: their
    depths change by ``+bow`` and ``−bow`` times x² (x from the middle, metres), as the near
    and far halves of a cylinder do. The wall is 7.8 cm wide: ``bow`` 12.8 gives a bend of
    2 × 12.8 × 0.078 ≈ 2; ``bow`` 0 gives two flat faces, a box behind a box.
    """
    xyz = np.full((height, width, 3), np.nan, np.float32)
    rows, cols = np.mgrid[0:height, 0:width]
    labels = np.zeros((height, width), np.int32)
    labels[10:20, 15:45] = 1
    labels[20:40, 10:50] = 2
    x = (cols - (width - 1) / 2) * 0.002
    xyz[..., 0] = x
    rim_y = (20 - height / 2) * 0.002
    xyz[..., 1] = np.where(labels == 1, rim_y + (rows - 10) * 0.002, (rows - height / 2) * 0.002)
    curve = bow * x * x
    xyz[..., 2] = np.where(labels == 1, 1.05 - curve, 1.0 + curve)
    xyz[labels == 0] = np.nan
    return labels, xyz


def test_the_plan_axes_lie_in_the_support():
    np.testing.assert_allclose(plan_axes(PLANE), [[1, 0, 0], [0, 0, 1]], atol=1e-12)
    tilted = np.array([0.1, -0.8, -0.5, 1.0], np.float32)
    tilted[:3] /= np.linalg.norm(tilted[:3])
    axes = plan_axes(tilted)
    assert axes is not None
    np.testing.assert_allclose(axes @ tilted[:3].astype(np.float64), 0.0, atol=1e-7)
    np.testing.assert_allclose(axes @ axes.T, np.eye(2), atol=1e-12)
    assert axes[1, 2] > 0  # v runs away from the camera
    assert plan_axes(np.array([1.0, 0.0, 0.0, 0.0], np.float32)) is None  # seen edge-on


def test_the_plan_axes_second_axis_is_numpys_cross_product_bit_for_bit():
    rng = np.random.default_rng(3)
    for _ in range(200):
        plane = rng.normal(size=4).astype(np.float32)
        plane[:3] /= np.linalg.norm(plane[:3])
        axes = plan_axes(plane)
        assert axes is not None
        want = np.cross(plane[:3].astype(np.float64), axes[0])
        assert axes.dtype == np.float64 and axes.shape == (2, 3)
        assert np.array_equal(axes[1].view(np.uint64), want.view(np.uint64))


def test_the_parabola_is_recovered_from_its_moments():
    u = np.linspace(-0.1, 0.1, 41)
    v = 3.0 * u * u - 0.5 * u + 0.8
    terms = (np.ones_like(u), u, u**2, u**3, u**4, v, u * v, u * u * v)
    sums = np.array([[t.sum() for t in terms], [1.0, 0.5, 0.25, 0.125, 0.0625, 1, 1, 1]])
    curve = _parabola(sums)  # the second: one point, no parabola
    assert curve[0] == pytest.approx(3.0, rel=1e-9)
    assert not np.isfinite(curve[1])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_kernel_sums_equal_the_reference_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    labels = rng.integers(0, 7, (30, 40)).astype(np.int32)
    xyz = rng.normal(0, 0.3, (30, 40, 3)).astype(np.float32)
    xyz[..., 2] += 1.0
    xyz[rng.random((30, 40)) < 0.1, rng.integers(0, 3)] = np.nan
    plane = np.array([0.1, -0.9, -0.3, 1.0], np.float32)
    plane[:3] /= np.linalg.norm(plane[:3])
    axes = plan_axes(plane)
    slot = np.array([-1, 0, -1, 1, 2, -1, 3], np.int32)
    fast = np.zeros((4, 8), np.float64)
    plan_moments(labels.ravel(), xyz.reshape(-1, 3), 40, 0, 39, axes, slot, fast)
    slow = plan_moments_reference(labels, xyz, axes, slot, 4)
    np.testing.assert_array_equal(fast, slow)
    assert fast[:, 0].min() > 50
    # regions within columns 10..29 only: the kernel reading those columns sums the same
    labels[:, :10] = 0
    labels[:, 30:] = 0
    part = np.zeros((4, 8), np.float64)
    plan_moments(labels.ravel(), xyz.reshape(-1, 3), 40, 10, 29, axes, slot, part)
    np.testing.assert_array_equal(part, plan_moments_reference(labels, xyz, axes, slot, 4))


@pytest.mark.parametrize("reference", [False, True])
def test_a_bowed_inside_joins_and_flat_faces_do_not(reference):
    labels, xyz = _container()
    out = join_containers(labels, xyz, 0.01, (*JOIN, 1.5), PLANE, reference=reference)
    assert out.max() == 1
    assert join_containers(labels, xyz, 0.01, (*JOIN, 2.5), PLANE, reference) is labels
    flat_labels, flat = _container(bow=0.0)  # a box's face behind another's
    assert join_containers(flat_labels, flat, 0.01, (*JOIN, 0.0), PLANE, reference).max() == 1
    assert join_containers(flat_labels, flat, 0.01, (*JOIN, 0.5), PLANE, reference) is flat_labels


def test_a_support_seen_edge_on_keeps_no_pair():
    labels, xyz = _container()
    edge_on = np.array([1.0, 0.0, 0.0, 0.0], np.float32)
    assert join_containers(labels, xyz, 0.01, (*JOIN, 0.5), edge_on) is labels


@pytest.mark.parametrize("bend", [0.5, 3.0])
def test_segment_convex_with_the_bend_equals_the_reference(bend):
    _, xyz = _container()
    xyz = np.where(np.isfinite(xyz), xyz, np.float32(1.3))  # a wall far behind
    options = dict(min_size=5, normal_step=3, crease_reach=5, grow_iterations=8, min_seed=5,
                   container_depth=0.08, container_share=0.9, container_rim=0.02,
                   container_bend=bend)  # fmt: skip
    ok = np.isfinite(xyz).all(axis=2)
    support = SupportPlane(PLANE[:3].astype(np.float64), 0.1, np.zeros(ok.shape, bool), 0.0, True)
    labels = segment_convex(xyz, support=support, **options)
    defaults = {
        k: p.default
        for k, p in inspect.signature(segment_convex).parameters.items()
        if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
    }
    defaults["grow_iterations"] = 2 * defaults["crease_reach"] + 4
    reference = segment_convex_reference(xyz, ok, **{**defaults, **options}, plane=PLANE)
    np.testing.assert_array_equal(labels, reference)
    off = segment_convex(xyz, support=support, **{**options, "container_depth": 0.0})
    assert (labels.max() < off.max()) == (bend < 2.0)


@pytest.mark.parametrize("bend", [-0.1, float("nan"), float("inf")])
def test_a_bad_bend_is_refused(bend):
    with pytest.raises(InputError, match=r"container_bend must be a multiple ≥ 0 \(0: off\)"):
        segment_convex(np.zeros((4, 5, 3), np.float32), container_bend=bend)


@pytest.mark.real
@pytest.mark.shared
def test_the_default_join_on_a_desk_frame_equals_the_reference(desk_frame_25):
    d = desk_frame_25
    labels = segment_convex(d.xyz, valid=d.found.valid, support=d.support)  # the bend test on
    off = segment_convex(d.xyz, valid=d.found.valid, support=d.support, container_depth=0.0)
    assert labels.max() < off.max()
    np.testing.assert_array_equal(
        labels, segment_convex_reference(d.xyz, d.ok, **d.defaults, plane=d.plane)
    )
