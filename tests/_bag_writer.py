"""Test helper: write small ROS 1 / ROS 2 (sqlite3, MCAP) bags with rosbags' own writers.

Frames come from the UW desk_1 sweep (../shared/data), depth PNG in millimetres + colour PNG.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

DESK1 = Path("uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1")
# UW Kinect: f = 570.3 px, centre (320, 240) 1-based -> ROS/CameraIntrinsics 0-based (319, 239)
UW_K = (570.3, 570.3, 319.0, 239.0)

ROS_TOPICS = {
    "depth": "/camera/depth/image_raw",
    "color": "/camera/rgb/image_raw",
    "info": "/camera/depth/camera_info",
    "color_info": "/camera/rgb/camera_info",
}
REALSENSE_TOPICS = {
    "depth": "/device_0/sensor_0/Depth_0/image/data",
    "color": "/device_0/sensor_1/Color_0/image/data",
    "info": "/device_0/sensor_0/Depth_0/info/camera_info",
    "color_info": "/device_0/sensor_1/Color_0/info/camera_info",
    "units": "/device_0/sensor_0/option/Depth Units/value",
}


@dataclass
class RawFrame:
    stamp_ns: int
    depth_mm: np.ndarray  # (H, W) uint16
    rgb: np.ndarray  # (H, W, 3) uint8
    paths: tuple[Path, Path] = field(default=(Path(), Path()))


def desk1_frames(shared_data: Path, numbers=(1, 3, 5), period_ns=33_333_333) -> list[RawFrame]:
    from PIL import Image

    folder = shared_data / DESK1
    out = []
    for i, n in enumerate(numbers):
        depth_path, rgb_path = folder / f"desk_1_{n}_depth.png", folder / f"desk_1_{n}.png"
        depth = np.asarray(Image.open(depth_path)).astype(np.uint16)
        rgb = np.asarray(Image.open(rgb_path).convert("RGB"), dtype=np.uint8)
        out.append(RawFrame(1_000_000_000 + i * period_ns, depth, rgb, (depth_path, rgb_path)))
    return out


def _typestore(ros1: bool):
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)


class _Messages:
    def __init__(self, ros1: bool, frame_id: str = "camera") -> None:
        self.ros1 = ros1
        self.frame_id = frame_id
        self.ts = _typestore(ros1)
        self.T = self.ts.types

    def header(self, stamp_ns: int):
        stamp = self.T["builtin_interfaces/msg/Time"](
            sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000
        )
        kw = {"seq": 0} if self.ros1 else {}
        return self.T["std_msgs/msg/Header"](**kw, stamp=stamp, frame_id=self.frame_id)

    def image(self, stamp_ns: int, pixels: np.ndarray, encoding: str):
        h, w = pixels.shape[:2]
        data = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
        return self.T["sensor_msgs/msg/Image"](
            header=self.header(stamp_ns),
            height=h,
            width=w,
            encoding=encoding,
            is_bigendian=0,
            step=data.size // h,
            data=data,
        )

    def compressed(self, stamp_ns: int, pixels: np.ndarray, fmt: str, frame_id: str | None = None):
        """A CompressedImage: PNG (16-bit depth after the 12-byte header) or JPEG colour."""
        import io
        import struct

        from PIL import Image

        buf = io.BytesIO()
        if pixels.dtype == np.uint16:
            Image.fromarray(pixels).save(buf, format="PNG")
            data = struct.pack("<iff", 0, 0.0, 0.0) + buf.getvalue()
        else:
            Image.fromarray(pixels).save(buf, format="PNG" if "png" in fmt else "JPEG")
            data = buf.getvalue()
        head = self.header(stamp_ns)
        if frame_id is not None:
            head.frame_id = frame_id
        return self.T["sensor_msgs/msg/CompressedImage"](
            header=head, format=fmt, data=np.frombuffer(data, np.uint8)
        )

    def info(
        self,
        stamp_ns: int,
        k: tuple[float, float, float, float],
        h: int,
        w: int,
        d=(0.0,) * 5,
        p=None,
        model="plumb_bob",
    ):
        fx, fy, cx, cy = k
        K = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], dtype=np.float64)
        roi = self.T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        )
        names = ("D", "K", "R", "P") if self.ros1 else ("d", "k", "r", "p")
        P = np.zeros(12) if p is None else np.asarray(p, np.float64)
        arrays = (np.asarray(d, np.float64), K, np.eye(3).ravel(), P)
        return self.T["sensor_msgs/msg/CameraInfo"](
            header=self.header(stamp_ns),
            height=h,
            width=w,
            distortion_model=model,
            **dict(zip(names, arrays, strict=True)),
            binning_x=0,
            binning_y=0,
            roi=roi,
        )

    def tf_message(self, stamp_ns: int, transforms: list[tuple[str, str, np.ndarray]]):
        """``tf2_msgs/TFMessage`` of ``(parent, child, child2parent (4, 4))`` at one stamp."""
        from rgbd_rbf.geometry.quaternions import matrix_to_quaternion

        T = self.T
        out = []
        for parent, child, pose in transforms:
            q = matrix_to_quaternion(pose[:3, :3])
            tx, ty, tz = (float(v) for v in pose[:3, 3])
            transform = T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=tx, y=ty, z=tz),
                rotation=T["geometry_msgs/msg/Quaternion"](
                    x=float(q[0]), y=float(q[1]), z=float(q[2]), w=float(q[3])
                ),
            )
            head = self.header(stamp_ns)
            head.frame_id = parent
            out.append(
                T["geometry_msgs/msg/TransformStamped"](
                    header=head, child_frame_id=child, transform=transform
                )
            )
        return T["tf2_msgs/msg/TFMessage"](transforms=out)

    def float32(self, value: float):
        return self.T["std_msgs/msg/Float32"](data=value)

    def serialize(self, msg) -> bytes:
        if self.ros1:
            return self.ts.serialize_ros1(msg, msg.__msgtype__)
        return self.ts.serialize_cdr(msg, msg.__msgtype__)


def write_bag(
    path: Path,
    frames: list[RawFrame],
    *,
    storage: str = "ros1",
    topics: dict[str, str] = ROS_TOPICS,
    color_encoding: str = "rgb8",
    depth_encoding: str = "16UC1",
    color_offset_ns: int = 0,
    depth_units: float | None = None,
    extra_color_topics: tuple[str, ...] = (),
    poses: list[np.ndarray] | None = None,
    static_tf: list[tuple[str, str, np.ndarray]] = (),
    pose_frames: tuple[str, str] = ("odom", "camera"),
    frame_id: str = "camera",
    color_frame_id: str | None = None,
    compressed: str | None = None,
    distortion=(0.0,) * 5,
    projection=None,
    distortion_model: str = "plumb_bob",
    camera_k: tuple[float, float, float, float] = UW_K,
    info_changes: dict[int, dict] | None = None,
    info_every_frame: bool = False,
) -> Path:
    """Write frames as a bag: ``storage`` in {"ros1", "sqlite3", "mcap"}; return its path.

    ``poses``: one ``(4, 4)`` pose per frame of ``pose_frames[1]`` in ``pose_frames[0]``,
    written on ``/tf`` at the frame's stamp; ``static_tf`` once on ``/tf_static``.
    ``compressed`` ("png" or "jpeg"): depth as ``compressedDepth`` and colour as ``compressed``
    CompressedImage (ROS 2 only). ``color_frame_id``: the colour images' frame (default the
    depth's). ``distortion`` / ``projection`` / ``distortion_model`` / ``camera_k``: the
    CameraInfo's D, P, model name and K's ``(fx, fy, cx, cy)``. ``info_changes``: frame index
    -> ``{"camera_k": …, "distortion": …, "topics": ("info", "color_info")}``, a new CameraInfo
    written on those topics just after that frame's images (as realsense-ros publishes);
    ``info_every_frame``: the CameraInfo in force written after every frame too.
    """
    pytest.importorskip("rosbags")
    ros1 = storage == "ros1"
    m = _Messages(ros1, frame_id)
    writer = _open_writer(path, storage)
    with writer:
        conns = {}
        names = {k: v for k, v in topics.items() if k != "units" or depth_units is not None}
        image = "sensor_msgs/msg/Image" if compressed is None else "sensor_msgs/msg/CompressedImage"
        kinds = {
            "depth": image,
            "color": image,
            "info": "sensor_msgs/msg/CameraInfo",
            "color_info": "sensor_msgs/msg/CameraInfo",
            "units": "std_msgs/msg/Float32",
        }
        for key, topic in names.items():
            conns[key] = writer.add_connection(topic, kinds[key], typestore=m.ts)
        for i, topic in enumerate(extra_color_topics):
            conns[f"extra{i}"] = writer.add_connection(topic, kinds["color"], typestore=m.ts)
        tf_type = "tf2_msgs/msg/TFMessage"
        if poses is not None:
            conns["tf"] = writer.add_connection("/tf", tf_type, typestore=m.ts)
        if static_tf:
            conns["tf_static"] = writer.add_connection("/tf_static", tf_type, typestore=m.ts)
        h, w = frames[0].depth_mm.shape
        t0 = frames[0].stamp_ns
        calibration = {key: (camera_k, distortion) for key in ("info", "color_info")}

        def write_infos(stamp_ns: int, keys=("info", "color_info")) -> None:
            for key in keys:
                if key in conns:
                    k, d = calibration[key]
                    info = m.info(stamp_ns, k, h, w, d, projection, distortion_model)
                    writer.write(conns[key], stamp_ns, m.serialize(info))

        write_infos(t0)
        if depth_units is not None:
            writer.write(conns["units"], t0, m.serialize(m.float32(depth_units)))
        if static_tf:
            writer.write(conns["tf_static"], t0, m.serialize(m.tf_message(t0, list(static_tf))))
        for k, f in enumerate(frames):
            if poses is not None:
                tf = m.tf_message(f.stamp_ns, [(*pose_frames, poses[k])])
                writer.write(conns["tf"], f.stamp_ns, m.serialize(tf))
            depth = f.depth_mm
            if depth_encoding == "32FC1":
                depth = f.depth_mm.astype(np.float32) / np.float32(1000)
            color = f.rgb[..., ::-1] if color_encoding == "bgr8" else f.rgb
            tc = f.stamp_ns + color_offset_ns
            if compressed is None:
                depth_msg = m.image(f.stamp_ns, depth, depth_encoding)
                color_msg = m.image(tc, color, color_encoding)
                if color_frame_id is not None:
                    color_msg.header.frame_id = color_frame_id
            else:
                depth_msg = m.compressed(f.stamp_ns, f.depth_mm, "16UC1; compressedDepth png")
                fmt = f"rgb8; {compressed} compressed bgr8"
                color_msg = m.compressed(tc, f.rgb, fmt, color_frame_id)
            writer.write(conns["depth"], f.stamp_ns, m.serialize(depth_msg))
            for key in ["color", *(k for k in conns if k.startswith("extra"))]:
                writer.write(conns[key], tc, m.serialize(color_msg))
            change = (info_changes or {}).get(k)
            if change is not None:
                keys = change.get("topics", ("info", "color_info"))
                for key in keys:
                    old_k, old_d = calibration[key]
                    calibration[key] = (change.get("camera_k", old_k),
                                        change.get("distortion", old_d))  # fmt: skip
                write_infos(f.stamp_ns, keys)
            elif info_every_frame:
                write_infos(f.stamp_ns)
    return path


def _open_writer(path: Path, storage: str):
    if storage == "ros1":
        from rosbags.rosbag1 import Writer

        return Writer(path)
    from rosbags.rosbag2 import StoragePlugin, Writer

    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    return Writer(path, version=9, storage_plugin=plugin)


def write_images(
    path: Path,
    images: list[tuple[int, np.ndarray, np.ndarray | None]],
    infos: list[tuple[int, tuple[float, float, float, float], int, int]],
    *,
    damage=None,
    storage: str = "ros1",
) -> Path:
    """Write ``(stamp_ns, depth_mm, rgb or None)`` images and ``(stamp_ns, K, h, w)`` infos.

    ``damage(k, depth_msg)`` may change the k-th depth message before it is written (its
    data, step or size), as a faulty driver or a cut recording would.
    """
    pytest.importorskip("rosbags")
    m = _Messages(storage == "ros1")
    writer = _open_writer(path, storage)
    with writer:
        image, info = "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo"
        depth_conn = writer.add_connection(ROS_TOPICS["depth"], image, typestore=m.ts)
        color_conn = writer.add_connection(ROS_TOPICS["color"], image, typestore=m.ts)
        info_conn = writer.add_connection(ROS_TOPICS["info"], info, typestore=m.ts)
        for stamp_ns, k, h, w in infos:
            writer.write(info_conn, stamp_ns, m.serialize(m.info(stamp_ns, k, h, w)))
        for n, (stamp_ns, depth_mm, rgb) in enumerate(images):
            depth = m.image(stamp_ns, depth_mm, "16UC1")
            if damage is not None:
                damage(n, depth)
            writer.write(depth_conn, stamp_ns, m.serialize(depth))
            if rgb is not None:
                writer.write(color_conn, stamp_ns, m.serialize(m.image(stamp_ns, rgb, "rgb8")))
    return path
