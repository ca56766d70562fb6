"""The camera model: depth images back-projected to organized camera-frame points.

Pinhole model with 0-based pixel centres, x right, y down, z forward, metres. Organized clouds
are ``(H, W, 3)`` float32 with NaN where there is no point. The compiled back-projection has a
plain numpy twin (`backproject_reference`) it is tested against.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.errors import InputError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy.typing import ArrayLike, NDArray

__all__ = ["backproject", "backproject_reference"]


class _Intrinsics(Protocol):
    """What ``backproject`` needs of a ``rgbd_rbf.io.CameraIntrinsics`` (read-only)."""

    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...
    @property
    def cx(self) -> float: ...
    @property
    def cy(self) -> float: ...


def backproject(
    depth: ArrayLike, intrinsics: _Intrinsics, *, out: np.ndarray | None = None
) -> NDArray[np.float32]:
    """Back-project a depth image to organized camera-frame points.

    Pinhole model with 0-based pixel centres: ``x = (col − cx)·z/fx``, ``y = (row − cy)·z/fy``
    (x right, y down, z forward).

    Parameters
    ----------
    depth : (H, W) float, metres
        NaN (or ``≤ 0``) = no reading.
    intrinsics : CameraIntrinsics
        Anything with ``fx, fy, cx, cy`` in pixels; if it has ``width``/``height`` that are not
        None they must match the depth image.
    out : (H, W, 3) float32 C-contiguous, optional
        Written in place and returned (a stream reuses one buffer across frames).

    Returns
    -------
    points_cam : (H, W, 3) float32, metres
        NaN in all three coordinates where there is no reading.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> k = SimpleNamespace(fx=500.0, fy=500.0, cx=0.0, cy=0.0)
    >>> backproject(np.array([[1.0, np.nan]]), k)[0]
    array([[ 0.,  0.,  1.],
           [nan, nan, nan]], dtype=float32)
    """
    z = _check_depth(depth, intrinsics)
    points_cam = _check_out(out, (*z.shape, 3))
    rows, cols = _pixel_rays(z.shape, intrinsics)
    _backproject_kernel(z, rows, cols, points_cam)
    return points_cam


def _pixel_rays(
    shape: tuple[int, ...], intrinsics: _Intrinsics
) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``(row − cy)/fy`` and ``(col − cx)/fx`` in float32: the ray slopes of every pixel."""
    rows = (np.arange(shape[0], dtype=np.float32) - np.float32(intrinsics.cy)) / np.float32(
        intrinsics.fy
    )
    cols = (np.arange(shape[1], dtype=np.float32) - np.float32(intrinsics.cx)) / np.float32(
        intrinsics.fx
    )
    return rows, cols


def _check_out(out: np.ndarray | None, shape: tuple[int, ...]) -> NDArray[np.float32]:
    if out is None:
        return np.empty(shape, dtype=np.float32)
    if out.shape != shape or out.dtype != np.float32 or not out.flags.c_contiguous:
        raise InputError(
            f"out must be a C-contiguous float32 array of shape {shape}; "
            f"got {out.dtype} {out.shape}"
        )
    return out


@kernel("const f4[:, ::1], const f4[::1], const f4[::1], f4[:, :, ::1]")
def _backproject_kernel(  # pragma: no cover - compiled
    z: NDArray[np.number],
    rows: NDArray[np.float32],
    cols: NDArray[np.float32],
    out: NDArray[np.float32],
) -> None:
    """One pass: float32 pinhole products; NaN, 0 and negative depth → NaN in x, y, z.

    Branch-free over flat unsigned indices: the products are computed at every pixel and
    selected, the same float32 values where the depth is positive. A branch per pixel
    mispredicted at every edge of the depth's holes, and the signed 3-D indexing added a
    negative-index correction per store; together they made the pass several times slower.
    """
    nan = np.float32(np.nan)
    h, w = z.shape
    zf, of = z.ravel(), out.ravel()
    one, two, three = np.uint64(1), np.uint64(2), np.uint64(3)
    for r in range(h):
        y = rows[r]
        base = np.uint64(r * w)
        for c in range(w):
            i = base + np.uint64(c)
            d = np.float32(zf[i])
            ok = d > 0  # False for NaN
            j = three * i
            of[j] = d * cols[c] if ok else nan
            of[j + one] = d * y if ok else nan
            of[j + two] = d if ok else nan


def backproject_reference(depth: ArrayLike, intrinsics: _Intrinsics) -> NDArray[np.float32]:
    """Plain numpy `backproject` (the reference the compiled kernel is tested against).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> k = SimpleNamespace(fx=500.0, fy=500.0, cx=0.0, cy=0.0)
    >>> backproject_reference(np.array([[1.0, 0.0]]), k)[0, 1]
    array([nan, nan, nan], dtype=float32)
    """
    z = np.asarray(depth, dtype=np.float32).copy()
    _check_depth(z, intrinsics)
    z[~(z > 0)] = np.nan
    rows, cols = _pixel_rays(z.shape, intrinsics)
    points_cam = np.empty((*z.shape, 3), dtype=np.float32)
    np.multiply(z, cols[None, :], out=points_cam[..., 0])
    np.multiply(z, rows[:, None], out=points_cam[..., 1])
    points_cam[..., 2] = z
    return points_cam


def _check_depth(depth: ArrayLike, intrinsics: _Intrinsics) -> NDArray[np.number]:
    z = np.asarray(depth)
    if z.ndim != 2 or not np.issubdtype(z.dtype, np.number):
        raise InputError(
            f"depth must be a (H, W) array of metres; got shape {z.shape} dtype {z.dtype}"
        )
    for name in ("fx", "fy"):
        f = float(getattr(intrinsics, name))
        if not np.isfinite(f) or f <= 0:
            raise InputError(f"intrinsics.{name} must be a positive focal length; got {f}")
    width, height = getattr(intrinsics, "width", None), getattr(intrinsics, "height", None)
    if (width is not None and width != z.shape[1]) or (height is not None and height != z.shape[0]):
        raise InputError(
            f"depth is {z.shape[1]}×{z.shape[0]} but the intrinsics are for {width}×{height}; "
            "pass intrinsics of the depth camera's resolution"
        )
    # NaN, 0 and negative readings are "no reading": the kernel makes them NaN
    return np.ascontiguousarray(z)
