"""Write ``tests/data/realsense/desk_rs.db3`` with librealsense's own recorder from real frames.

    python -m venv /tmp/rs && /tmp/rs/bin/pip install pyrealsense2 numpy pillow
    /tmp/rs/bin/python examples/make_realsense_bag.py ../shared/data

(pyrealsense2 is not a dependency of rgbd-rbf: it is needed only to make this file; 2.59.1's
wheel for CPython 3.11 / manylinux x86_64 made the one in the repository, and librealsense
≥ 2.57 records a rosbag2 sqlite3 file, ``.db3``, where older versions wrote a ROS 1 ``.bag``.)

pyrealsense2's ``software_device`` is given a depth sensor and a colour sensor with the
streams a D400 camera would have, and ``rs.recorder`` writes what they receive, exactly as it
records a real camera (its own topics, options, extrinsics, file format). The frames are
desk_1 frames 1 and 3, halved to 320×240 (every second pixel: fx, fy, cx, cy halved):

* depth, z16 with depth units 0.0001 m (100 µm, not the 1 mm a reader might assume);
* colour, rgb8, from a *different* camera, as on a RealSense: 25 mm to the right of the
  depth camera (the recorded depth → colour extrinsics) with its own intrinsics, rendered
  from the real frame's points with a z-buffer; colour is therefore NOT registered to depth
  and a reader must align it through the extrinsics (or refuse it).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pyrealsense2 as rs
from PIL import Image

DESK1 = "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"
W, H = 320, 240
DEPTH_K = (285.15, 285.15, 159.5, 119.5)  # UW Kinect (570.3, 319, 239) halved
COLOR_K = (300.0, 300.0, 162.0, 121.0)
BASELINE = 0.025  # metres, colour camera to the right (+x) of the depth camera
UNITS = 0.0001  # metres per depth unit


def intrinsics(k: tuple[float, float, float, float]) -> rs.intrinsics:
    out = rs.intrinsics()
    out.width, out.height = W, H
    out.fx, out.fy, out.ppx, out.ppy = k
    out.model = rs.distortion.none
    out.coeffs = [0.0] * 5
    return out


def render_colour(depth_m: np.ndarray, rgb: np.ndarray) -> np.ndarray:
    """The colour camera's image of the depth frame's points (z-buffer, 2×2 splat)."""
    fx, fy, cx, cy = DEPTH_K
    rows, cols = np.nonzero(depth_m > 0)
    z = depth_m[rows, cols]
    x, y = (cols - cx) * z / fx - BASELINE, (rows - cy) * z / fy  # in the colour camera
    gx, gy, gcx, gcy = COLOR_K
    u = np.floor(gx * x / z + gcx).astype(int)
    v = np.floor(gy * y / z + gcy).astype(int)
    out = np.zeros((H, W, 3), np.uint8)
    best = np.full((H, W), np.inf)
    for i in np.argsort(-z):  # far first: the nearest is written last
        for du in (0, 1):
            for dv in (0, 1):
                uu, vv = u[i] + du, v[i] + dv
                if 0 <= uu < W and 0 <= vv < H and z[i] <= best[vv, uu]:
                    best[vv, uu] = z[i]
                    out[vv, uu] = rgb[rows[i], cols[i]]
    return out


def video_stream(kind, uid: int, fmt, bpp: int, k) -> rs.video_stream:
    vs = rs.video_stream()
    vs.type, vs.index, vs.uid, vs.width, vs.height = kind, 0, uid, W, H
    vs.fps, vs.bpp, vs.fmt, vs.intrinsics = 30, bpp, fmt, intrinsics(k)
    return vs


def main(shared: Path, out: Path) -> None:
    dev = rs.software_device()
    depth_sensor, color_sensor = dev.add_sensor("Stereo Module"), dev.add_sensor("RGB Camera")
    depth_profile = depth_sensor.add_video_stream(
        video_stream(rs.stream.depth, 0, rs.format.z16, 2, DEPTH_K)
    )
    color_profile = color_sensor.add_video_stream(
        video_stream(rs.stream.color, 1, rs.format.rgb8, 3, COLOR_K)
    )
    depth_sensor.add_read_only_option(rs.option.depth_units, UNITS)
    ext = rs.extrinsics()
    ext.rotation = [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0]
    # librealsense's extrinsics "from depth to colour" map a depth-frame point into the colour
    # frame: p_color = R @ p_depth + t. The colour camera sits +25 mm along x, so a point's
    # x in the colour frame is x_depth − 25 mm: t = (−0.025, 0, 0).
    ext.translation = [-BASELINE, 0.0, 0.0]
    depth_profile.register_extrinsics_to(color_profile, ext)
    recorder = rs.recorder(str(out), dev)
    depth_sensor.open(depth_profile)
    color_sensor.open(color_profile)
    syncer = rs.syncer()
    depth_sensor.start(syncer)
    color_sensor.start(syncer)
    for i, n in enumerate((1, 3)):
        folder = shared / DESK1
        depth_mm = np.asarray(Image.open(folder / f"desk_1_{n}_depth.png"))[::2, ::2]
        rgb = np.asarray(Image.open(folder / f"desk_1_{n}.png").convert("RGB"))[::2, ::2]
        depth_m = depth_mm.astype(np.float64) / 1000.0
        z16 = np.round(depth_m / UNITS).astype(np.uint16)
        colour = render_colour(depth_m, rgb)
        t_ms = 1000.0 + i * 1000.0 / 30
        for sensor, profile, pixels, bpp in (
            (depth_sensor, depth_profile, z16, 2),
            (color_sensor, color_profile, colour, 3),
        ):
            frame = rs.software_video_frame()
            frame.pixels = np.ascontiguousarray(pixels).tobytes()
            frame.stride, frame.bpp = W * bpp, bpp
            frame.timestamp, frame.frame_number = t_ms, i
            frame.domain = rs.timestamp_domain.hardware_clock
            frame.profile = profile.as_video_stream_profile()
            if sensor is depth_sensor:
                frame.depth_units = UNITS
            sensor.on_video_frame(frame)
    for sensor in (depth_sensor, color_sensor):
        sensor.stop()
        sensor.close()
    del recorder  # the bag is finished when the recorder goes


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("../shared/data"),
         Path(__file__).resolve().parents[1] / "tests/data/realsense/desk_rs.db3")  # fmt: skip
