import doctest

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation.fusion import association_report
from rgbd_rbf.fusion import association
from rgbd_rbf.fusion.association import associate, centroids_to_world, points_in_boxes


def test_docstring_examples_run():
    assert doctest.testmod(association).failed == 0


def _rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _scene(n_views=6, noise=0.01, seed=0):
    """Three objects seen by a camera circling them; each view sees each object once."""
    rng = np.random.default_rng(seed)
    objects_world = np.array([[0.0, 0.0, 0.8], [0.3, 0.0, 0.8], [0.0, 0.4, 0.8]])
    points_cam, poses, views, truth = [], [], [], []
    for v in range(n_views):
        cam2world = np.eye(4)
        cam2world[:3, :3] = _rotation_z(2 * np.pi * v / n_views)
        cam2world[:3, 3] = [np.cos(v), np.sin(v), 0.0]
        world2cam = np.linalg.inv(cam2world)
        for obj, p in enumerate(objects_world):
            seen = p + rng.normal(0, noise, 3)
            points_cam.append(world2cam[:3, :3] @ seen + world2cam[:3, 3])
            poses.append(cam2world)
            views.append(v)
            truth.append(obj)
    return np.array(points_cam), np.array(poses), np.array(views), np.array(truth)


def test_centroids_to_world_inverts_the_camera_pose():
    points_cam, poses, _, truth = _scene(noise=0.0)
    world = centroids_to_world(points_cam, poses)
    expected = np.array([[0.0, 0.0, 0.8], [0.3, 0.0, 0.8], [0.0, 0.4, 0.8]])[truth]
    np.testing.assert_allclose(world, expected, atol=1e-12)


@pytest.mark.parametrize("linkage", ["complete", "single"])
def test_associate_recovers_the_known_objects(linkage):
    points_cam, poses, views, truth = _scene(noise=0.01)
    groups = associate(
        centroids_to_world(points_cam, poses), gate=0.1, view_ids=views, linkage=linkage
    )
    np.testing.assert_array_equal(groups, truth)  # first-appearance order = object order
    assert association_report(groups, truth)["adjusted_rand"] == 1.0


def test_same_view_is_never_merged():
    points = np.array([[0, 0, 1.0], [0.01, 0, 1.0], [0.02, 0, 1.0]])
    np.testing.assert_array_equal(associate(points, gate=0.1, view_ids=[0, 0, 0]), [0, 1, 2])
    np.testing.assert_array_equal(associate(points, gate=0.1, view_ids=[0, 1, 2]), [0, 0, 0])


def test_complete_linkage_does_not_chain_but_single_does():
    # A chain with 0.08 m steps: every neighbour pair is within the 0.1 m gate, the ends are not.
    points = np.array([[0.0, 0, 1], [0.08, 0, 1], [0.16, 0, 1], [0.24, 0, 1]])
    single = associate(points, gate=0.1, linkage="single")
    complete = associate(points, gate=0.1, linkage="complete")
    assert len(set(single)) == 1
    assert len(set(complete)) == 2
    for g in set(complete):
        members = points[complete == g]
        assert np.ptp(members[:, 0]) <= 0.1


def test_no_pair_within_gate_gives_singletons():
    points = np.array([[0, 0, 1.0], [1, 0, 1.0], [2, 0, 1.0]])
    np.testing.assert_array_equal(associate(points, gate=0.5), [0, 1, 2])


def test_association_report_counts_mixed_and_split_groups():
    report = association_report([0, 0, 0, 1], ["mug", "mug", "can", "can"])
    assert report["purity"] == 0.75
    assert report["n_groups"] == 2 and report["n_objects"] == 2
    assert report["homogeneity"] < 1.0


def test_errors():
    with pytest.raises(InputError, match=r"centroids_world must have shape \(n, 3\)"):
        associate(np.zeros((3, 2)))
    with pytest.raises(InputError, match="NaN or inf"):
        associate(np.array([[np.nan, 0, 0]]))
    with pytest.raises(InputError, match="gate must be a distance > 0"):
        associate(np.zeros((2, 3)), gate=-1)
    with pytest.raises(InputError, match=r"view_ids must have shape \(2,\)"):
        associate(np.zeros((2, 3)), view_ids=[0])
    with pytest.raises(InputError, match="linkage must be"):
        associate(np.zeros((2, 3)), linkage="ward")
    with pytest.raises(InputError, match=r"cam2world must have shape \(4, 4\) or \(n, 4, 4\)"):
        centroids_to_world(np.zeros((2, 3)), np.eye(3))
    with pytest.raises(InputError, match="non-empty 1-D arrays of the same length"):
        association_report([0, 1], ["a"])


def test_points_in_boxes_in_the_box_axes():
    # a 20 x 4 x 4 cm box turned 90° about z: long along y
    turned = _rotation_z(np.pi / 2)
    box = dict(centers=[[0.0, 0.0, 1.0]], axes=[turned], sizes=[[0.2, 0.04, 0.04]])
    points = np.array([[0.0, 0.09, 1.0], [0.09, 0.0, 1.0], [0.0, -0.1, 1.02], [0, 0, 1.03]])
    assert points_in_boxes(points, **box).ravel().tolist() == [True, False, True, False]


def test_points_in_boxes_one_column_per_box():
    centers = np.array([[0.0, 0, 1], [0.5, 0, 1]])
    inside = points_in_boxes(
        np.array([[0.5, 0, 1], [0.0, 0, 1], [2.0, 0, 1]]),
        centers, np.stack([np.eye(3)] * 2), np.full((2, 3), 0.1),
    )  # fmt: skip
    assert inside.tolist() == [[False, True], [True, False], [False, False]]


def test_points_in_boxes_errors():
    one = dict(centers=[[0.0, 0, 1]], axes=[np.eye(3)], sizes=[[0.1, 0.1, 0.1]])
    with pytest.raises(InputError, match=r"points must have shape \(n, 3\)"):
        points_in_boxes(np.zeros((2, 2)), **one)
    with pytest.raises(InputError, match=r"axes must have shape \(1, 3, 3\) and sizes \(1, 3\)"):
        points_in_boxes(np.zeros((1, 3)), [[0.0, 0, 1]], np.eye(3), [[0.1, 0.1, 0.1]])
    with pytest.raises(InputError, match="sizes contains NaN"):
        points_in_boxes(np.zeros((1, 3)), [[0.0, 0, 1]], [np.eye(3)], [[np.nan, 0.1, 0.1]])
