"""The live node's input side without ROS: decoding, checks against CameraInfo, pairing."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.errors import InputError
from rgbd_rbf.ros._inputs import CameraInput, Stamped, StampPairer, decode, frame_of
from rgbd_rbf.ros.typestore import detection_typestore

IMAGE, INFO, COMPRESSED = (
    "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo", "sensor_msgs/msg/CompressedImage",
)  # fmt: skip


def _types():
    return detection_typestore().types


def _header(ns: int):
    t = _types()
    sec, nanosec = divmod(ns, 1_000_000_000)
    stamp = t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return t["std_msgs/msg/Header"](stamp=stamp, frame_id="camera")


def _raw(msg) -> bytes:
    return bytes(detection_typestore().serialize_cdr(msg, msg.__msgtype__))


def _image(array: np.ndarray, encoding: str, ns: int = 5) -> Stamped:
    msg = _types()[IMAGE](
        header=_header(ns), height=array.shape[0], width=array.shape[1], encoding=encoding,
        is_bigendian=0, step=array.strides[0],
        data=np.frombuffer(np.ascontiguousarray(array).tobytes(), np.uint8),
    )  # fmt: skip
    return Stamped(ns, "camera", IMAGE, _raw(msg))


def _info(h: int, w: int) -> bytes:
    t = _types()
    roi = t["sensor_msgs/msg/RegionOfInterest"](
        x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
    )
    msg = t[INFO](
        header=_header(0), height=h, width=w, distortion_model="plumb_bob", d=np.zeros(5),
        k=np.array([570.3, 0, w / 2, 0, 570.3, h / 2, 0, 0, 1.0]), r=np.eye(3).ravel(),
        p=np.zeros(12), binning_x=0, binning_y=0, roi=roi,
    )  # fmt: skip
    return _raw(msg)


@pytest.fixture
def camera() -> CameraInput:
    cam = CameraInput("/depth/image", "/color/image", "/depth/camera_info")
    cam.set_info(_info(4, 6))
    return cam


def _depth_mm() -> np.ndarray:
    depth = np.full((4, 6), 1000, np.uint16)
    depth[0, 0] = 0
    return depth


def test_a_good_pair_is_a_frame_in_metres(camera):
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[..., 2] = 255
    frame = frame_of(camera, _image(_depth_mm(), "16UC1"), _image(rgb[..., ::-1], "bgr8"))
    assert frame.depth[1, 1] == np.float32(1.0) and np.isnan(frame.depth[0, 0])
    assert frame.color[0, 0].tolist() == [0, 0, 255]  # stored as bgr8, read back as RGB
    assert (frame.intrinsics.width, frame.intrinsics.height) == (6, 4)


def test_missing_camera_info_names_both_topics():
    cam = CameraInput("/depth/image", "/color/image", "/depth/camera_info")
    with pytest.raises(InputError, match=r"/depth/image: no CameraInfo received on /depth/cam"):
        frame_of(cam, _image(_depth_mm(), "16UC1"), None)


def test_wrong_encoding_names_the_topic(camera):
    with pytest.raises(InputError, match=r"^/depth/image: .*'mono8'"):
        frame_of(camera, _image(_depth_mm().astype(np.uint8), "mono8"), None)


def test_size_disagreeing_with_camera_info(camera):
    with pytest.raises(InputError, match=r"/depth/image: image is 3×2 but .* says 6×4"):
        frame_of(camera, _image(np.ones((2, 3), np.uint16), "16UC1"), None)


def test_all_nan_depth(camera):
    nan = np.full((4, 6), np.nan, np.float32)
    with pytest.raises(InputError, match=r"/depth/image: no valid depth reading"):
        frame_of(camera, _image(nan, "32FC1"), None)


def test_colour_of_another_size(camera):
    with pytest.raises(InputError, match=r"/color/image: image is 3×2 but depth is 6×4"):
        frame_of(
            camera, _image(_depth_mm(), "16UC1"), _image(np.zeros((2, 3, 3), np.uint8), "rgb8")
        )


def test_broken_compressed_colour_names_the_topic(camera):
    t = _types()
    data = np.frombuffer(b"\x89PNG\r\n\x1a\n" + bytes(200), np.uint8)
    msg = t[COMPRESSED](header=_header(5), format="rgb8; png compressed rgb8", data=data)
    broken = Stamped(5, "camera", COMPRESSED, _raw(msg))
    with pytest.raises(InputError, match=r"^/color/image: compressed colour image .*cannot decode"):
        frame_of(camera, _image(_depth_mm(), "16UC1"), broken)


def test_compressed_colour_decodes(camera):
    buf = io.BytesIO()
    Image.fromarray(np.full((4, 6, 3), 7, np.uint8)).save(buf, format="PNG")
    msg = _types()[COMPRESSED](header=_header(5), format="rgb8; png compressed rgb8",
                               data=np.frombuffer(buf.getvalue(), np.uint8))  # fmt: skip
    frame = frame_of(camera, _image(_depth_mm(), "16UC1"), Stamped(5, "c", COMPRESSED, _raw(msg)))
    assert frame.color.shape == (4, 6, 3) and int(frame.color.max()) == 7


@pytest.mark.parametrize(
    ("k", "match"), [(np.zeros(9), "is not a pinhole camera matrix"), (None, "is empty")]
)
def test_bad_camera_info(k, match):
    cam = CameraInput("/depth/image", "/color/image", "/depth/camera_info")
    raw = _info(4, 6) if k is None else None
    if k is None:  # an empty image size
        raw = _info(0, 0)
    else:
        msg = detection_typestore().deserialize_cdr(_info(4, 6), INFO)
        msg.k = k
        raw = _raw(msg)
    with pytest.raises(InputError, match=f"/depth/camera_info: .*{match}"):
        cam.set_info(raw)


def test_undecodable_bytes_name_the_topic():
    with pytest.raises(InputError, match=r"^/depth/image: cannot decode the sensor_msgs/msg/Image"):
        decode(b"\x00\x01\x00\x00\x05", IMAGE, "/depth/image")


def test_pairer_pairs_by_stamp_and_stays_bounded():
    pairer = StampPairer(0.01, queue_size=3)

    def s(t):
        return Stamped(t, "camera", IMAGE, b"")

    for t in range(10):  # ten colour images at 30 Hz: three kept
        pairer.add_color(s(t * 33_000_000))
    assert len(pairer.colors) == 3
    _, color = pairer.add_depth(s(9 * 33_000_000 + 4_000_000))
    assert color.stamp_ns == 9 * 33_000_000
    assert pairer.add_depth(s(10**12)) is None  # no colour near: waits
    assert pairer.add_depth(s(2 * 10**12)) is None  # a newer one replaces it, counted
    assert pairer.unpaired == 1
    assert pairer.add_color(s(2 * 10**12 + 1))[0].stamp_ns == 2 * 10**12


@pytest.mark.parametrize(("slop", "size", "match"), [(-1.0, 3, "slop"), (0.02, 0, "sync_queue")])
def test_pairer_checks_its_parameters(slop, size, match):
    with pytest.raises(InputError, match=match):
        StampPairer(slop, size)
