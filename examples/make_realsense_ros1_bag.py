"""Write ``tests/data/realsense/desk_rs_v3.bag``: a MIMIC of an old RealSense ROS 1 recording.

    .venv/bin/python examples/make_realsense_ros1_bag.py   (the package installed with
                                                           its extra ``bags``: rosbags)

librealsense before 2.55 recorded ROS 1 ``.bag`` files (its "file version 3" layout, written by
``src/media/ros/ros_writer.cpp``); no such version can be installed here (pip has only
pyrealsense2 ≥ 2.55 wheels, which write rosbag2 ``.db3``), so this file is NOT written by
librealsense: rosbags' ROS 1 writer lays out, topic by topic and type by type, what that
writer wrote, with the frames, intrinsics, depth units and extrinsics of
``tests/data/realsense/desk_rs.db3`` — which librealsense 2.59 did write
(``examples/make_realsense_bag.py``) from two real UW desk_1 frames. What the old layout has:

* ``/file_version`` (``std_msgs/UInt32`` 3); ``/device_0/info`` and ``…/sensor_N/info``
  (``diagnostic_msgs/KeyValue``); ``…/Depth_0/info`` (``realsense_msgs/StreamInfo``);
* ``/device_0/sensor_0/Depth_0/info/camera_info`` (``sensor_msgs/CameraInfo``: ``K``, ``D``
  and ``distortion_model`` = librealsense's name, ``R`` and ``P`` left zero), colour alike;
* ``/device_0/sensor_0/option/Depth Units/value`` (``std_msgs/Float32``, metres per unit,
  a space in the name) and ``…/description`` (``std_msgs/String``);
* ``/device_0/sensor_0/Depth_0/image/data`` (``sensor_msgs/Image`` ``mono16`` = z16) and
  ``/device_0/sensor_1/Color_0/image/data`` (``rgb8``), header stamp = the frame's
  timestamp, ``frame_id`` left EMPTY (the writer never sets it), ``seq`` = frame number;
  ``…/image/metadata`` (``KeyValue``);
* ``…/Depth_0/tf/0`` and ``…/Color_0/tf/0`` (``geometry_msgs/Transform``: the stream's
  extrinsics from the reference stream 0, ``p_stream = R p_ref + t``, the rotation as the
  quaternion of librealsense's column-major matrix), once, at time 0.

Chunks are LZ4-compressed, as librealsense's recorder does with compression on.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.rosbag1 import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "tests/data/realsense/desk_rs.db3"
OUT = ROOT / "tests/data/realsense/desk_rs_v3.bag"
STREAM_INFO = "uint32 fps\nstring encoding\nbool is_recommended\n"
DEPTH, COLOR = "/device_0/sensor_0/Depth_0", "/device_0/sensor_1/Color_0"


def _source() -> dict[str, list]:
    """The librealsense-written recording's messages by topic (its images decoded)."""
    out: dict[str, list] = {}
    store = get_typestore(Stores.ROS2_HUMBLE)
    with AnyReader([SOURCE], default_typestore=store) as reader:  # rosbags reads a bare .db3
        for conn, t_ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic.endswith("compressed"):
                msg = (msg, _png_color(msg))
            out.setdefault(conn.topic, []).append((t_ns, msg))
    return out


def _png_color(msg) -> np.ndarray:
    """The RGB pixels of a librealsense ``compressed`` colour message."""
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(bytes(msg.data))).convert("RGB"))


def _png_depth(msg) -> np.ndarray:
    """The z16 units of a librealsense ``compressedDepth png`` message."""
    from PIL import Image

    data = bytes(msg.data)
    return np.asarray(Image.open(io.BytesIO(data[data.index(b"\x89PNG") :]))).astype(np.uint16)


def _extrinsics(text: str) -> tuple[np.ndarray, np.ndarray]:
    fields = dict(part.split("=", 1) for part in text.split(";") if part)
    rotation = np.array([float(v) for v in fields["rotation"].split(",")]).reshape(3, 3).T
    return rotation, np.array([float(v) for v in fields["translation"].split(",")])


