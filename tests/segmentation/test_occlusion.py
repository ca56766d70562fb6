"""`_occlusion.join_occluded` through `segment_convex(min_bridges=...)`: exact geometry."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import read_pcd
from rgbd_rbf.segmentation import remove_support_planes, segment_convex

PITCH = 0.003  # metres between grid neighbours


def _occluded(front_dz=-0.1, tilt_right=0.0, height=60, width=120):
    """A plank 1 m away, facing the camera, with a narrower plank ``front_dz`` metres nearer
    covering columns 50–69 (it cuts the far plank in two); the far plank's right part may
    turn by ``tilt_right`` radians about the vertical axis at column 70."""
    cols = np.arange(width)
    xyz = np.zeros((height, width, 3), np.float32)
    xyz[..., 0] = (cols - width // 2) * PITCH
    xyz[..., 1] = (np.arange(height)[:, None] - height // 2) * PITCH
    z = np.ones(width)
    right = cols >= 70
    z[right] += np.tan(tilt_right) * (cols[right] - 70) * PITCH
    z[50:70] = 1.0 + front_dz
    xyz[..., 2] = z
    return xyz


def _sides(labels):
    return int(labels[30, 20]), int(labels[30, 100]), int(labels[30, 60])


def test_the_two_pieces_of_a_plank_behind_an_occluder_become_one_region():
    xyz = _occluded()
    left, right, front = _sides(segment_convex(xyz, min_size=10, min_bridges=0))
    assert left and right and front and left != right  # without bridges: three regions
    labels = segment_convex(xyz, min_size=10, min_bridges=5)
    left, right, front = _sides(labels)
    assert left == right and front not in (0, left)
    assert labels.max() == 2 and left == 1  # renumbered, raster order kept


def test_needs_min_bridges_rows():
    xyz = _occluded()  # columns cross nothing; of the 60 rows, those 4 px (normal_step)
    rows = 60 - 2 * 4  # from the top and bottom have no normal, so 52 rows are bridges
    assert segment_convex(xyz, min_size=10, min_bridges=rows).max() == 2
    assert segment_convex(xyz, min_size=10, min_bridges=rows + 1).max() == 3


def test_no_join_when_the_middle_lies_behind():
    labels = segment_convex(_occluded(front_dz=0.1), min_size=10, min_bridges=5)
    assert len(set(_sides(labels))) == 3


def test_no_join_when_the_pieces_face_different_ways():
    labels = segment_convex(_occluded(tilt_right=np.radians(25)), min_size=10, min_bridges=5)
    left, right, _ = _sides(labels)
    assert left and right and left != right


def test_no_join_when_the_far_pieces_are_parallel_but_offset():
    xyz = _occluded()
    xyz[:, 70:, 2] += 0.04  # right piece 4 cm further back: parallel planes, not one
    left, right, _ = _sides(segment_convex(xyz, min_size=10, min_bridges=5))
    assert left and right and left != right


def test_bad_min_bridges_raises():
    with pytest.raises(InputError, match="min_bridges must be an integer ≥ 0"):
        segment_convex(_occluded(), min_bridges=-1)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"bridge_angle": 0.0}, r"bridge_angle must be in \(0, 90\) degrees"),
        ({"bridge_angle": 90.0}, r"bridge_angle must be in \(0, 90\) degrees"),
        ({"bridge_gap": -0.01}, "bridge_gap must be a distance ≥ 0 in metres"),
        ({"bridge_gap": float("nan")}, "bridge_gap must be a distance ≥ 0 in metres"),
    ],
)
def test_bad_bridge_tolerances_raise(options, match):
    with pytest.raises(InputError, match=match):
        segment_convex(_occluded(), **options)


def test_the_occluder_must_lie_bridge_gap_in_front():
    xyz = _occluded(front_dz=-0.1)  # the occluder 10 cm in front of the plank
    left, right, _ = _sides(segment_convex(xyz, min_size=10, bridge_gap=0.08))
    assert left == right != 0
    left, right, _ = _sides(segment_convex(xyz, min_size=10, bridge_gap=0.12))
    assert left and right and left != right


def test_the_pieces_must_face_the_same_way_within_bridge_angle():
    xyz = _occluded(tilt_right=np.radians(7))  # the right piece turned by 7°
    left, right, _ = _sides(segment_convex(xyz, min_size=10, bridge_angle=5.0))
    assert left and right and left != right
    left, right, _ = _sides(segment_convex(xyz, min_size=10, bridge_angle=15.0))
    assert left == right != 0


@pytest.mark.real
@pytest.mark.shared
def test_joins_the_occluded_box_of_a_tuning_frame(shared_data):
    """learn28 (a tuning frame of rotation 1): a box standing in front of another cuts it
    in two; with bridges the far box is one region, the near one stays apart."""
    cloud = read_pcd(shared_data / "osd-mosd-pcl/learn/learn28.pcd")
    truth = np.asarray(cloud.fields["label"]).reshape(cloud.xyz.shape[:2]) // 10
    valid = remove_support_planes(cloud.xyz).valid

    def owners(labels):
        return {k: np.bincount(labels[truth == k]).argmax() for k in (2, 3)}

    ids = [k for k in (2, 3) if (truth == k).any()]
    assert len(ids) == 2
    parts = {
        k: len(
            {
                v
                for v in np.unique(
                    segment_convex(cloud.xyz, valid=valid, min_bridges=0)[truth == k]
                )
                if v
            }
        )
        for k in ids
    }
    joined = segment_convex(cloud.xyz, valid=valid, min_bridges=10)
    split = max(parts, key=parts.get)
    assert parts[split] >= 2
    assert len({v for v in np.unique(joined[truth == split]) if v}) == 1
    assert len(set(owners(joined).values())) == 2


def _reference(xyz, valid, **options):
    import inspect

    from rgbd_rbf.segmentation._convexity_reference import segment_convex_reference

    defaults = {
        k: p.default
        for k, p in inspect.signature(segment_convex).parameters.items()
        if p.default is not inspect.Parameter.empty and k not in ("valid", "support")
    }
    merged = {**defaults, **options}
    merged.setdefault("grow_iterations", None)
    if merged["grow_iterations"] is None:
        merged["grow_iterations"] = 2 * merged["crease_reach"] + 4
    ok = np.isfinite(xyz).all(axis=2) & valid
    return segment_convex_reference(xyz, ok, **merged)


@pytest.mark.parametrize("seed", [0, 1])
def test_equals_the_numpy_reference_with_bridges_on_noisy_scenes(seed):
    rng = np.random.default_rng(seed)
    xyz = _occluded()
    xyz[..., 2] += rng.normal(0, 0.001, xyz.shape[:2]).astype(np.float32)
    xyz[rng.random(xyz.shape[:2]) < 0.002] = np.nan
    valid = rng.random(xyz.shape[:2]) > 0.001
    options = dict(min_size=10, min_bridges=5)
    labels = segment_convex(xyz, valid=valid, **options)
    assert _sides(labels)[0] == _sides(labels)[1] != 0
    np.testing.assert_array_equal(labels, _reference(xyz, valid, **options))
    options.update(bridge_angle=4.0, bridge_gap=0.05)  # other tolerances: still equal
    np.testing.assert_array_equal(
        segment_convex(xyz, valid=valid, **options), _reference(xyz, valid, **options)
    )


@pytest.mark.real
@pytest.mark.shared
def test_equals_the_numpy_reference_with_bridges_on_a_real_frame(shared_data):
    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl/learn/learn18.pcd").xyz)
    valid = remove_support_planes(xyz).valid
    labels = segment_convex(xyz, valid=valid, min_bridges=10)
    assert labels.max() >= 2
    np.testing.assert_array_equal(labels, _reference(xyz, valid, min_bridges=10))


@pytest.mark.real
@pytest.mark.shared
def test_compiled_and_numpy_bridges_agree_on_a_real_frame(shared_data):
    import collections
    import functools

    from rgbd_rbf.segmentation import _occlusion
    from rgbd_rbf.segmentation._convexity_reference import gap_prefix_reference, normals_reference

    xyz = np.ascontiguousarray(read_pcd(shared_data / "osd-mosd-pcl/learn/learn28.pcd").xyz)
    valid = remove_support_planes(xyz).valid
    labels = segment_convex(xyz, valid=valid, min_bridges=0)  # the pieces before joining
    ok = np.isfinite(xyz).all(axis=2) & valid
    rows, cols = gap_prefix_reference(xyz, ok, np.float32(0.05) ** 2)
    normals, has = normals_reference(xyz, rows, cols, 4)
    found = []
    room = (np.full(2 * labels.size, -7, np.int32), np.full(2 * labels.size, -7, np.int32))
    kept = functools.partial(_occlusion._compiled_bridges, room=room)  # a stream's, reused
    for find in (_occlusion._compiled_bridges, _occlusion._numpy_bridges, kept, kept):
        a, b = find(labels, xyz, normals, has, 8)
        found.append(collections.Counter(zip(a.tolist(), b.tolist(), strict=True)))
    assert sum(found[0].values()) >= 10
    assert found[0] == found[1] == found[2] == found[3]
    assert np.shares_memory(kept(labels, xyz, normals, has, 8)[0], room[0])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_roots_by_pointer_jumping_equal_a_walk_per_label(seed):
    from rgbd_rbf.segmentation._occlusion import _merge, _roots, join_table

    rng = np.random.default_rng(seed)
    parent = np.arange(300)
    for x in rng.choice(np.arange(1, 300), 200, replace=False):
        parent[x] = rng.integers(0, x)  # a forest: every link goes to a smaller label
    want = []
    for x in range(300):
        while parent[x] != x:
            x = parent[x]
        want.append(x)
    assert np.array_equal(_roots(parent), want)
    assert len(set(want)) > 1
    labels = np.arange(12, dtype=np.int32).reshape(3, 4)
    merged = _merge(labels, [(2, 5), (5, 9), (1, 11)])
    assert merged.tolist() == [[0, 1, 2, 3], [4, 2, 5, 6], [7, 2, 8, 1]]
    assert _merge(labels, [(2, 5), (5, 9), (1, 11)], 11, out=labels) is labels  # in place
    np.testing.assert_array_equal(labels, merged)
    table = join_table([(2, 5), (5, 9), (1, 11)], 11)  # what _merge relabels by
    assert table.dtype == np.int32
    assert table.tolist() == [0, 1, 2, 3, 4, 2, 5, 6, 7, 2, 8, 1]


def test_a_known_region_count_gives_the_same_bridges():
    from rgbd_rbf.segmentation._occlusion import join_occluded

    xyz = _occluded()
    labels = segment_convex(xyz, min_bridges=0, min_size=10)
    assert labels.max() == 3
    valid = np.isfinite(xyz).all(axis=2)
    from rgbd_rbf.segmentation._convexity_reference import gap_prefix_reference, normals_reference

    rows, cols = gap_prefix_reference(xyz, valid, np.float32(0.05) ** 2)
    normals, has = normals_reference(xyz, rows, cols, 4)
    args = (labels, xyz, normals, has, 10, 1)
    want = join_occluded(*args)
    assert want.max() == 2  # the far plank's halves joined
    np.testing.assert_array_equal(join_occluded(*args, count=3), want)


@pytest.mark.parametrize("seed", range(3))
def test_compiled_and_numpy_bridges_agree_on_runs_of_every_length(seed):
    import collections

    from rgbd_rbf.segmentation import _occlusion
    from rgbd_rbf.segmentation._convexity_reference import gap_prefix_reference, normals_reference

    # the plank behind its occluder, its regions pierced by holes: runs of every length
    # across and down, at every offset of the eight pixels the scan steps through runs
    rng = np.random.default_rng(seed)
    xyz = _occluded(height=57 + seed, width=117 + 5 * seed)
    labels = segment_convex(xyz, min_bridges=0, min_size=10)
    labels[rng.random(labels.shape) < 0.03] = 0
    ok = np.isfinite(xyz).all(axis=2)
    rows, cols = gap_prefix_reference(xyz, ok, np.float32(0.05) ** 2)
    normals, has = normals_reference(xyz, rows, cols, 4)
    found = []
    for find in (_occlusion._compiled_bridges, _occlusion._numpy_bridges):
        a, b = find(labels, xyz, normals, has, 8)
        found.append(collections.Counter(zip(a.tolist(), b.tolist(), strict=True)))
    assert found[0] == found[1]
    assert sum(found[0].values()) >= 10
