"""Real sensor files in bags: a librealsense recording, compressed images, PointCloud2, D and P."""

from __future__ import annotations

import io
import struct
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("rosbags")

from _bag_writer import UW_K, desk1_frames, write_bag
from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import read_bag_frames, read_bag_stamped
from rgbd_rbf.io._cloud2 import cloud_from_pointcloud2
from rgbd_rbf.io._compressed import compressed_depth

REALSENSE = Path(__file__).resolve().parents[1] / "data/realsense/desk_rs.db3"
DESK1 = "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"


@pytest.mark.real
@pytest.mark.shared
def test_librealsense_recording_read_with_its_scale_and_aligned_colour(shared_data):
    """``desk_rs.db3`` was written by librealsense 2.59's recorder (examples/make_realsense_bag.py):
    z16 depth in 0.0001 m units, colour from a camera 25 mm to the side (extrinsics)."""
    from PIL import Image

    # the recorder stamps each stream when it writes it: the pair is 17–22 ms apart
    frames = list(read_bag_stamped(REALSENSE, tolerance=0.05))
    assert len(frames) == 2
    for (stamp, frame_id, frame), n in zip(frames, (1, 3), strict=True):
        depth_mm = np.asarray(Image.open(shared_data / DESK1 / f"desk_1_{n}_depth.png"))[::2, ::2]
        truth = np.where(depth_mm > 0, depth_mm / 1000.0, np.nan)
        assert frame_id == "Depth" and stamp > 0
        assert np.allclose(frame.depth, truth, equal_nan=True, atol=1e-6)  # 0.0001 m units
        assert (frame.intrinsics.fx, frame.intrinsics.cx) == pytest.approx((285.15, 159.5))
        rgb = np.asarray(Image.open(shared_data / DESK1 / f"desk_1_{n}.png").convert("RGB"))
        registered = rgb[::2, ::2].astype(int)
        coloured = frame.color.sum(axis=-1) > 0
        error = np.abs(frame.color.astype(int) - registered).mean(axis=-1)
        assert coloured.mean() > 0.5
        assert np.median(error[coloured]) < 3  # aligned through the extrinsics
        # the colour image as recorded (another camera) is far from registered
        assert np.median(np.abs(_raw_colour(n) - registered).mean(axis=-1)[coloured]) > 5


def _raw_colour(index: int) -> np.ndarray:
    from rgbd_rbf.io._bagfile import Bag
    from rgbd_rbf.io._compressed import compressed_color

    bag = Bag(REALSENSE)
    try:
        topic = "/device_0/sensor_1/Color_0/image/data/compressed"
        msgs = [m for _, _, m in bag.messages([topic])]
    finally:
        bag.close()
    return compressed_color(msgs[(1, 3).index(index)]).astype(int)


@pytest.mark.real
@pytest.mark.shared
def test_colour_from_another_camera_without_extrinsics_is_refused(shared_data, tmp_path):
    frames = desk1_frames(shared_data, numbers=(1,))
    bag = write_bag(tmp_path / "b", frames, storage="mcap", color_frame_id="rgb_optical")
    with pytest.raises(InputError, match=r"is not registered to depth .* record depth aligned"):
        next(read_bag_frames(bag))
    _, frame = next(read_bag_frames(bag, color_topic=False))  # depth alone is fine
    assert frame.color is None


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("codec", ["png", "jpeg"])
def test_compressed_images_read_like_raw_ones(codec, shared_data, tmp_path):
    frames = desk1_frames(shared_data, numbers=(1, 3))
    raw = list(read_bag_frames(write_bag(tmp_path / "raw", frames, storage="mcap")))
    packed = list(read_bag_frames(write_bag(tmp_path / "c", frames, storage="mcap",
                                            compressed=codec)))  # fmt: skip
    assert len(raw) == len(packed) == 2
    for (t0, a), (t1, b) in zip(raw, packed, strict=True):
        assert t0 == t1
        assert np.array_equal(a.depth, b.depth, equal_nan=True)  # compressedDepth is lossless
        err = np.abs(a.color.astype(int) - b.color.astype(int))
        assert err.max() == 0 if codec == "png" else err.mean() < 4


