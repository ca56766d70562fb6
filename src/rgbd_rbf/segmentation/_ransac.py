"""RANSAC on a subsample: the plane fit whose cost does not grow with the cloud.

Private to `rgbd_rbf.segmentation`: `rgbd_rbf.segmentation.planes` wraps these in the public
`fit_plane_ransac` / `refine_plane`, and plane removal (`remove_support_plane`,
`FrameBuffers`) calls them with its own buffers. `RansacSettings` holds the options and is the
one place of their defaults (`DEFAULTS`).

The plane is written ``normal · p + offset = 0`` with a unit normal oriented so that the
camera origin lies on its positive side (``offset ≥ 0``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from rgbd_rbf._runtime.kernels import kernel
from rgbd_rbf.errors import InputError, NoPlaneFoundError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from numpy.typing import NDArray

    from rgbd_rbf.segmentation.planes import PlaneFit

__all__ = ["DEFAULTS", "RansacSettings", "fit_params", "refine_params"]


@dataclass(frozen=True)
class RansacSettings:
    """Checked options of the RANSAC plane fit (see `fit_plane_ransac` for their meaning).

    Attributes
    ----------
    distance : float
        Inlier band half-width, metres (> 0).
    n_iter : int
        Candidate planes tried (≥ 1).
    max_samples : int
        Size of the scoring subsample (≥ 3).
    min_inlier_fraction : float
        Fewer inliers than this fraction of the finite points: no dominant plane ([0, 1]).
    keep_fraction : float
        How much of its previous support a stream's plane may lose and still be kept.

    Examples
    --------
    >>> RansacSettings(distance=0.02).n_iter
    100
    >>> RansacSettings(n_iter=0)
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: n_iter must be a positive integer; got 0
    """

    distance: float = 0.01
    n_iter: int = 100
    max_samples: int = 4000
    min_inlier_fraction: float = 0.1
    keep_fraction: float = 0.8

    def __post_init__(self) -> None:
        distance, n_iter, max_samples = self.distance, self.n_iter, self.max_samples
        if not np.isfinite(distance) or distance <= 0:
            raise InputError(f"distance must be a positive distance in metres; got {distance}")
        if int(n_iter) != n_iter or n_iter < 1:
            raise InputError(f"n_iter must be a positive integer; got {n_iter!r}")
        if int(max_samples) != max_samples or max_samples < 3:
            raise InputError(f"max_samples must be an integer ≥ 3; got {max_samples!r}")
        if not 0.0 <= self.min_inlier_fraction <= 1.0:
            raise InputError(
                f"min_inlier_fraction must be in [0, 1]; got {self.min_inlier_fraction}"
            )


DEFAULTS = RansacSettings()
"""The defaults of every plane fit of the package (public functions and frame buffers)."""


def fit_params(
    pts: NDArray[np.float32], settings: RansacSettings, rng: np.random.Generator
) -> tuple[NDArray[np.float64], float]:
    """RANSAC on a subsample, least-squares refit: ``(normal (3,), offset)``, oriented.

    The part of `fit_plane_ransac` whose cost does not grow with the cloud (no full pass);
    ``pts`` are checked float32 ``(..., 3)`` points.

    Examples
    --------
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> n, d = fit_params(table.astype(np.float32), DEFAULTS, np.random.default_rng(0))
    >>> np.round(n, 6) + 0.0, round(d, 6)
    (array([ 0.,  0., -1.]), 1.0)
    """
    distance = settings.distance
    sample = _subsample(pts, settings.max_samples, rng)
    normal, offset = _best_candidate(sample, distance, settings.n_iter, rng)
    if normal is None:
        raise NoPlaneFoundError(f"no plane found: the {len(sample)} sampled points are degenerate")
    near = np.abs(sample @ normal + offset) <= distance
    share = near.mean()
    if share < settings.min_inlier_fraction:
        raise NoPlaneFoundError(
            f"no dominant plane: the best plane holds {share:.1%} of the sampled points, "
            f"below min_inlier_fraction={settings.min_inlier_fraction}"
        )
    # the inliers gathered once, centred in place: the plane and centroid of the reference
    # (`_ransac_reference.fit_params_reference`) without its second gather and copy
    normal, offset, centroid = _lstsq_plane_of_copy(sample[near])
    return _oriented(*_refit_on_frame(pts, normal, offset, distance, centroid))


def refine_params(
    pts: NDArray[np.float32],
    previous_plane: PlaneFit,
    settings: RansacSettings,
    rng: np.random.Generator,
) -> tuple[NDArray[np.float64], float, bool]:
    """`refine_plane` without the full pass: ``(normal, offset, reused)``.

    Examples
    --------
    >>> from rgbd_rbf.segmentation import fit_plane_ransac
    >>> table = np.c_[np.random.default_rng(0).uniform(-1, 1, (500, 2)), np.ones(500)]
    >>> first = fit_plane_ransac(table)
    >>> refine_params(table.astype(np.float32), first, DEFAULTS, np.random.default_rng(0))[2]
    True
    """
    sample = _subsample(pts, settings.max_samples, rng)
    held = float(
        np.mean(np.abs(sample @ previous_plane.normal + previous_plane.offset) <= settings.distance)
    )
    kept = max(
        settings.min_inlier_fraction, settings.keep_fraction * previous_plane.inlier_fraction
    )
    if held >= kept:
        return previous_plane.normal, previous_plane.offset, True
    normal, offset = fit_params(pts, settings, rng)
    return normal, offset, False


def _refit_on_frame(
    pts: NDArray[np.float32],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    centre: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float]:
    """Least-squares plane of every inlier of the frame (one compiled pass of moments).

    The subsample's refit moves with the seed (on the mOSD frames the mean best IoU of the
    segmentation varied by ±1e-4 with it); the refit on all inliers does not. A large
    organized cloud is read on every 4th row and column (a fixed lattice of 1/16 of the
    pixels, not a random draw: still seed-independent; ~19,000 points of a VGA frame).
    Moments are taken about ``centre`` (a point near the plane) so that one pass keeps its
    precision.
    """
    grid = pts.reshape(-1, pts.shape[-2], 3)  # (rows, cols, 3); an (N, 3) cloud is one row
    rows, cols = (4, 4) if grid.shape[0] > 1 else (1, 16)  # a sixteenth of the points ...
    if grid.shape[0] * grid.shape[1] <= _REFIT_ALL:  # ... of a large cloud only
        rows, cols = 1, 1
    count, shifted_sum, scatter = _inlier_moments(
        grid, normal, offset, distance, centre, rows, cols
    )
    if count < 3:
        return normal, offset
    mean = shifted_sum / count
    cov = scatter / count - np.outer(mean, mean)
    refit = np.linalg.eigh(cov)[1][:, 0]
    return refit, float(-refit @ (centre + mean))


@kernel("f4[:, :, ::1], f8[:], f8, f8, f8[::1], i8, i8")
def _inlier_moments(  # pragma: no cover - compiled
    grid: NDArray[np.float32],
    normal: NDArray[np.float64],
    offset: float,
    distance: float,
    centre: NDArray[np.float64],
    rows: int,
    cols: int,
) -> tuple[int, NDArray[np.float64], NDArray[np.float64]]:
    """Count, sum, scatter of ``p − centre`` over the lattice points within ``distance``."""
    a, b, c = normal[0], normal[1], normal[2]
    cx, cy, cz = centre[0], centre[1], centre[2]
    n = 0
    sx = sy = sz = 0.0
    xx = xy = xz = yy = yz = zz = 0.0
    for r in range(0, grid.shape[0], rows):
        for k in range(0, grid.shape[1], cols):
            x = np.float64(grid[r, k, 0])
            y = np.float64(grid[r, k, 1])
            z = np.float64(grid[r, k, 2])
            if abs(a * x + b * y + c * z + offset) <= distance:  # False for NaN
                n += 1
                x, y, z = x - cx, y - cy, z - cz
                sx += x
                sy += y
                sz += z
                xx += x * x
                xy += x * y
                xz += x * z
                yy += y * y
                yz += y * z
                zz += z * z
    scatter = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return n, np.array([sx, sy, sz]), scatter


def _oriented(normal: NDArray[np.float64], offset: float) -> tuple[NDArray[np.float64], float]:
    """Flip the plane so that the camera (origin) is on its positive side."""
    if offset < 0:
        return -normal, -offset
    return normal, offset


def _subsample(
    pts: NDArray[np.float32], max_samples: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """At most ``max_samples`` finite points drawn uniformly with replacement, float64 (S, 3).

    Rejection sampling: random pixels are drawn and the non-finite ones dropped, so the cost is
    O(max_samples) and no full-frame index is built. A cloud with no more than
    ``max_samples`` points, or too sparse for a few rounds of draws to fill the sample, is
    sampled exactly from its finite points instead.
    """
    flat = pts.reshape(-1, 3)
    if flat.shape[0] > max_samples:
        sample = np.empty((max_samples, 3))
        got = 0
        for _ in range(4):  # ≥ 1/8 of the pixels finite fills the sample almost surely
            draws = rng.integers(0, flat.shape[0], 2 * max_samples)
            got = _gather_finite(flat, draws, sample, got)
            if got == max_samples:
                return sample
    idx = np.flatnonzero(np.isfinite(flat).all(axis=1))
    if idx.size < 3:
        raise NoPlaneFoundError(f"no plane: only {idx.size} finite points (need ≥ 3)")
    if idx.size > max_samples:
        idx = idx[rng.integers(0, idx.size, max_samples)]
    return flat[idx].astype(np.float64)


@kernel("f4[:, ::1], i8[::1], f8[:, ::1], i8")
def _gather_finite(  # pragma: no cover - compiled
    flat: NDArray[np.float32], candidates: NDArray[np.int64], out: NDArray[np.float64], got: int
) -> int:
    """Append the finite ``flat[candidates]`` rows to ``out`` from row ``got``; return the count."""
    for j in candidates:
        if got == out.shape[0]:
            break
        x, y, z = flat[j, 0], flat[j, 1], flat[j, 2]
        if np.isfinite(x) and np.isfinite(y) and np.isfinite(z):
            out[got, 0], out[got, 1], out[got, 2] = x, y, z
            got += 1
    return got


def _best_candidate(
    sample: NDArray[np.float64], distance: float, n_iter: int, rng: np.random.Generator
) -> tuple[NDArray[np.float64] | None, float]:
    """All candidates at once: (n_iter, 3) normals, scored preemptively on the subsample.

    Preemptive RANSAC (Nistér 2005): every candidate is scored on the first
    ``_PREEMPT_POINTS`` sample points (a random subset already), only the ``_PREEMPT_KEEP``
    best of them on the whole (S, 3) subsample: a quarter of the point-plane tests.
    """
    tri = sample[rng.integers(0, len(sample), (n_iter, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    ok = norms > 1e-12  # collinear or repeated points give no plane
    if ok.all():  # the usual case: the same values without the boolean gathers
        normals /= norms[:, None]
        offsets = -np.einsum("ij,ij->i", normals, tri[:, 0])
    elif not ok.any():
        return None, 0.0
    else:
        normals = normals[ok] / norms[ok, None]
        offsets = -np.einsum("ij,ij->i", normals, tri[ok, 0])
    if len(sample) > _PREEMPT_POINTS and len(normals) > _PREEMPT_KEEP:
        first = _score_candidates(sample[:_PREEMPT_POINTS], normals, offsets, distance)
        keep = np.sort(np.argsort(-first, kind="stable")[:_PREEMPT_KEEP])
        normals, offsets = normals[keep], offsets[keep]
    scores = _score_candidates(sample, normals, offsets, distance)
    best = int(np.argmax(scores))  # first of the best: deterministic
    return normals[best], float(offsets[best])


_PREEMPT_POINTS = 500  # points scoring every candidate
_REFIT_ALL = 20_000  # clouds up to this many points are refit on every point
_PREEMPT_KEEP = 10  # candidates scored on the whole subsample


@kernel("f8[:, ::1], f8[:, ::1], f8[::1], f8")
def _score_candidates(
    sample: NDArray[np.float64],
    normals: NDArray[np.float64],
    offsets: NDArray[np.float64],
    distance: float,
) -> NDArray[np.int64]:
    """Inlier count of each candidate plane on the sample: sequential, no BLAS threads."""
    scores = np.zeros(normals.shape[0], dtype=np.int64)
    for k in range(normals.shape[0]):
        a, b, c, d = normals[k, 0], normals[k, 1], normals[k, 2], offsets[k]
        count = 0
        for i in range(sample.shape[0]):
            if abs(a * sample[i, 0] + b * sample[i, 1] + c * sample[i, 2] + d) <= distance:
                count += 1
        scores[k] = count
    return scores


def _lstsq_plane_of_copy(
    inlier_points: NDArray[np.float64],
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """`_lstsq_plane` and the centroid, centring ``inlier_points`` (a copy: it is overwritten)."""
    centroid = inlier_points.mean(axis=0)
    inlier_points -= centroid
    _, vectors = np.linalg.eigh(inlier_points.T @ inlier_points)
    normal = vectors[:, 0]
    return normal, float(-normal @ centroid), centroid


def _lstsq_plane(inlier_points: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    """Total least squares: the normal is the eigenvector of the smallest scatter eigenvalue.

    Same plane as the smallest right-singular vector of the centred points, from a 3×3
    eigenproblem instead of an (S, 3) SVD.
    """
    centroid = inlier_points.mean(axis=0)
    centred = inlier_points - centroid
    _, vectors = np.linalg.eigh(centred.T @ centred)
    normal = vectors[:, 0]
    return normal, float(-normal @ centroid)
