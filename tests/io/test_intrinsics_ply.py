from __future__ import annotations

import json

import numpy as np
import pytest
from plyfile import PlyData, PlyElement

from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import (
    KINECT_V1,
    CameraIntrinsics,
    PointCloud,
    read_intrinsics,
    read_ply,
    write_intrinsics,
    write_ply,
)

# ----------------------------------------------------------------------------- intrinsics


def test_kinect_preset():
    expected = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    assert expected == KINECT_V1
    with pytest.raises(AttributeError):
        KINECT_V1.fx = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fx": 0.0}, "fx must be a finite number > 0, got 0.0"),
        ({"fy": float("nan")}, "fy must be a finite number > 0, got nan"),
        ({"cx": float("inf")}, "cx must be a finite number, got inf"),
        ({"cy": "1"}, "cy must be a finite number, got '1'"),
        ({"width": 0}, "width must be a positive integer or None, got 0"),
        ({"height": 480.0}, "height must be a positive integer or None, got 480.0"),
    ],
)
def test_intrinsics_validation(kwargs, match):
    args = {"fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5} | kwargs
    with pytest.raises(InputError, match=match):
        CameraIntrinsics(**args)


def test_intrinsics_json_round_trip(tmp_path):
    cam = CameraIntrinsics(570.3, 570.3, 320.0, 240.0)
    assert read_intrinsics(write_intrinsics(tmp_path / "c.json", cam)) == cam
    assert read_intrinsics(write_intrinsics(tmp_path / "k.json", KINECT_V1)) == KINECT_V1
    with pytest.raises(InputError, match="intrinsics must be a CameraIntrinsics, got dict"):
        write_intrinsics(tmp_path / "x.json", {"fx": 1})  # type: ignore[arg-type]


def test_open3d_json_is_column_major(tmp_path):
    p = tmp_path / "o3d.json"
    matrix = np.array([[500.0, 0, 320.0], [0, 510.0, 240.0], [0, 0, 1]])
    p.write_text(
        json.dumps({"width": 640, "height": 480, "intrinsic_matrix": matrix.T.ravel().tolist()})
    )
    cam = read_intrinsics(p)
    assert cam == CameraIntrinsics(500.0, 510.0, 320.0, 240.0, 640, 480)
    np.testing.assert_array_equal(cam.matrix, matrix)


@pytest.mark.real
def test_posecnn_camera_rig(test_data):
    cam = read_intrinsics(test_data / "images" / "camera_LOV.json")
    assert cam == CameraIntrinsics(1066.778, 1067.487, 312.9869, 241.3109, 640, 480)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("{not json", "not a JSON intrinsics file"),
        ("[1, 2]", "expected a JSON object, got list"),
        ('{"fx": 1, "fy": 1}', r"expected intrinsics as \{fx, fy, cx, cy"),
        ('{"intrinsic_matrix": [1, 2, 3]}', "intrinsic_matrix has 3 numbers, expected 9"),
        ('{"fx": 1, "fy": 1, "cx": 0, "cy": 0, "width": 640.5}', "width must be an integer"),
        ('{"fx": -1, "fy": 1, "cx": 0, "cy": 0}', "fx must be a finite number > 0"),
    ],
)
def test_bad_intrinsics_files(tmp_path, text, match):
    p = tmp_path / "bad.json"
    p.write_text(text)
    with pytest.raises((FileFormatError, InputError), match=match):
        read_intrinsics(p)


# ----------------------------------------------------------------------------- PLY


@pytest.mark.parametrize("binary", [True, False])
@pytest.mark.parametrize("with_rgb", [True, False])
def test_ply_round_trip(tmp_path, binary, with_rgb):
    rng = np.random.default_rng(3)
    xyz = rng.normal(size=(20, 3)).astype(np.float32)
    rgb = rng.integers(0, 256, (20, 3), dtype=np.uint8) if with_rgb else None
    back = read_ply(write_ply(tmp_path / "c.ply", PointCloud(xyz, rgb), binary=binary))
    np.testing.assert_array_equal(back.xyz, xyz)
    if with_rgb:
        np.testing.assert_array_equal(back.rgb, rgb)
    else:
        assert back.rgb is None
    assert not back.is_organized and set(back.fields) >= {"x", "y", "z"}


def test_ply_organized_cloud_is_flattened(tmp_path):
    xyz = np.arange(2 * 3 * 3, dtype=np.float32).reshape(2, 3, 3)
    back = read_ply(write_ply(tmp_path / "o.ply", PointCloud(xyz)))
    np.testing.assert_array_equal(back.xyz, xyz.reshape(-1, 3))


def _write_vertices(path, columns, text=True):
    vertex = np.empty(2, dtype=[(n, t) for n, t, _ in columns])
    for n, _, v in columns:
        vertex[n] = v
    PlyData([PlyElement.describe(vertex, "vertex")], text=text).write(str(path))
    return path


