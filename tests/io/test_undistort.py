"""io._undistort: maps checked against OpenCV, exact geometry, and a real frame distorted."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.io._undistort import rectification, undistortion

W, H = 640, 480
K = np.array([[570.3, 0.0, 319.0], [0.0, 570.3, 239.0], [0.0, 0.0, 1.0]])  # UW Kinect
P = np.array([[540.0, 0.0, 322.0, 0.0], [0.0, 545.0, 236.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
# barrel distortion of the size ROS calibrations of wide lenses give (5 and 8 coefficients)
DISTORTIONS = {
    "plumb_bob": (-0.28, 0.09, 0.001, -0.0005, -0.012),
    "rational_polynomial": (0.9, -0.3, 0.001, -0.0005, 0.02, 1.2, -0.1, 0.05),
    "Brown Conrady": (-0.28, 0.09, 0.001, -0.0005, -0.012),  # librealsense's name for it
}


def _rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    from rgbd_rbf.geometry.quaternions import quaternion_to_matrix

    angle = np.sqrt(rx * rx + ry * ry + rz * rz)
    axis = np.array([rx, ry, rz]) / angle
    return np.asarray(quaternion_to_matrix([*(axis * np.sin(angle / 2)), np.cos(angle / 2)]))


ROTATIONS = {"identity": np.eye(3), "stereo": _rotation(0.01, -0.02, 0.005)}


def _map(model: str, r: np.ndarray, p: np.ndarray = P):
    return undistortion(model, DISTORTIONS[model], tuple(K.ravel()), tuple(r.ravel()),
                        tuple(p.ravel()), W, H)  # fmt: skip


@pytest.mark.parametrize("model", sorted(DISTORTIONS))
@pytest.mark.parametrize("rotation", sorted(ROTATIONS))
def test_map_equals_opencv(model, rotation):
    """cv2.initUndistortRectifyMap + remap(INTER_NEAREST) on an image of pixel indices: the
    same raw pixel for every rectified pixel, but for OpenCV's float32 map landing on a
    half pixel (a rounding tie), where the two pick neighbours."""
    cv2 = pytest.importorskip("cv2", reason="opencv-python-headless (test extra) not installed")
    r = ROTATIONS[rotation]
    ours = _map(model, r)
    mx, my = cv2.initUndistortRectifyMap(K, np.array(DISTORTIONS[model]), r, P[:, :3], (W, H),
                                         cv2.CV_32FC1)  # fmt: skip
    _assert_same_as_opencv(ours, mx, my)
    assert ours.camera.fx == 540.0 and ours.camera.cy == 236.0  # the rectified camera is P's


def _assert_same_as_opencv(ours, mx: np.ndarray, my: np.ndarray) -> None:
    """Our map equals OpenCV's float32 map remapped INTER_NEAREST on an image of pixel
    indices, but for rounding ties (OpenCV's map within 1e-3 of a half pixel), where the two
    pick neighbouring pixels; at most 2 pixels in 10,000 differ."""
    import cv2

    index = np.arange(W * H, dtype=np.float32).reshape(H, W)  # exact in float32 (< 2**24)
    ref = cv2.remap(index, mx, my, cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                    borderValue=-1).ravel().astype(np.int64)  # fmt: skip
    got = np.where(ours.inside, ours.source, -1)
    differ = np.flatnonzero(got != ref)
    assert len(differ) <= 2e-4 * W * H
    assert (~ours.inside).sum() > 0  # some rectified pixels see nothing of the raw image
    ties = np.minimum(np.abs(mx.ravel()[differ] % 1 - 0.5), np.abs(my.ravel()[differ] % 1 - 0.5))
    assert (ties < 1e-3).all()
    inside = (got[differ] >= 0) & (ref[differ] >= 0)
    rows, cols = np.divmod(got[differ][inside], W)
    rrows, rcols = np.divmod(ref[differ][inside], W)
    assert (np.abs(rows - rrows) <= 1).all() and (np.abs(cols - rcols) <= 1).all()


def _distort_reference(points: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Raw pixel ``(N, 2)`` of camera-frame points: the textbook model, written out here."""
    x, y = points[:, 0] / points[:, 2], points[:, 1] / points[:, 2]
    k1, k2, p1, p2, k3, k4, k5, k6 = np.concatenate([d, np.zeros(8 - d.size)])
    r2 = x**2 + y**2
    radial = (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x**2)
    yd = y * radial + p1 * (r2 + 2 * y**2) + 2 * p2 * x * y
    return np.stack([K[0, 0] * xd + K[0, 2], K[1, 1] * yd + K[1, 2]], axis=1)


@pytest.mark.parametrize("model", sorted(DISTORTIONS))
@pytest.mark.parametrize("rotation", sorted(ROTATIONS))
def test_exact_geometry_on_synthetic_points(model, rotation):
    """3-D points seen at integer pixels of the rectified camera (P, R): the map sends each
    pixel to where the distorted camera (K, D) sees the point, rounded."""
    rng = np.random.default_rng(7)
    r = ROTATIONS[rotation]
    ours = _map(model, r)
    u, v = rng.integers(40, W - 40, 500), rng.integers(40, H - 40, 500)
    z = rng.uniform(0.5, 4.0, 500)
    in_rect = np.stack([(u - P[0, 2]) / P[0, 0] * z, (v - P[1, 2]) / P[1, 1] * z, z], axis=1)
    in_camera = in_rect @ r  # p_rect = R @ p_camera
    raw = _distort_reference(in_camera, np.array(DISTORTIONS[model]))
    inside = ours.inside[v * W + u]
    expected = np.rint(raw[:, 1]) * W + np.rint(raw[:, 0])
    assert inside.mean() > 0.95
    assert (ours.source[v * W + u][inside] == expected[inside]).all()


def _undistort_reference(raw_uv: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Normalized undistorted coordinates of raw pixels (fixed-point inversion, checked)."""
    xd = (raw_uv[:, 0] - K[0, 2]) / K[0, 0]
    yd = (raw_uv[:, 1] - K[1, 2]) / K[1, 1]
    x, y = xd.copy(), yd.copy()
    k1, k2, p1, p2, k3 = d[:5]
    for _ in range(50):
        r2 = x**2 + y**2
        radial = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
        dx, dy = 2 * p1 * x * y + p2 * (r2 + 2 * x**2), p1 * (r2 + 2 * y**2) + 2 * p2 * x * y
        x, y = (xd - dx) / radial, (yd - dy) / radial
    back = _distort_reference(np.stack([x, y, np.ones_like(x)], axis=1), d)
    assert np.abs(back - raw_uv).max() < 1e-6  # converged
    return np.stack([x, y], axis=1)


def _distorted_frame(depth: np.ndarray, rgb: np.ndarray, d: np.ndarray):
    """What a camera with K and D would have recorded of a real pinhole frame (nearest)."""
    rows, cols = np.mgrid[0:H, 0:W]
    xy = _undistort_reference(np.stack([cols.ravel(), rows.ravel()], 1).astype(float), d)
    u = np.rint(K[0, 0] * xy[:, 0] + K[0, 2]).astype(int)
    v = np.rint(K[1, 1] * xy[:, 1] + K[1, 2]).astype(int)
    seen = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    raw_depth = np.zeros(H * W, depth.dtype)
    raw_rgb = np.zeros((H * W, 3), np.uint8)
    raw_depth[seen] = depth[v[seen], u[seen]]
    raw_rgb[seen] = rgb[v[seen], u[seen]]
    return raw_depth.reshape(H, W), raw_rgb.reshape(H, W, 3)


@pytest.mark.real
@pytest.mark.shared
def test_real_frame_distorted_then_read_back(shared_data, tmp_path):
    """A real UW desk_1 frame re-recorded through a plumb_bob lens (K, D, P = 0): the bag
    reader undistorts it back to the original pixels, depth and colour."""
    from _bag_writer import RawFrame, desk1_frames, write_bag
    from rgbd_rbf.io import read_bag_frames

    d = np.array(DISTORTIONS["plumb_bob"])
    (real,) = desk1_frames(shared_data, numbers=(1,))
    raw_depth, raw_rgb = _distorted_frame(real.depth_mm, real.rgb, d)
    frames = [RawFrame(real.stamp_ns, raw_depth, raw_rgb)]
    bag = write_bag(tmp_path / "distorted", frames, storage="mcap", distortion=tuple(d))
    undistortion.cache_clear()
    ((_, frame),) = list(read_bag_frames(bag))
    assert undistortion.cache_info().misses == 1  # one map for the recording's camera
    truth = real.depth_mm.astype(np.float32) / np.float32(1000)  # as the reader divides
    truth[real.depth_mm == 0] = np.nan
    both = np.isfinite(truth) & np.isfinite(frame.depth)
    assert both.sum() > 0.6 * H * W
    # nearest neighbour twice (distorting, undistorting) moves a pixel by at most one: every
    # pixel read back is its own original value or one of its 8 neighbours', exactly
    assert np.mean(frame.depth[both] == truth[both]) > 0.9
    assert _near_original(frame.depth, truth)[both].all()
    assert np.mean(np.all(frame.color == real.rgb, axis=-1)[both]) > 0.8  # texture: fewer ties
    assert _near_original(frame.color, real.rgb)[both].all()
    # read as a pinhole image (intrinsics given by hand: no undistortion) it is not
    from rgbd_rbf.io import CameraIntrinsics

    pinhole = CameraIntrinsics(570.3, 570.3, 319.0, 239.0, W, H)
    ((_, plain),) = list(read_bag_frames(bag, intrinsics=pinhole))
    both = np.isfinite(truth) & np.isfinite(plain.depth)
    assert _near_original(plain.depth, truth)[both].mean() < 0.5


def _near_original(image: np.ndarray, original: np.ndarray) -> np.ndarray:
    """``(H, W)`` bool: the pixel equals the original at itself or one of its 8 neighbours."""
    pad = [(1, 1), (1, 1)] + [(0, 0)] * (image.ndim - 2)
    padded = np.pad(original, pad, constant_values=-1)
    near = np.zeros(image.shape[:2], bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shifted = padded[1 + dy : 1 + dy + H, 1 + dx : 1 + dx + W]
            equal = shifted == image
            near |= equal.all(axis=-1) if image.ndim == 3 else equal
    return near


def _info(model: str, d, width=W, height=H, p=None, k=K):
    from types import SimpleNamespace

    return SimpleNamespace(k=list(np.ravel(k)), d=list(d), r=list(np.eye(3).ravel()),
                           p=list(np.zeros(12) if p is None else np.ravel(p)),
                           distortion_model=model, width=width, height=height)  # fmt: skip


def test_rectification_refusals():
    with pytest.raises(InputError, match=r"^x\.bag: /c/info \(for /c/image_raw\): distortion "
                       r"model 'double_sphere' is not one rgbd-rbf undistorts \(plumb_bob, "
                       r"rational_polynomial, equidistant, Brown Conrady, .*\); record the "
                       r"rectified topic"):  # fmt: skip
        rectification(_info("double_sphere", (0.1, 0, 0, 0)), "/c/info", "/c/image_raw", "x.bag")
    with pytest.raises(InputError, match=r"rational_polynomial distortion needs 8 coefficients; "
                                         r"D has 5"):  # fmt: skip
        rectification(_info("rational_polynomial", (0.1, 0, 0, 0, 0)), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"gives no image size \(0 × 0\): cannot undistort"):
        rectification(_info("plumb_bob", (0.1,) * 5, 0, 0), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"K, R or P are not 3×3"):
        rectification(_info("plumb_bob", (0.1,) * 5, k=np.zeros(9)), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"D, R or P hold NaN"):
        rectification(_info("plumb_bob", (np.nan,) * 5), "/c/i", "/c/img", "b")
    # zero D (any model name) and rectified topics need no map
    cam, none = rectification(_info("equidistant", (0.0,) * 4), "/c/i", "/c/img", "b")
    assert none is None and cam.fx == 570.3
    cam, none = rectification(_info("equidistant", (0.1,) * 4, p=P), "/c/i", "/c/image_rect", "b")
    assert none is None and cam.fx == 540.0


def test_apply_checks_the_image_size_and_fills():
    ours = _map("plumb_bob", np.eye(3))
    with pytest.raises(InputError, match=r"^depth /d is \(2, 3\) \(H, W\) but its CameraInfo "
                                         r"describes a \(480, 640\) image"):  # fmt: skip
        ours.apply(np.zeros((2, 3)), np.nan, "depth /d")
    out = ours.apply(np.ones((H, W), np.float32), np.nan)
    assert out.dtype == np.float32
    assert np.isnan(out).sum() == (~ours.inside).sum() > 0
    colour = ours.apply(np.full((H, W, 3), 200, np.uint8), 0)
    assert (colour.reshape(-1, 3)[~ours.inside] == 0).all()
    assert (colour.reshape(-1, 3)[ours.inside] == 200).all()


def test_the_map_is_cached_and_the_cache_bounded():
    undistortion.cache_clear()
    first = _map("plumb_bob", np.eye(3))
    assert _map("plumb_bob", np.eye(3)) is first  # same CameraInfo: same map, not recomputed
    for fx in np.linspace(500, 600, 12):  # 12 other cameras
        _map("plumb_bob", np.eye(3), P * [[fx / 540], [1], [1]])
    info = undistortion.cache_info()
    assert info.currsize <= info.maxsize == 8


@pytest.mark.real
@pytest.mark.shared
def test_distorted_colour_camera_undistorted_before_alignment(shared_data, tmp_path):
    """Colour from its own camera (frame ``rgb``, joined to the depth's ``camera`` by
    ``/tf_static``, as ROS drivers publish), both cameras recorded through the same plumb_bob
    lens: the colour is undistorted with its own CameraInfo, then aligned; it lands on the
    original pixels (or a neighbour's), as when the cameras share a frame."""
    from _bag_writer import RawFrame, desk1_frames, write_bag
    from rgbd_rbf.io import read_bag_frames

    d = np.array(DISTORTIONS["plumb_bob"])
    (real,) = desk1_frames(shared_data, numbers=(1,))
    raw_depth, raw_rgb = _distorted_frame(real.depth_mm, real.rgb, d)
    frames = [RawFrame(real.stamp_ns, raw_depth, raw_rgb)]
    bag = write_bag(tmp_path / "two_cameras", frames, storage="mcap", distortion=tuple(d),
                    color_frame_id="rgb", static_tf=[("camera", "rgb", np.eye(4))])  # fmt: skip
    ((_, frame),) = list(read_bag_frames(bag))
    coloured = np.isfinite(frame.depth) & (frame.color.sum(axis=-1) > 0)
    assert _near_original(frame.color, real.rgb)[coloured].mean() > 0.99
    assert coloured.mean() > 0.6
    # without /tf_static the two cameras are not known to be one: refused
    alone = write_bag(tmp_path / "no_tf", frames, storage="mcap", distortion=tuple(d),
                      color_frame_id="rgb")  # fmt: skip
    with pytest.raises(InputError, match=r"frame 'rgb'.* holds no extrinsics"):
        next(read_bag_frames(alone))


# --- fisheye (ROS equidistant, librealsense Kannala Brandt4) and librealsense's own models ---

# a T265-like fisheye lens (k1..k4 of the size librealsense reports), seen through a narrower
# rectified camera (P) so that the corners of the rectified image see nothing
K_FISHEYE = np.array([[380.0, 0.0, 321.5], [0.0, 381.0, 239.2], [0.0, 0.0, 1.0]])
P_FISHEYE = np.array([[300.0, 0.0, 322.0, 0.0], [0.0, 300.0, 236.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
KB4 = (-0.0036, 0.0379, -0.0357, 0.0059)
# librealsense's 5 coeffs: k1 k2 p1 p2 k3 (Brown-Conrady family), k1..k4 + unused (KB4), ω +
# 4 unused (Ftheta); the unused ones are set non-zero to show they play no part
LIBREALSENSE = {
    "Modified Brown Conrady": (-0.28, 0.09, 0.004, -0.003, -0.012),
    "Inverse Brown Conrady": (-0.28, 0.09, 0.004, -0.003, -0.012),
    "Kannala Brandt4": (*KB4, 0.7),
    "Ftheta": (0.92, 0.3, -0.2, 0.1, 0.05),
}


def _fisheye_map(model: str, d, r: np.ndarray):
    return undistortion(model, tuple(d), tuple(K_FISHEYE.ravel()), tuple(r.ravel()),
                        tuple(P_FISHEYE.ravel()), W, H)  # fmt: skip


@pytest.mark.parametrize("model", ["equidistant", "Kannala Brandt4"])
@pytest.mark.parametrize("rotation", sorted(ROTATIONS))
def test_fisheye_map_equals_opencv(model, rotation):
    """cv2.fisheye.initUndistortRectifyMap + remap(INTER_NEAREST): the same raw pixel but for
    rounding ties; librealsense's Kannala Brandt4 is the same lens (its fifth coefficient,
    unused by librealsense, changes nothing)."""
    cv2 = pytest.importorskip("cv2", reason="opencv-python-headless (test extra) not installed")
    r = ROTATIONS[rotation]
    d = KB4 if model == "equidistant" else LIBREALSENSE[model]
    ours = _fisheye_map(model, d, r)
    mx, my = cv2.fisheye.initUndistortRectifyMap(K_FISHEYE, np.array(KB4), r, P_FISHEYE[:, :3],
                                                 (W, H), cv2.CV_32FC1)  # fmt: skip
    _assert_same_as_opencv(ours, mx, my)
    assert ours.camera.fx == 300.0


def _librealsense_reference(points: np.ndarray, model: str, d: np.ndarray) -> np.ndarray:
    """Raw pixel ``(N, 2)`` of camera-frame points as librealsense's ``rs2_project_point_to_pixel``
    states each model, written out here independently (angles from the 3-D point itself)."""
    x, y = points[:, 0] / points[:, 2], points[:, 1] / points[:, 2]
    if model in ("Modified Brown Conrady", "Inverse Brown Conrady"):
        k1, k2, p1, p2, k3 = d
        r2 = x**2 + y**2
        f = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
        xf, yf = x * f, y * f  # radial first; the tangential terms see the moved point
        xd = xf + 2 * p1 * xf * yf + p2 * (r2 + 2 * xf**2)
        yd = yf + 2 * p2 * xf * yf + p1 * (r2 + 2 * yf**2)
    else:
        theta = np.arctan2(np.hypot(points[:, 0], points[:, 1]), points[:, 2])  # off the axis
        azimuth = np.arctan2(points[:, 1], points[:, 0])
        if model == "Kannala Brandt4":
            rd = theta * (1 + sum(k * theta ** (2 * i + 2) for i, k in enumerate(d[:4])))
        else:  # Ftheta: the FOV model, r_d = atan(2 tan(θ) tan(ω / 2)) / ω
            rd = np.arctan(2 * np.tan(theta) * np.tan(d[0] / 2)) / d[0]
        xd, yd = rd * np.cos(azimuth), rd * np.sin(azimuth)
    return np.stack([K_FISHEYE[0, 0] * xd + K_FISHEYE[0, 2],
                     K_FISHEYE[1, 1] * yd + K_FISHEYE[1, 2]], axis=1)  # fmt: skip


@pytest.mark.parametrize("model", sorted(LIBREALSENSE))
@pytest.mark.parametrize("rotation", sorted(ROTATIONS))
def test_librealsense_models_exact_geometry(model, rotation):
    """3-D points seen at integer pixels of the rectified camera land on the rounded raw pixel
    of librealsense's own projection of each model (no OpenCV equivalent for three of them)."""
    rng = np.random.default_rng(11)
    r = ROTATIONS[rotation]
    ours = _fisheye_map(model, LIBREALSENSE[model], r)
    u, v = rng.integers(0, W, 2000), rng.integers(0, H, 2000)
    z = rng.uniform(0.5, 4.0, u.size)
    pf = P_FISHEYE
    in_rect = np.stack([(u - pf[0, 2]) / pf[0, 0] * z, (v - pf[1, 2]) / pf[1, 1] * z, z], axis=1)
    raw = _librealsense_reference(in_rect @ r, model, np.array(LIBREALSENSE[model]))
    expected_in = (np.rint(raw) >= 0).all(1) & (np.rint(raw) < [W, H]).all(1)
    inside = ours.inside[v * W + u]
    assert (inside == expected_in).all()
    assert 0.5 < inside.mean() < 1
    expected = np.rint(raw[:, 1]) * W + np.rint(raw[:, 0])
    assert (ours.source[v * W + u][inside] == expected[inside]).all()


def test_modified_brown_conrady_differs_from_brown_conrady_by_the_tangential_terms():
    """Without tangential terms the three Brown-Conrady names are one map; with them librealsense's
    modified model moves pixels (the tangential terms see the radially distorted point)."""
    eye = np.eye(3)
    radial = (-0.28, 0.09, 0.0, 0.0, -0.012)
    plain = _fisheye_map("Brown Conrady", radial, eye)
    for name in ("Modified Brown Conrady", "Inverse Brown Conrady"):
        same = _fisheye_map(name, radial, eye)
        assert (same.source == plain.source).all() and (same.inside == plain.inside).all()
    d = LIBREALSENSE["Modified Brown Conrady"]
    modified = _fisheye_map("Modified Brown Conrady", d, eye)
    brown = _fisheye_map("Brown Conrady", d, eye)
    both = modified.inside & brown.inside
    moved = (modified.source != brown.source) & both
    assert moved.mean() > 0.05  # the corners, where the radial factor is far from 1
    rows, cols = np.divmod(modified.source[moved], W)
    brows, bcols = np.divmod(brown.source[moved], W)
    assert np.abs(rows - brows).max() <= 3 and np.abs(cols - bcols).max() <= 3  # a small change


def _deproject_librealsense(raw_uv: np.ndarray, model: str, d: np.ndarray) -> np.ndarray:
    """Normalized undistorted ``(N, 2)`` of raw pixels, as librealsense's
    ``rs2_deproject_pixel_to_point`` finds them: fixed-point iteration for Inverse Brown
    Conrady, Newton on θ for Kannala Brandt4; converged (checked by re-projecting)."""
    xd = (raw_uv[:, 0] - K_FISHEYE[0, 2]) / K_FISHEYE[0, 0]
    yd = (raw_uv[:, 1] - K_FISHEYE[1, 2]) / K_FISHEYE[1, 1]
    if model == "Inverse Brown Conrady":
        k1, k2, p1, p2, k3 = d
        x, y = xd.copy(), yd.copy()
        for _ in range(100):
            r2 = x**2 + y**2
            f = 1 + k1 * r2 + k2 * r2**2 + k3 * r2**3
            xq, yq = x * f, y * f
            dx = 2 * p1 * xq * yq + p2 * (r2 + 2 * xq**2)
            dy = 2 * p2 * xq * yq + p1 * (r2 + 2 * yq**2)
            x, y = (xd - dx) / f, (yd - dy) / f
    else:
        rd = np.hypot(xd, yd)
        theta = rd.copy()
        for _ in range(20):
            t2 = theta**2
            g = theta * (1 + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3])))) - rd
            dg = 1 + t2 * (3 * d[0] + t2 * (5 * d[1] + t2 * (7 * d[2] + 9 * t2 * d[3])))
            theta = theta - g / dg
        scale = np.divide(np.tan(theta), rd, out=np.ones_like(rd), where=rd > 0)
        x, y = xd * scale, yd * scale
    back = _librealsense_reference(np.stack([x, y, np.ones_like(x)], axis=1), model, d)
    assert np.abs(back - raw_uv).max() < 1e-6  # the iterations converged
    return np.stack([x, y], axis=1)


@pytest.mark.real
@pytest.mark.shared
@pytest.mark.parametrize("model", ["Inverse Brown Conrady", "Kannala Brandt4"])
def test_real_frame_through_a_librealsense_lens_read_back(shared_data, tmp_path, model):
    """A real UW desk_1 frame re-recorded through a librealsense-described lens (each raw pixel
    takes the original pixel its ray meets, found by librealsense's own deprojection), in a bag
    whose CameraInfo says so as librealsense's writer does (5 coeffs, R and P zero): read back,
    every pixel is its original or one of its 8 neighbours'."""
    from _bag_writer import RawFrame, desk1_frames, write_bag
    from rgbd_rbf.io import read_bag_frames

    d = np.array(LIBREALSENSE[model])
    (real,) = desk1_frames(shared_data, numbers=(1,))
    rows, cols = np.mgrid[0:H, 0:W]
    xy = _deproject_librealsense(np.stack([cols.ravel(), rows.ravel()], 1).astype(float), model, d)
    # the original frame is a pinhole image with K_FISHEYE's focal lengths (the rectified camera
    # is K when P is zero, as librealsense writes it)
    u = np.rint(K_FISHEYE[0, 0] * xy[:, 0] + K_FISHEYE[0, 2]).astype(int)
    v = np.rint(K_FISHEYE[1, 1] * xy[:, 1] + K_FISHEYE[1, 2]).astype(int)
    seen = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    raw_depth = np.zeros(H * W, real.depth_mm.dtype)
    raw_rgb = np.zeros((H * W, 3), np.uint8)
    raw_depth[seen] = real.depth_mm[v[seen], u[seen]]
    raw_rgb[seen] = real.rgb[v[seen], u[seen]]
    frames = [RawFrame(real.stamp_ns, raw_depth.reshape(H, W), raw_rgb.reshape(H, W, 3))]
    fx, fy, cx, cy = K_FISHEYE[0, 0], K_FISHEYE[1, 1], K_FISHEYE[0, 2], K_FISHEYE[1, 2]
    bag = write_bag(tmp_path / "lens", frames, storage="mcap", distortion=tuple(d),
                    distortion_model=model, camera_k=(fx, fy, cx, cy))  # fmt: skip
    from rgbd_rbf.io import CameraIntrinsics

    pinhole = CameraIntrinsics(fx, fy, cx, cy, W, H)
    ((_, frame),) = list(read_bag_frames(bag))
    assert frame.intrinsics == pinhole
    truth = real.depth_mm.astype(np.float32) / np.float32(1000)
    truth[real.depth_mm == 0] = np.nan
    both = np.isfinite(truth) & np.isfinite(frame.depth)
    assert both.mean() > 0.5
    assert _near_original(frame.depth, truth)[both].all()
    assert np.mean(frame.depth[both] == truth[both]) > 0.8
    coloured = both & (frame.color.sum(axis=-1) > 0)
    assert _near_original(frame.color, real.rgb)[coloured].all()
    # read as a pinhole image it is not
    ((_, plain),) = list(read_bag_frames(bag, intrinsics=pinhole))
    both = np.isfinite(truth) & np.isfinite(plain.depth)
    assert _near_original(plain.depth, truth)[both].mean() < 0.6


def test_librealsense_and_fisheye_refusals():
    """Each bad CameraInfo of the new models: one line naming the file, topics and problem."""
    with pytest.raises(
        InputError,
        match=r"^b: /c/i \(for /c/img\): Ftheta distortion needs "
        r"0 < D\[0\] < π \(the field of view ω, radians\); D\[0\] is 3\.5",
    ):
        rectification(_info("Ftheta", (3.5, 0, 0, 0, 0)), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"Ftheta distortion needs .*D\[0\] is -0\.2"):
        rectification(_info("Ftheta", (-0.2, 0.1, 0, 0, 0)), "/c/i", "/c/img", "b")
    with pytest.raises(
        InputError,
        match=r"^b: /c/i \(for /c/img\): Kannala Brandt4 distortion "
        r"needs 5 coefficients; D has 4",
    ):
        rectification(_info("Kannala Brandt4", KB4), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"equidistant distortion needs 4 coefficients; D has 5"):
        rectification(_info("equidistant", (*KB4, 0.0)), "/c/i", "/c/img", "b")
    with pytest.raises(InputError, match=r"D, R or P hold NaN"):
        rectification(_info("Inverse Brown Conrady", (0.1, np.nan, 0, 0, 0)), "/c/i", "/c/i", "b")
    with pytest.raises(
        InputError,
        match=r"distortion model 'F-Theta' is not one rgbd-rbf "
        r"undistorts \(plumb_bob, .*Ftheta, None\)",
    ):  # librealsense's spelling
        rectification(_info("F-Theta", (0.9, 0, 0, 0, 0)), "/c/i", "/c/img", "b")
    # librealsense's "None" is a pinhole image: its coefficients mean nothing
    cam, none = rectification(_info("None", (0.1, 0.2, 0, 0, 0)), "/c/i", "/c/img", "b")
    assert none is None and (cam.fx, cam.cx) == (570.3, 319.0)


def test_rays_beyond_the_fold_of_the_lens_model_get_no_reading():
    """r_d = r (1 + k1 r²) with k1 = -0.5 turns back at r = 1 / √1.5: seen through a wide
    rectified camera, rays beyond land on raw pixels that nearer rays already see (OpenCV's
    map keeps that ghost); ours gives them no reading and keeps the rest as OpenCV does."""
    cv2 = pytest.importorskip("cv2", reason="opencv-python-headless (test extra) not installed")
    d = (-0.5, 0.0, 0.0, 0.0)
    p = np.array([[250.0, 0.0, 320.0, 0.0], [0.0, 250.0, 240.0, 0.0], [0.0, 0.0, 1.0, 0.0]])
    ours = undistortion("plumb_bob", d, tuple(K.ravel()), tuple(np.eye(3).ravel()),
                        tuple(p.ravel()), W, H)  # fmt: skip
    v, u = np.mgrid[0:H, 0:W]
    r = np.hypot((u - 320.0) / 250.0, (v - 240.0) / 250.0).ravel()
    fold = 1 / np.sqrt(1.5)
    mx, my = cv2.initUndistortRectifyMap(K, np.array(d), np.eye(3), p[:, :3], (W, H),
                                         cv2.CV_32FC1)  # fmt: skip
    ghost = (r > fold * 1.01) & (np.rint(mx.ravel()) >= 0) & (np.rint(mx.ravel()) < W)
    ghost &= (np.rint(my.ravel()) >= 0) & (np.rint(my.ravel()) < H)
    assert ghost.sum() > 10_000  # OpenCV's map reads the raw image again beyond the fold
    assert not ours.inside[r > fold * 1.01].any()
    near = r < fold * 0.99  # nearer the axis: as OpenCV, but for its rounding ties
    col, row = np.rint(mx.ravel()), np.rint(my.ravel())
    in_raw = (col >= 0) & (col < W) & (row >= 0) & (row < H)
    assert (ours.inside[near] == in_raw[near]).mean() > 0.9998
    both = near & ours.inside & in_raw
    assert both.sum() > 0.3 * W * H
    assert (ours.source[both] == (row * W + col)[both]).mean() > 0.9998
    # a model that does not fold (the fisheye of the tests above) loses nothing to the guard
    fisheye = _fisheye_map("equidistant", KB4, np.eye(3))
    xd = cv2.fisheye.initUndistortRectifyMap(K_FISHEYE, np.array(KB4), np.eye(3),
                                             P_FISHEYE[:, :3], (W, H), cv2.CV_32FC1)  # fmt: skip
    in_raw = (np.rint(xd[0]) >= 0) & (np.rint(xd[0]) < W) & (np.rint(xd[1]) >= 0)
    in_raw &= np.rint(xd[1]) < H
    assert (fisheye.inside == in_raw.ravel()).mean() > 0.9999