def test_compressed_depth_32fc1_inverse_quantisation():
    from PIL import Image

    depth = np.array([[0.5, 1.0], [2.0, 0.0]])
    quant, max_depth = 100.0, 10.0
    a = quant * (quant + 1.0)
    b = 1.0 - a / max_depth
    v = np.where(depth > 0, a / np.where(depth > 0, depth, 1) + b, 0).round().astype(np.uint16)
    buf = io.BytesIO()
    Image.fromarray(v).save(buf, format="PNG")
    msg = SimpleNamespace(format="32FC1; compressedDepth png",
                          data=struct.pack("<iff", 0, a, b) + buf.getvalue())  # fmt: skip
    out = compressed_depth(msg, 1000.0)
    assert np.allclose(out[:1], depth[:1], rtol=2e-3) and np.isnan(out[1, 1])
    # a damaged header: a = 0 makes 0 / 0 where v = b, a huge a overflows float32 (the
    # bag-mcap fuzz target's RuntimeWarnings): no reading there, no warning (errors here)
    for a_bad, b_bad in ((0.0, float(v[0, 0])), (3e38, float(v[0, 0]) - 1e-3)):
        header = struct.pack("<iff", 0, a_bad, b_bad)
        damaged = SimpleNamespace(format=msg.format, data=header + buf.getvalue())
        assert np.isnan(compressed_depth(damaged, 1000.0)[0, 0])
    bad = SimpleNamespace(format="16UC1; compressedDepth png", data=b"\0" * 12 + b"not a png")
    with pytest.raises(InputError, match=r"compressedDepth image .* cannot decode"):
        compressed_depth(bad, 1000.0)