def test_ply_float_and_short_colour_names(tmp_path):
    xyz = [("x", "f8", [0, 1]), ("y", "f8", [0, 1]), ("z", "f8", [1, 2])]
    p = _write_vertices(
        tmp_path / "f.ply",
        [*xyz, ("r", "f4", [1.0, 0.0]), ("g", "f4", [0.5, 0]), ("b", "f4", [0, 1])],
    )
    np.testing.assert_array_equal(read_ply(p).rgb, [[255, 128, 0], [0, 0, 255]])
    p = _write_vertices(
        tmp_path / "u16.ply",
        [*xyz, ("red", "u2", [1, 2]), ("green", "u2", [1, 2]), ("blue", "u2", [1, 2])],
    )
    with pytest.raises(FileFormatError, match=r"PLY colour \('red', 'green', 'blue'\) is uint16"):
        read_ply(p)


def test_ply_errors(tmp_path):
    good = write_ply(tmp_path / "g.ply", PointCloud(np.ones((50, 3), np.float32)))
    cut = tmp_path / "cut.ply"
    cut.write_bytes(good.read_bytes()[:-30])
    with pytest.raises(FileFormatError, match=r"cut\.ply: cannot parse PLY"):
        read_ply(cut)
    magic = tmp_path / "magic.ply"
    magic.write_bytes(b"PCD\n" + good.read_bytes()[4:])
    with pytest.raises(
        FileFormatError, match=r"not a PLY file: expected magic b'ply\\n', got b'PCD\\n'"
    ):
        read_ply(magic)
    no_z = _write_vertices(tmp_path / "noz.ply", [("x", "f4", [0, 1]), ("y", "f4", [0, 1])])
    with pytest.raises(
        FileFormatError, match=r"PLY vertices lack x, y, z; properties are \['x', 'y'\]"
    ):
        read_ply(no_z)
    nan = write_ply(tmp_path / "nan.ply", PointCloud(np.full((3, 3), np.nan, np.float32)))
    with pytest.raises(FileFormatError, match="holds no valid point: all 3 vertices"):
        read_ply(nan)
    assert read_ply(nan, require_points=False).n_valid == 0
    with pytest.raises(InputError, match="cloud must be a PointCloud, got ndarray"):
        write_ply(tmp_path / "x.ply", np.zeros((1, 3)))  # type: ignore[arg-type]


def test_ply_without_vertex_element(tmp_path):
    p = tmp_path / "faces.ply"
    face = np.zeros(1, dtype=[("k", "i4")])
    PlyData([PlyElement.describe(face, "face")], text=True).write(str(p))
    with pytest.raises(FileFormatError, match="PLY file has no 'vertex' element"):
        read_ply(p)


def test_pointcloud_validation():
    with pytest.raises(InputError, match=r"xyz must be \(N, 3\) or \(H, W, 3\), got shape \(4,\)"):
        PointCloud(np.zeros(4))
    with pytest.raises(InputError, match=r"rgb must be uint8 of shape \(2, 3\) like xyz"):
        PointCloud(np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.raises(
        InputError, match=r"field 'label' has shape \(3,\), expected the leading shape \(2,\)"
    ):
        PointCloud(np.zeros((2, 3)), fields={"label": np.zeros(3)})


@pytest.mark.real
def test_ascii_ply_with_empty_lists_reads_without_a_warning(test_data, tmp_path):
    """A zero-length list ("0": a face with no vertex, valid PLY) made numpy's loadtxt warn
    "input contained no data" inside plyfile (an error under -W error); it is read, empty."""
    import warnings

    from rgbd_rbf.io import read_pcd

    cloud = read_pcd(test_data / "pcd" / "milk.pcd")  # real points
    xyz = cloud.xyz.reshape(-1, 3)[np.isfinite(cloud.xyz.reshape(-1, 3)).all(axis=1)][:200]
    vertex = np.empty(len(xyz), dtype=[("x", "f4"), ("y", "f4"), ("z", "f4")])
    for i, c in enumerate("xyz"):
        vertex[c] = xyz[:, i]
    faces = np.empty(3, dtype=[("vertex_indices", "O")])
    faces["vertex_indices"] = [np.array([0, 1, 2], "i4"), np.array([], "i4"), np.array([], "i4")]
    path = tmp_path / "milk_faces.ply"
    PlyData(
        [PlyElement.describe(vertex, "vertex"),
         PlyElement.describe(faces, "face", val_types={"vertex_indices": "i4"})],
        text=True,
    ).write(str(path))  # fmt: skip
    assert b"\n0\n" in path.read_bytes()  # the empty lists as written
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        read = read_ply(path)
    np.testing.assert_allclose(read.xyz, xyz, rtol=1e-6)
    # a list shorter than its count is still a damaged file, not an empty list
    path.write_bytes(path.read_bytes().replace(b"\n3 0 1 2\n", b"\n3 0\n"))
    with pytest.raises(FileFormatError, match=r"milk_faces\.ply: cannot parse PLY.*early end"):
        read_ply(path)


def test_ply_coordinate_as_a_list_property_is_refused(tmp_path):
    """``property list uchar float x`` passed the x, y, z check and then failed with a KeyError."""
    path = tmp_path / "listx.ply"
    path.write_bytes(
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty list uchar float x\n"
        b"property float y\nproperty float z\nend_header\n1 0 0 1\n1 0 1 1\n"
    )
    with pytest.raises(
        FileFormatError, match=r"listx\.ply: PLY vertex coordinates \['x'\] are list"
    ):
        read_ply(path)
