"""Undistorting a recording's images with their ``CameraInfo``: plumb_bob, rational_polynomial.

A ROS camera publishes the raw, distorted image with ``K`` (its pinhole part), ``D`` (the lens
distortion) and, for the rectified image the ``image_proc`` node would make, ``R`` (a
rectification rotation, identity for a monocular camera) and ``P`` (the rectified camera
matrix). The readers need a pinhole image: for each pixel ``(u, v)`` of the rectified image
(camera ``P``, or ``K`` when ``P`` is empty) the ray ``R⁻¹ · ((u − cx')/fx', (v − cy')/fy', 1)``
is distorted with the forward model and projected with ``K``, giving the raw pixel it sees:

``r² = x² + y²``, ``radial = (1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)``,
``x_d = x · radial + 2 p1 x y + p2 (r² + 2 x²)``, ``y_d = y · radial + p1 (r² + 2 y²) + 2 p2 x y``

(``plumb_bob``: ``D = k1 k2 p1 p2 k3``, ``k4 = k5 = k6 = 0``; ``rational_polynomial``:
``D = k1 k2 p1 p2 k3 k4 k5 k6``; the model OpenCV and ``image_proc`` use). The image is then
sampled at the **nearest** raw pixel: depth is never interpolated across an edge (a blend of
a near and a far reading is a point in mid-air); colour is sampled the same way so that it
stays registered to depth pixel for pixel. Rectified pixels whose ray falls outside the raw
image get no reading (NaN depth, black colour).

The map is computed once per distinct ``CameraInfo`` (a small bounded cache) and applying it
is one gather per frame, so a stream costs the same per frame however long it runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from ..errors import InputError
from ._rosmsg import camera_field, camera_from_info
from .intrinsics import CameraIntrinsics

__all__ = [
    "DISTORTION_MODELS",
    "Undistortion",
    "distort_normalized",
    "rectification",
    "undistortion",
]

#: distortion model name -> the numbers of coefficients of ``D`` it accepts
DISTORTION_MODELS: dict[str, tuple[int, ...]] = {
    "plumb_bob": (4, 5),
    "rational_polynomial": (8,),
}
_CACHE_SIZE = 8  # distinct cameras kept (a rig has a few; more only refills it)


def distort_normalized(
    x: np.ndarray, y: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Apply the forward distortion model to normalized image coordinates.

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
        An unknown model, or a ``D`` of the wrong length for its model.

    Examples
    --------
    >>> eye = tuple(np.eye(3).ravel())
    >>> undistortion("fisheye", (0.1,) * 4, eye, eye, (0.0,) * 12, 2, 2)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: distortion model 'fisheye' is not one rgbd-rbf undistorts (...)
    """
    if model not in DISTORTION_MODELS:
        raise InputError(
            f"distortion model {model!r} is not one rgbd-rbf undistorts "
            f"({', '.join(DISTORTION_MODELS)})"
        )
    if len(d) not in DISTORTION_MODELS[model]:
        raise InputError(
            f"{model} distortion needs {' or '.join(map(str, DISTORTION_MODELS[model]))} "
            f"coefficients; D has {len(d)}"
        )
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
        xd, yd = distort_normalized(x, y, np.array(d))
        us = k_m[0, 0] * xd + k_m[0, 1] * yd + k_m[0, 2]
        vs = k_m[1, 1] * yd + k_m[1, 2]
    col, row = np.rint(us), np.rint(vs)  # nearest raw pixel (half to even, as OpenCV)
    inside = (rays[..., 2] > 0) & (col >= 0) & (col < width) & (row >= 0) & (row < height)
    source = np.where(inside, row * width + col, 0).astype(np.int64).ravel()
    return Undistortion(camera, source, inside.ravel())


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

    A rectified topic (``rect`` in its name) or a zero ``D`` needs no map (see
    `rgbd_rbf.io._rosmsg.camera_from_info`); a non-zero ``D`` of a known model gets one.

    ``image_shape`` is the (H, W[, C]) of the first image read on ``image_topic``: the map is
    built only for a CameraInfo of that size, so that a damaged CameraInfo's width × height
    never sizes an allocation by itself.

    Raises
    ------
    InputError
        An unknown distortion model (named, with the file and topics), a ``D`` of the wrong
        length, a CameraInfo without an image size or a usable ``K``, or one whose size is not
        ``image_shape``'s.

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
    k, r, p = camera_field(msg, "K"), camera_field(msg, "R"), camera_field(msg, "P")
    width, height = int(msg.width), int(msg.height)
    model = str(msg.distortion_model)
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