def _cloud_msg(xyz: np.ndarray, rgb: np.ndarray):
    from rosbags.typesys import Stores, get_typestore

    T = get_typestore(Stores.ROS2_HUMBLE).types
    h, w = xyz.shape[:2]
    packed = ((rgb[..., 0].astype(np.uint32) << 16) | (rgb[..., 1].astype(np.uint32) << 8)
              | rgb[..., 2])  # fmt: skip
    rec = np.zeros((h, w), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("_", "<f4"),
                                  ("rgb", "<u4"), ("pad", "V12")])  # fmt: skip
    rec["x"], rec["y"], rec["z"], rec["rgb"] = xyz[..., 0], xyz[..., 1], xyz[..., 2], packed
    fields = [T["sensor_msgs/msg/PointField"](name=n, offset=o, datatype=d, count=1)
              for n, o, d in (("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("rgb", 16, 6))]  # fmt: skip
    stamp = T["builtin_interfaces/msg/Time"](sec=5, nanosec=7)
    return T["sensor_msgs/msg/PointCloud2"](
        header=T["std_msgs/msg/Header"](stamp=stamp, frame_id="cloud"), height=h, width=w,
        fields=fields, is_bigendian=False, point_step=32, row_step=32 * w,
        data=rec.view(np.uint8).reshape(-1), is_dense=False,
    )  # fmt: skip


def test_pointcloud2_points_at_the_origin_are_no_reading():
    xyz = np.ones((2, 3, 3), np.float32)
    xyz[0, 0] = 0.0  # librealsense's point cloud: no NaN, a pixel without depth at the origin
    cloud = cloud_from_pointcloud2(_cloud_msg(xyz, np.zeros((2, 3, 3), np.uint8)))
    assert cloud.valid.tolist() == [[False, True, True], [True, True, True]]


@pytest.mark.real
@pytest.mark.shared
def test_organized_pointcloud2_frames(shared_data, tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from rgbd_rbf.geometry import backproject
    from rgbd_rbf.io import CameraIntrinsics

    raw = desk1_frames(shared_data, numbers=(1,))[0]
    depth = np.where(raw.depth_mm > 0, raw.depth_mm / np.float32(1000), np.nan)
    xyz = backproject(depth.astype(np.float32), CameraIntrinsics(*UW_K, 640, 480))
    msg = _cloud_msg(xyz, raw.rgb)
    store = get_typestore(Stores.ROS2_HUMBLE)
    with Writer(tmp_path / "clouds", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/camera/depth/points", msg.__msgtype__, typestore=store)
        writer.write(conn, 5_000_000_007, store.serialize_cdr(msg, msg.__msgtype__))
    (stamp, frame_id, frame), = read_bag_stamped(tmp_path / "clouds")  # fmt: skip
    assert (stamp, frame_id) == (5_000_000_007, "cloud")
    assert np.array_equal(frame.xyz, xyz, equal_nan=True) and np.array_equal(frame.color, raw.rgb)
    flat = _cloud_msg(xyz[:1], raw.rgb[:1])
    flat.height, flat.width = 1, 640
    with pytest.raises(InputError, match=r"the cloud is not organized \(height 1, width 640\)"):
        cloud_from_pointcloud2(flat, "/points")
    with pytest.raises(InputError, match=r"cloud_topic='/nope' is not a PointCloud2 topic"):
        next(read_bag_stamped(tmp_path / "clouds", cloud_topic="/nope"))


@pytest.mark.real
@pytest.mark.shared
def test_camera_info_distortion_undistorted_or_refused_rectified_uses_p(shared_data, tmp_path):
    """Non-zero plumb_bob D: read undistorted (tests/io/test_undistort.py checks the pixels);
    a model rgbd-rbf does not undistort: refused, naming the model, the file and the topic."""
    frames = desk1_frames(shared_data, numbers=(1,))
    bag = write_bag(tmp_path / "d", frames, storage="mcap", distortion=(0.1, -0.2, 0, 0, 0))
    _, frame = next(read_bag_frames(bag))
    _, raw = next(read_bag_frames(bag, intrinsics=frame.intrinsics))  # read as pinhole
    assert frame.depth[239, 319] == raw.depth[239, 319]  # the principal point stays
    moved = ~((frame.depth == raw.depth) | (np.isnan(frame.depth) & np.isnan(raw.depth)))
    assert moved.mean() > 0.1  # elsewhere pixels move
    assert frame.intrinsics.fx == 570.3  # P is empty: the rectified camera is K's
    odd = write_bag(tmp_path / "e", frames, storage="mcap", distortion=(0.1, 0, 0, 0),
                    distortion_model="double_sphere")  # fmt: skip
    with pytest.raises(InputError, match=r"e: /camera/depth/camera_info \(for /camera/depth/"
                       r"image_raw\): distortion model 'double_sphere' is not one rgbd-rbf "
                       r"undistorts"):  # fmt: skip
        next(read_bag_frames(odd))
    p = (560.0, 0, 318.0, 0, 0, 561.0, 238.0, 0, 0, 0, 1, 0)
    topics = {
        "depth": "/camera/depth/image_rect",
        "color": "/camera/rgb/image_rect_color",
        "info": "/camera/depth/camera_info",
        "color_info": "/camera/rgb/camera_info",
    }
    rect = write_bag(tmp_path / "r", frames, storage="mcap", topics=topics,
                     distortion=(0.1, -0.2, 0, 0, 0), projection=p)  # fmt: skip
    _, frame = next(read_bag_frames(rect))
    cam = frame.intrinsics
    assert (cam.fx, cam.fy, cam.cx, cam.cy) == (560.0, 561.0, 318.0, 238.0)


def test_damaged_bare_db3(tmp_path):
    bad = tmp_path / "x.db3"
    bad.write_bytes(b"SQLite format 3\0" + b"\xff" * 200)
    with pytest.raises(FileFormatError, match=r"cannot be read as a rosbag2 sqlite3 file"):
        next(read_bag_frames(bad))


def test_bare_db3_keeps_tf_static_whose_qos_differ():
    """librealsense gives /tf_static a transient-local QoS; the metadata made for the bare file
    must carry it or rosbags drops the topic's messages (it matches connections by QoS)."""
    from rgbd_rbf.io._bagfile import Bag

    bag = Bag(REALSENSE)
    try:
        msgs = [m for _, _, m in bag.messages(["/tf_static"])]
    finally:
        bag.close()
    pairs = {(t.header.frame_id, t.child_frame_id) for m in msgs for t in m.transforms}
    assert pairs == {("ref_1", "Depth"), ("ref_1", "Color")}


def test_tf_static_extrinsics_equal_the_realsense_topics():
    from rgbd_rbf.io._bagfile import Bag, bag_topics
    from rgbd_rbf.io._registration import _realsense_pose, _tf_static_depth2color

    topics = bag_topics(REALSENSE)
    bag = Bag(REALSENSE)
    try:
        from_tf = _tf_static_depth2color(bag, "Depth", "Color")
        from_strings = _realsense_pose(bag, topics.color)
        assert _tf_static_depth2color(bag, "Depth", "Infrared") is None  # not in the tree
    finally:
        bag.close()
    assert from_tf is not None and from_strings is not None
    assert np.allclose(from_tf, from_strings, atol=1e-7)
    assert from_tf[:3, 3] == pytest.approx([-0.025, 0.0, 0.0], abs=1e-7)  # colour 25 mm to +x


def _without_topics(src: Path, dst: Path, suffix: str) -> Path:
    """Copy of a bare rosbag2 .db3 without the topics whose name ends with ``suffix``."""
    import shutil
    import sqlite3
    from contextlib import closing

    shutil.copy(src, dst)
    with closing(sqlite3.connect(dst)) as db:
        ids = [i for i, name in db.execute("SELECT id, name FROM topics") if name.endswith(suffix)]
        assert ids
        db.executemany("DELETE FROM messages WHERE topic_id = ?", [(i,) for i in ids])
        db.executemany("DELETE FROM topics WHERE id = ?", [(i,) for i in ids])
        db.commit()
    return dst


@pytest.mark.real
def test_colour_aligned_through_tf_static_alone(tmp_path):
    """The librealsense file without its String extrinsics (…/tf/ref_1): /tf_static aligns the
    colour exactly as before; without /tf_static as well, the frame is refused."""
    full = [f.color for _, f in read_bag_frames(REALSENSE, tolerance=0.05)]
    tf_only = _without_topics(REALSENSE, tmp_path / "tf_only.db3", "/tf/ref_1")
    aligned = [f.color for _, f in read_bag_frames(tf_only, tolerance=0.05)]
    assert len(aligned) == 2
    for a, b in zip(full, aligned, strict=True):
        assert np.array_equal(a, b)
    neither = _without_topics(tf_only, tmp_path / "neither.db3", "/tf_static")
    with pytest.raises(InputError, match=r"frame 'Color'.* holds no extrinsics"):
        next(read_bag_frames(neither, tolerance=0.05))


def test_compressed_depth_with_a_bomb_header_is_one_line_error():
    """A PNG header claiming 20000 × 20000 pixels: Pillow refuses it inside Image.open with
    DecompressionBombError, which the bag readers did not catch (a traceback)."""
    import zlib

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.zeros((4, 4), np.uint16)).save(buf, format="PNG")
    png = bytearray(buf.getvalue())
    ihdr = struct.pack(">II", 20000, 20000) + bytes(png[24:29])
    png[16:29], png[29:33] = ihdr, struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))
    msg = SimpleNamespace(data=bytes(png), format="16UC1; compressedDepth png")
    with pytest.raises(InputError, match=r"^compressedDepth image .*DecompressionBombError"):
        compressed_depth(msg, 1000.0)
    small = bytearray(png)  # 9000 × 9000 passes Pillow's check but not ours
    ihdr = struct.pack(">II", 9000, 9000) + bytes(png[24:29])
    small[16:29], small[29:33] = ihdr, struct.pack(">I", zlib.crc32(b"IHDR" + ihdr))
    msg = SimpleNamespace(data=bytes(small), format="16UC1; compressedDepth png")
    with pytest.raises(InputError, match=r"^compressedDepth image .*: header claims 9000 × 9000"):
        compressed_depth(msg, 1000.0)


REALSENSE_V3 = REALSENSE.parent / "desk_rs_v3.bag"


def _ros1_without(src: Path, dst: Path, suffix: str) -> Path:
    """Copy of a ROS 1 bag without the topics ending with ``suffix`` (raw records kept)."""
    from rosbags.rosbag1 import Reader, Writer

    with Reader(src) as reader, Writer(dst) as writer:
        conns = {}
        for c in reader.connections:
            if not c.topic.endswith(suffix):
                conns[c.id] = writer.add_connection(
                    c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest
                )
        assert len(conns) < len(reader.connections)
        for c, t_ns, raw in reader.messages():
            if c.id in conns:
                writer.write(conns[c.id], t_ns, raw)
    return dst


@pytest.mark.real
@pytest.mark.shared
def test_old_realsense_ros1_layout_read_with_depth_units_and_extrinsics(shared_data):
    """``desk_rs_v3.bag`` mimics librealsense < 2.55's ROS 1 layout (a mimic, see its SOURCE.md)
    with the frames of the librealsense-written ``desk_rs.db3``: the same frames come out —
    depth through ``option/Depth Units/value`` (0.0001 m, not the 1 mm default), colour aligned
    through ``…/tf/0`` (its images name no frame: empty frame_id)."""
    from PIL import Image

    assert REALSENSE_V3.stat().st_size < 1_000_000
    old = list(read_bag_stamped(REALSENSE_V3, tolerance=0.05))
    new = list(read_bag_stamped(REALSENSE, tolerance=0.05))
    assert len(old) == len(new) == 2
    for (stamp, frame_id, frame), (stamp2, _, frame2), n in zip(old, new, (1, 3), strict=True):
        assert stamp == stamp2 and frame_id == ""
        depth_mm = np.asarray(Image.open(shared_data / DESK1 / f"desk_1_{n}_depth.png"))[::2, ::2]
        truth = np.where(depth_mm > 0, depth_mm / 1000.0, np.nan)
        assert np.allclose(frame.depth, truth, equal_nan=True, atol=1e-6)
        assert np.array_equal(frame.color, frame2.color)  # aligned as the librealsense file
        assert (frame.intrinsics.fx, frame.intrinsics.cx) == pytest.approx((285.15, 159.5))
    raw = _raw_colour(1)  # the colour camera's own image differs from the aligned one
    assert np.median(np.abs(raw - old[0][2].color.astype(int)).mean(axis=-1)) > 5


@pytest.mark.real
def test_old_realsense_layout_without_extrinsics_is_refused(tmp_path):
    """Empty frame ids say nothing, but two RealSense streams are two cameras: without their
    extrinsics the colour is refused (depth alone still reads)."""
    bag = _ros1_without(REALSENSE_V3, tmp_path / "no_tf.bag", "/tf/0")
    with pytest.raises(InputError, match=r"no_tf\.bag: colour /device_0/sensor_1/Color_0/image/"
                       r"data \(frame ''\) is not registered .* record depth aligned"):  # fmt: skip
        next(read_bag_frames(bag, tolerance=0.05))
    _, frame = next(read_bag_frames(bag, color_topic=False))
    assert frame.color is None and np.nanmax(frame.depth) < 10


@pytest.mark.real
def test_old_realsense_layout_without_depth_units_reads_millimetres(tmp_path):
    """Without its Depth Units option the same z16 values are read as millimetres: 10× too far
    (the option is what makes the scale right)."""
    bag = _ros1_without(REALSENSE_V3, tmp_path / "no_units.bag", "Depth Units/value")
    _, frame = next(read_bag_frames(bag, color_topic=False))
    _, right = next(read_bag_frames(REALSENSE_V3, color_topic=False))
    assert np.allclose(frame.depth, right.depth * 10, equal_nan=True, rtol=1e-6)
