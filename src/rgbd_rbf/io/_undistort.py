"""Undistorting a recording's images with their ``CameraInfo``: ROS's and librealsense's models.

A ROS camera publishes the raw, distorted image with ``K`` (its pinhole part), ``D`` (the lens
distortion) and, for the rectified image the ``image_proc`` node would make, ``R`` (a
rectification rotation, identity for a monocular camera) and ``P`` (the rectified camera
matrix). The readers need a pinhole image: for each pixel ``(u, v)`` of the rectified image
(camera ``P``, or ``K`` when ``P`` is empty) the ray ``R⁻¹ · ((u − cx')/fx', (v − cy')/fy', 1)``
gives normalized coordinates ``(x, y)``; the lens model's **forward** map sends them to the
distorted ``(x_d, y_d)``, and ``K`` to the raw pixel that sees the ray. The models, by the
``distortion_model`` string that names them (`DISTORTION_MODELS` is the one table of what is
accepted), with ``r² = x² + y²``:

- ``plumb_bob`` (``D = k1 k2 p1 p2 [k3]``), ``rational_polynomial`` (``k1 k2 p1 p2 k3 k4 k5
  k6``) and librealsense's ``Brown Conrady`` (``k1 k2 p1 p2 k3``, its ``coeffs`` order), the
  model OpenCV and ``image_proc`` use:
  ``radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)``,
  ``x_d = x · radial + 2 p1 x y + p2 (r² + 2 x²)``,
  ``y_d = y · radial + p1 (r² + 2 y²) + 2 p2 x y``.
- librealsense's ``Modified Brown Conrady`` and ``Inverse Brown Conrady`` (``k1 k2 p1 p2
  k3``): the tangential terms act on the radially distorted point ``(x_r, y_r) = radial ·
  (x, y)`` (``k4 = k5 = k6 = 0``), with the undistorted ``r²``:
  ``x_d = x_r + 2 p1 x_r y_r + p2 (r² + 2 x_r²)``, ``y_d = y_r + 2 p2 x_r y_r + p1 (r² + 2 y_r²)``.
  This is what librealsense's ``rs2_project_point_to_pixel`` does for **both** names (and
  what its ``align`` block uses to find a point on a colour image); since librealsense 2.43
  (pull requests 8523 and 8791) its ``rs2_deproject_pixel_to_point`` iterates the inverse of
  this same map for ``Inverse Brown Conrady``. Its older documentation calls the inverse
  model's coefficients a distorted → undistorted map; the code, which makes and reads the
  recordings, does not, so neither do we: the map from a rectified pixel to its raw pixel is
  this closed form, without iteration.
- ROS's ``equidistant`` (``D = k1 k2 k3 k4``) and librealsense's ``Kannala Brandt4`` (its five
  ``coeffs``, the fifth unused), the fisheye model of OpenCV's ``cv2.fisheye``:
  ``θ = atan r``, ``θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)``,
  ``(x_d, y_d) = θ_d / r · (x, y)``.
- librealsense's ``Ftheta`` (``D[0] = ω``, the field-of-view parameter, ``0 < ω < π``; the
  other four unused), the FOV model of Devernay and Faugeras as librealsense projects it:
  ``r_d = atan(2 r tan(ω / 2)) / ω``, ``(x_d, y_d) = r_d / r · (x, y)``.
- librealsense's ``None``: a pinhole image; librealsense ignores its coefficients, and so do we.

The image is then sampled at the **nearest** raw pixel: depth is never interpolated across an
edge (a blend of a near and a far reading is a point in mid-air); colour is sampled the same
way so that it stays registered to depth pixel for pixel. Rectified pixels whose ray falls
outside the raw image get no reading (NaN depth, black colour), and so do those beyond the
angle where the lens model folds back on itself (a polynomial fitted on the raw field turning
back outside it would put a ghost copy of the image around its edge: a depth reading on a
wrong ray).

The map is computed once per distinct ``CameraInfo`` (a small bounded cache) and applying it
is one gather per frame, so a stream costs the same per frame however long it runs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InputError
from ._rosmsg import camera_field, camera_from_info, intrinsics_from_camera_info
from .intrinsics import CameraIntrinsics

__all__ = [
    "DISTORTION_MODELS",
    "LensModel",
    "Undistortion",
    "distort_fisheye",
    "distort_ftheta",
    "distort_modified_brown_conrady",
    "distort_normalized",
    "rectification",
    "undistortion",
]

_CACHE_SIZE = 8  # distinct cameras kept (a rig has a few; more only refills it)

Forward = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


def distort_normalized(
    x: np.ndarray, y: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Apply OpenCV's (``plumb_bob``, ``rational_polynomial``) forward model.

    Parameters
    ----------
    x, y : ndarray
        Undistorted normalized coordinates (``X / Z``, ``Y / Z``), any shape.
    d : (4,), (5,) or (8,) ndarray
        ``k1 k2 p1 p2 [k3 [k4 k5 k6]]``.

    Returns
    -------
    (ndarray, ndarray)
        The distorted normalized coordinates, shaped like ``x``.

    Examples
    --------
    >>> xd, yd = distort_normalized(np.array([0.5]), np.array([0.0]), np.array([0.1, 0, 0, 0]))
    >>> float(xd[0])  # 0.5 · (1 + 0.1 · 0.25)
    0.5125
    """
    k = np.zeros(8)
    k[: d.size] = d
    k1, k2, p1, p2, k3, k4, k5, k6 = k
    r2 = x * x + y * y
    radial = (1 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return xd, yd


def distort_modified_brown_conrady(
    x: np.ndarray, y: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Apply librealsense's (modified / inverse) Brown-Conrady forward model.

    The tangential terms act on the radially distorted point; ``r²`` stays the undistorted
    one (as ``rs2_project_point_to_pixel``).

    Parameters
    ----------
    x, y : ndarray
        Undistorted normalized coordinates, any shape.
    d : (5,) ndarray
        librealsense's ``coeffs``: ``k1 k2 p1 p2 k3``.

    Returns
    -------
    (ndarray, ndarray)
        The distorted normalized coordinates, shaped like ``x``.

    Examples
    --------
    >>> x, y = np.array([0.5]), np.array([0.0])
    >>> xd, _ = distort_modified_brown_conrady(x, y, np.array([0.1, 0, 0, 0.01, 0]))
    >>> round(float(xd[0]), 6)  # x_r = 0.5125; + 0.01 · (0.25 + 2 · 0.5125²)
    0.520253
    """
    k1, k2, p1, p2, k3 = d[:5]
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xr, yr = x * radial, y * radial
    xd = xr + 2 * p1 * xr * yr + p2 * (r2 + 2 * xr * xr)
    yd = yr + 2 * p2 * xr * yr + p1 * (r2 + 2 * yr * yr)
    return xd, yd


def _scaled(
    x: np.ndarray, y: np.ndarray, r: np.ndarray, rd: np.ndarray, centre: float
) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y) · rd / r``, with ``centre`` (the limit of ``rd / r``) where ``r = 0``."""
    scale = np.divide(rd, r, out=np.full_like(r, centre), where=r > 0)
    return x * scale, y * scale


def distort_fisheye(x: np.ndarray, y: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply the equidistant fisheye (Kannala-Brandt, ``cv2.fisheye``) forward model.

    Parameters
    ----------
    x, y : ndarray
        Undistorted normalized coordinates, any shape.
    d : (4,) or (5,) ndarray
        ``k1 k2 k3 k4`` (a fifth value, librealsense's unused ``coeffs[4]``, is ignored).

    Returns
    -------
    (ndarray, ndarray)
        The distorted normalized coordinates, shaped like ``x``.

    Examples
    --------
    >>> xd, _ = distort_fisheye(np.array([1.0]), np.array([0.0]), np.zeros(4))
    >>> round(float(xd[0]), 6)  # θ_d = atan 1 = π / 4
    0.785398
    """
    k1, k2, k3, k4 = d[:4]
    r = np.hypot(x, y)
    theta = np.arctan(r)
    t2 = theta * theta
    theta_d = theta * (1 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))
    return _scaled(x, y, r, theta_d, 1.0)


def distort_ftheta(x: np.ndarray, y: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Apply librealsense's F-theta (FOV) forward model, ``r_d = atan(2 r tan(ω/2)) / ω``.

    Parameters
    ----------
    x, y : ndarray
        Undistorted normalized coordinates, any shape.
    d : (5,) ndarray
        librealsense's ``coeffs``: ``ω`` (radians, ``0 < ω < π``), then four unused values.

    Returns
    -------
    (ndarray, ndarray)
        The distorted normalized coordinates, shaped like ``x``.

    Raises
    ------
    InputError
        ``ω`` is not in ``(0, π)``.

    Examples
    --------
    >>> xd, _ = distort_ftheta(np.array([1.0]), np.array([0.0]), np.array([np.pi / 2, 0, 0, 0, 0]))
    >>> round(float(xd[0]), 6)  # atan(2 · tan(π/4)) / (π/2)
    0.704833
    """
    omega = float(d[0])
    if not 0 < omega < np.pi:
        raise InputError(
            f"Ftheta distortion needs 0 < D[0] < π (the field of view ω, radians); D[0] is {omega}"
        )
    two_tan = 2 * np.tan(omega / 2)
    r = np.hypot(x, y)
    return _scaled(x, y, r, np.arctan(r * two_tan) / omega, two_tan / omega)


@dataclass(frozen=True)
class LensModel:
    """What a ``distortion_model`` name means: the ``D`` it takes and its forward map.

    Attributes
    ----------
    sizes : tuple of int
        The numbers of coefficients ``D`` may have.
    forward : callable or None
        ``(x, y, d) -> (x_d, y_d)`` on normalized coordinates; None: a pinhole image, ``D``
        ignored.
    named_by : str
        Who spells the name so (``"ROS"`` or ``"librealsense"``).

    Examples
    --------
    >>> DISTORTION_MODELS["Kannala Brandt4"].sizes
    (5,)
    """

    sizes: tuple[int, ...]
    forward: Forward | None
    named_by: str


#: ``distortion_model`` -> its `LensModel`: the one table of the models rgbd-rbf undistorts
#: (librealsense writes its names with ``rs2_distortion_to_string`` and always five ``coeffs``)
DISTORTION_MODELS: dict[str, LensModel] = {
    "plumb_bob": LensModel((4, 5), distort_normalized, "ROS"),
    "rational_polynomial": LensModel((8,), distort_normalized, "ROS"),
    "equidistant": LensModel((4,), distort_fisheye, "ROS"),
    "Brown Conrady": LensModel((5,), distort_normalized, "librealsense"),
    "Modified Brown Conrady": LensModel((5,), distort_modified_brown_conrady, "librealsense"),
    "Inverse Brown Conrady": LensModel((5,), distort_modified_brown_conrady, "librealsense"),
    "Kannala Brandt4": LensModel((5,), distort_fisheye, "librealsense"),
    "Ftheta": LensModel((5,), distort_ftheta, "librealsense"),
    "None": LensModel((5,), None, "librealsense"),
}


@dataclass(frozen=True, eq=False)
class Undistortion:
    """Nearest-neighbour map from the rectified image's pixels to the raw image's.

    Attributes
    ----------
    camera : CameraIntrinsics
        The rectified (pinhole) image's intrinsics.
    source : (H·W,) int64
        Flat index into the raw image of each rectified pixel (0 where ``inside`` is False).
    inside : (H·W,) bool
        The rectified pixel's ray lands inside the raw image.

    Examples
    --------
    >>> cam = CameraIntrinsics(100.0, 100.0, 1.5, 1.0, 4, 3)
    >>> k = np.array([100.0, 0, 1.5, 0, 100.0, 1.0, 0, 0, 1])
    >>> u = undistortion("plumb_bob", (0.0,) * 5, tuple(k), tuple(np.eye(3).ravel()),
    ...                  tuple(np.zeros(12)), 4, 3)
    >>> u.apply(np.arange(12.0).reshape(3, 4), np.nan).tolist()[0]  # D = 0: the identity
    [0.0, 1.0, 2.0, 3.0]
    """

    camera: CameraIntrinsics
    source: np.ndarray
    inside: np.ndarray

    def apply(self, image: np.ndarray, fill: Any, what: str = "image") -> np.ndarray:
        """Return the rectified image ``(H, W[, C])`` (``fill`` where the raw one has nothing).

        Raises
        ------
        InputError
            The image is not the size its ``CameraInfo`` gives.
        """
        h, w = image.shape[:2]
        if (h, w) != (self.camera.height, self.camera.width):
            raise InputError(
                f"{what} is {(h, w)} (H, W) but its CameraInfo describes a "
                f"{(self.camera.height, self.camera.width)} image: cannot undistort it"
            )
        flat = image.reshape(h * w, *image.shape[2:])
        out = flat[self.source]
        out[~self.inside] = fill
        rectified: np.ndarray = out.reshape(image.shape)
        return rectified


def _rectified_camera(k: np.ndarray, p: np.ndarray, width: int, height: int) -> CameraIntrinsics:
    """``P``'s pinhole part when the CameraInfo gives one, else ``K``'s (as image_proc)."""
    if p.size == 12 and p[0] > 0 and p[5] > 0:
        return CameraIntrinsics(float(p[0]), float(p[5]), float(p[2]), float(p[6]), width, height)
    return CameraIntrinsics(float(k[0]), float(k[4]), float(k[2]), float(k[5]), width, height)


def _pinhole(x: np.ndarray, y: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return x, y


def _lens(model: str, size: int) -> LensModel:
    """Return the model's table entry, checked against the length of ``D``."""
    lens = DISTORTION_MODELS.get(model)
    if lens is None:
        raise InputError(
            f"distortion model {model!r} is not one rgbd-rbf undistorts "
            f"({', '.join(DISTORTION_MODELS)})"
        )
    if size not in lens.sizes:
        raise InputError(
            f"{model} distortion needs {' or '.join(map(str, lens.sizes))} "
            f"coefficients; D has {size}"
        )
    return lens


@lru_cache(maxsize=_CACHE_SIZE)
def undistortion(
    model: str,
    d: tuple[float, ...],
    k: tuple[float, ...],
    r: tuple[float, ...],
    p: tuple[float, ...],
    width: int,
    height: int,
) -> Undistortion:
    """Return the map of one camera (cached: a stream computes it once).

    Parameters are the ``CameraInfo``'s fields as tuples (hashable): ``distortion_model``,
    ``D``, ``K`` (9), ``R`` (9), ``P`` (12, zeros for none), ``width``, ``height``.

    Raises
    ------
    InputError
        An unknown model, a ``D`` of the wrong length for its model, or coefficients outside
        the model's domain (``Ftheta``'s ``ω``).

    Examples
    --------
    >>> eye = tuple(np.eye(3).ravel())
    >>> undistortion("fisheye", (0.1,) * 4, eye, eye, (0.0,) * 12, 2, 2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: distortion model 'fisheye' is not one rgbd-rbf undistorts (...)
    >>> undistortion("equidistant", (0.1,) * 4, eye, eye, (0.0,) * 12, 2, 2).source.shape
    (4,)
    """
    lens = _lens(model, len(d))
    k_m, r_m, p_v = np.array(k).reshape(3, 3), np.array(r).reshape(3, 3), np.array(p)
    if not np.any(r_m):
        r_m = np.eye(3)  # an unset R (all zeros) means no rectification rotation
    camera = _rectified_camera(np.array(k), p_v, width, height)
    v, u = np.mgrid[0:height, 0:width].astype(np.float64)
    rays = np.stack(
        [(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1
    )
    rays = rays @ r_m  # R⁻¹ = Rᵀ applied to row vectors
    # a ray parallel to the image plane (z = 0) gives inf / NaN: such a pixel is not inside
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        x, y = rays[..., 0] / rays[..., 2], rays[..., 1] / rays[..., 2]
        xd, yd = (lens.forward or _pinhole)(x, y, np.array(d))
        us = k_m[0, 0] * xd + k_m[0, 1] * yd + k_m[0, 2]
        vs = k_m[1, 1] * yd + k_m[1, 2]
    col, row = np.rint(us), np.rint(vs)  # nearest raw pixel (half to even, as OpenCV)
    inside = (rays[..., 2] > 0) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
    inside &= _before_fold(us, vs, rays)
    source = np.where(inside, row * width + col, 0).astype(np.int64).ravel()
    return Undistortion(camera, source, inside.ravel())


def _before_fold(us: np.ndarray, vs: np.ndarray, rays: np.ndarray) -> np.ndarray:
    """``(H, W)`` bool: the ray is nearer the lens axis than where the lens model folds back.

    A polynomial fitted on the raw image's field can turn back beyond it: rays farther out
    land inside the raw image again, on raw pixels that rays nearer the axis already see (a
    ghost copy of the image around its edge, which OpenCV's maps keep). Where the map from
    rectified to raw pixels ``(us, vs)`` stops preserving orientation (the determinant of its
    Jacobian, by finite differences, is ≤ 0) the model has folded, and rays at that angle
    from the axis or farther (``rays`` ``(H, W, 3)``) get no reading.
    """
    if min(us.shape) < 2:  # no differences to take on a one-pixel-wide image
        return np.ones(us.shape, bool)
    with np.errstate(invalid="ignore", over="ignore"):
        dus_dv, dus_du = np.gradient(us)
        dvs_dv, dvs_du = np.gradient(vs)
        folded = dus_du * dvs_dv - dus_dv * dvs_du <= 0  # NaN (rays along the image plane): no
    angle = np.arctan2(np.hypot(rays[..., 0], rays[..., 1]), rays[..., 2])
    if not folded.any():
        return np.ones(us.shape, bool)
    before: np.ndarray = angle < angle[folded].min()
    return before


def _distorted(d: np.ndarray) -> bool:
    return bool(d.size and np.any(d != 0))


def rectification(
    msg: Any,
    info_topic: str,
    image_topic: str,
    path: Any,
    image_shape: tuple[int, ...] | None = None,
) -> tuple[CameraIntrinsics, Undistortion | None]:
    """Return the pinhole camera an image is read as, and the map undistorting it (or None).

    A rectified topic (``rect`` in its name), a zero ``D`` or librealsense's ``None`` model
    needs no map (see `rgbd_rbf.io._rosmsg.camera_from_info`); a non-zero ``D`` of a model in
    `DISTORTION_MODELS` gets one.

    ``image_shape`` is the (H, W[, C]) of the first image read on ``image_topic``: the map is
    built only for a CameraInfo of that size, so that a damaged CameraInfo's width × height
    never sizes an allocation by itself.

    Raises
    ------
    InputError
        An unknown distortion model (named, with the file and topics), a ``D`` of the wrong
        length or outside its model's domain, a CameraInfo without an image size or a usable
        ``K``, or one whose size is not ``image_shape``'s.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> info = SimpleNamespace(k=[570.3, 0, 319, 0, 570.3, 239, 0, 0, 1], d=[0.1, 0, 0, 0, 0],
    ...                        r=list(np.eye(3).ravel()), p=[0.0] * 12,
    ...                        distortion_model="plumb_bob", width=640, height=480)
    >>> cam, undistort = rectification(info, "/cam/camera_info", "/cam/image_raw", "x.bag")
    >>> cam.fx, undistort.source.shape
    (570.3, (307200,))
    """
    d = camera_field(msg, "D")
    if "rect" in image_topic.lower() or not _distorted(d):
        return camera_from_info(msg, info_topic, image_topic, path), None
    model = str(msg.distortion_model)
    lens = DISTORTION_MODELS.get(model)
    if lens is not None and lens.forward is None:  # librealsense's "None": D means nothing
        return intrinsics_from_camera_info(msg), None
    k, r, p = camera_field(msg, "K"), camera_field(msg, "R"), camera_field(msg, "P")
    width, height = int(msg.width), int(msg.height)
    where = f"{path}: {info_topic} (for {image_topic})"
    if width < 1 or height < 1:
        raise InputError(f"{where} gives no image size ({width} × {height}): cannot undistort")
    if image_shape is not None and tuple(image_shape[:2]) != (height, width):
        raise InputError(
            f"{where} describes a {width} × {height} image but the image is "
            f"{image_shape[1]} × {image_shape[0]}: cannot undistort it"
        )
    usable = k.size == 9 and np.isfinite(k).all() and k[0] > 0 and k[4] > 0
    if not usable or r.size not in (0, 9) or p.size not in (0, 12):
        raise InputError(f"{where}: K, R or P are not 3×3, 3×3, 3×4 numbers with fx, fy > 0")
    if not (np.isfinite(d).all() and np.isfinite(r).all() and np.isfinite(p).all()):
        raise InputError(f"{where}: D, R or P hold NaN or infinite values")
    try:
        undistort = undistortion(
            model, tuple(map(float, d)), tuple(map(float, k)),
            tuple(map(float, r if r.size else np.eye(3).ravel())),
            tuple(map(float, p if p.size else np.zeros(12))), width, height,
        )  # fmt: skip
    except InputError as err:  # ours, given the file and topics it is about
        raise InputError(
            f"{where}: {err}; record the rectified topic (image_rect) or pass intrinsics= "
            "for an image known to be undistorted"
        ) from err
    return undistort.camera, undistort