def main() -> None:
    src = _source()
    ts = get_typestore(Stores.ROS1_NOETIC)
    ts.register(get_types_from_msg(STREAM_INFO, "realsense_msgs/msg/StreamInfo"))
    T = ts.types
    from rgbd_rbf.geometry.quaternions import matrix_to_quaternion

    OUT.unlink(missing_ok=True)
    writer = Writer(OUT)
    writer.set_compression(Writer.CompressionFormat.LZ4)
    with writer:
        conns: dict[str, object] = {}

        def write(topic: str, t_ns: int, msg) -> None:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msg.__msgtype__, typestore=ts)
            writer.write(conns[topic], t_ns, ts.serialize_ros1(msg, msg.__msgtype__))

        kv = T["diagnostic_msgs/msg/KeyValue"]
        write("/file_version", 0, T["std_msgs/msg/UInt32"](data=3))
        for key, value in (("Name", "Software-Device"), ("Firmware Version", "0.0.0")):
            write("/device_0/info", 0, kv(key=key, value=value))
        for sensor, name in (("sensor_0", "Stereo Module"), ("sensor_1", "RGB Camera")):
            write(f"/device_0/{sensor}/info", 0, kv(key="Name", value=name))
        units = float(src["/device_0/sensor_0/option/Depth_Units/value"][0][1].data)
        write("/device_0/sensor_0/option/Depth Units/value", 0, T["std_msgs/msg/Float32"](units))
        about = T["std_msgs/msg/String"]("Number of meters represented by a single depth unit")
        write("/device_0/sensor_0/option/Depth Units/description", 0, about)
        for stream, encoding in ((DEPTH, "mono16"), (COLOR, "rgb8")):
            info = T["realsense_msgs/msg/StreamInfo"](fps=30, encoding=encoding,
                                                       is_recommended=True)  # fmt: skip
            write(f"{stream}/info", 0, info)
            cam = src[f"{stream}/image/camera_info"][0][1]
            zero = np.zeros(9)
            roi = T["sensor_msgs/msg/RegionOfInterest"](0, 0, 0, 0, False)
            head = T["std_msgs/msg/Header"](0, T["builtin_interfaces/msg/Time"](0, 0), "")
            write(f"{stream}/info/camera_info", 0, T["sensor_msgs/msg/CameraInfo"](
                header=head, height=cam.height, width=cam.width, distortion_model="Brown Conrady",
                D=np.asarray(cam.d, np.float64), K=np.asarray(cam.k, np.float64), R=zero,
                P=np.zeros(12), binning_x=0, binning_y=0, roi=roi))  # fmt: skip
            rotation, translation = _extrinsics(src[f"{stream}/tf/ref_1"][0][1].data)
            q = matrix_to_quaternion(rotation)
            write(f"{stream}/tf/0", 0, T["geometry_msgs/msg/Transform"](
                T["geometry_msgs/msg/Vector3"](*map(float, translation)),
                T["geometry_msgs/msg/Quaternion"](*map(float, q))))  # fmt: skip
        frames = [(DEPTH, "data/compressedDepth", "mono16"), (COLOR, "data/compressed", "rgb8")]
        for stream, suffix, encoding in frames:
            for number, (t_ns, msg) in enumerate(src[f"{stream}/image/{suffix}"]):
                if encoding == "mono16":
                    pixels, header = _png_depth(msg), msg.header
                else:
                    pixels, header = msg[1], msg[0].header
                stamp = T["builtin_interfaces/msg/Time"](header.stamp.sec, header.stamp.nanosec)
                data = np.ascontiguousarray(pixels).view(np.uint8).reshape(-1)
                image = T["sensor_msgs/msg/Image"](
                    header=T["std_msgs/msg/Header"](number, stamp, ""),
                    height=pixels.shape[0], width=pixels.shape[1], encoding=encoding,
                    is_bigendian=0, step=data.size // pixels.shape[0], data=data)  # fmt: skip
                write(f"{stream}/image/data", t_ns, image)
                write(f"{stream}/image/metadata", t_ns, kv(key="frame_timestamp",
                                                          value=str(t_ns / 1e6)))  # fmt: skip
    print(f"{OUT}: {OUT.stat().st_size} bytes")


if __name__ == "__main__":
    main()
