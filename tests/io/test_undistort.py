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
}


def _rotation(rx: float, ry: float, rz: float) -> np.ndarray:
    from rgbd_rbf.rotations import quaternion_to_matrix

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
    assert ours.camera.fx == 540.0 and ours.camera.cy == 236.0  # the rectified camera is P's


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
                       r"model 'equidistant' is not one rgbd-rbf undistorts \(plumb_bob, "
                       r"rational_polynomial\); record the rectified topic"):  # fmt: skip
        rectification(_info("equidistant", (0.1, 0, 0, 0)), "/c/info", "/c/image_raw", "x.bag")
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
