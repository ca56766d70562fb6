"""Plain numpy/scipy reference of the depth-gap segmentation, for testing the fast path.

Obvious rather than fast: build every joined neighbour pair as an edge of a sparse graph
(same float32 test as PCL's ``EuclideanClusterComparator``), take
``scipy.sparse.csgraph.connected_components``, then renumber the components in raster order
of their first pixel and apply the size limits.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = [
    "region_indices_reference",
    "remove_support_plane_reference",
    "segment_points_reference",
]

# (row, col) offsets of the neighbours already visited in a raster scan
_OFFSETS = {4: ((0, -1), (-1, 0)), 8: ((0, -1), (-1, 0), (-1, -1), (-1, 1))}


def _edges(
    xyz: NDArray[np.float32],
    ok: NDArray[np.bool_],
    dr: int,
    dc: int,
    gap: np.float32,
    depth_only: bool,
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Flat index pairs (p, q) with q = p + (dr, dc) joined."""
    height, width = ok.shape
    r0, r1 = max(0, -dr), height - max(0, dr)
    c0, c1 = max(0, -dc), width - max(0, dc)
    a = xyz[r0:r1, c0:c1]
    b = xyz[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
    d = a - b
    if depth_only:
        joined = np.abs(d[..., 2]) < gap
    else:
        joined = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
        joined = joined < gap
    joined &= ok[r0:r1, c0:c1] & ok[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
    rows, cols = np.nonzero(joined)
    p = (rows + r0) * width + cols + c0
    return p, p + dr * width + dc


def segment_points_reference(
    xyz: np.ndarray,
    ok: np.ndarray,
    max_gap: float,
    *,
    connectivity: int = 4,
    min_size: int = 1,
    max_size: int | None = None,
    depth_only: bool = False,
) -> np.ndarray:
    """Label checked inputs the obvious way: (H, W) int32 as `segment_points` gives.

    ``xyz`` (H, W, 3) float32 metres, ``ok`` (H, W) bool the usable pixels, ``max_gap``
    metres; the keywords as `segment_points`'s (``depth_only``: its ``mode="depth"``).

    Examples
    --------
    >>> xyz = np.zeros((2, 4, 3), np.float32)
    >>> xyz[..., 2] = [1.0, 1.0, 1.5, 1.5]  # a depth gap between columns 1 and 2
    >>> segment_points_reference(xyz, np.ones((2, 4), bool), 0.02, depth_only=True).tolist()
    [[1, 1, 2, 2], [1, 1, 2, 2]]
    """
    xyz = np.asarray(xyz, dtype=np.float32)
    gap = np.float32(max_gap)
    pairs = [_edges(xyz, ok, dr, dc, gap, depth_only) for dr, dc in _OFFSETS[connectivity]]
    src = np.concatenate([p for p, _ in pairs])
    dst = np.concatenate([q for _, q in pairs])
    n = ok.size
    graph = coo_matrix((np.ones(src.size, np.int8), (src, dst)), shape=(n, n)).tocsr()
    _, comp = connected_components(graph, directed=False)
    comp = np.where(ok.ravel(), comp, -1)
    labels = np.zeros(n, dtype=np.int32)
    valid_idx = np.flatnonzero(comp >= 0)
    _, first, inverse, counts = np.unique(
        comp[valid_idx], return_index=True, return_inverse=True, return_counts=True
    )
    rank = np.empty(first.size, dtype=np.int32)
    rank[np.argsort(first)] = np.arange(1, first.size + 1, dtype=np.int32)
    keep = counts >= min_size
    if max_size is not None:
        keep &= counts <= max_size
    renumber = np.zeros(first.size + 1, dtype=np.int32)  # by raster rank
    renumber[np.sort(rank[keep])] = np.arange(1, int(keep.sum()) + 1, dtype=np.int32)
    labels[valid_idx] = renumber[rank[inverse]]
    return labels.reshape(ok.shape)


def region_indices_reference(labels: np.ndarray) -> list[np.ndarray]:
    """Flat pixel indices of each label 1..max, by a stable argsort.

    Examples
    --------
    >>> [i.tolist() for i in region_indices_reference(np.array([[1, 0], [2, 1]]))]
    [[0, 3], [2]]
    """
    flat = np.asarray(labels).ravel()
    n = int(flat.max(initial=0))
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=n + 1)
    return np.split(order[counts[0] :], np.cumsum(counts[1:])[:-1]) if n else []


def remove_support_plane_reference(
    xyz: np.ndarray,
    *,
    distance: float = 0.01,
    n_iter: int = 100,
    max_samples: int = 4000,
    random_state: int = 0,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Plain numpy support-plane removal: ``(valid (H, W) bool, normal (3,), offset)``.

    The obvious way: index every finite point, subsample it, score all candidate planes by one
    matrix product, refit the best by SVD, then the off-plane mask by numpy over the frame
    (float32, like the fast path). Random like the fast path, so the two agree in plane and
    masks up to the sampling, not bit for bit.

    Examples
    --------
    >>> u, v = np.meshgrid(np.linspace(-0.5, 0.5, 40), np.linspace(-0.5, 0.5, 30))
    >>> xyz = np.dstack([u, v, np.full_like(u, 1.0)]).astype(np.float32)
    >>> xyz[10:15, 10:15, 2] = 0.9  # a box standing 10 cm in front of the plane
    >>> valid, normal, offset = remove_support_plane_reference(xyz)
    >>> int(valid.sum()), np.round(np.abs(normal), 3).tolist(), round(offset, 3)
    (25, [0.0, 0.0, 1.0], 1.0)
    """
    pts = np.asarray(xyz, dtype=np.float32)
    flat = pts.reshape(-1, 3)
    idx = np.flatnonzero(np.isfinite(flat).all(axis=1))
    rng = np.random.default_rng(random_state)
    if idx.size > max_samples:
        idx = idx[rng.integers(0, idx.size, max_samples)]
    sample = flat[idx].astype(np.float64)
    tri = sample[rng.integers(0, len(sample), (n_iter, 3))]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    norms = np.linalg.norm(normals, axis=1)
    normals, tri = normals[norms > 1e-12] / norms[norms > 1e-12, None], tri[norms > 1e-12]
    offsets = -np.einsum("ij,ij->i", normals, tri[:, 0])
    scores = (np.abs(sample @ normals.T + offsets) <= distance).sum(axis=0)
    best = int(np.argmax(scores))
    near = sample[np.abs(sample @ normals[best] + offsets[best]) <= distance]
    centroid = near.mean(axis=0)
    normal = np.linalg.svd(near - centroid, full_matrices=False)[2][-1]
    offset = float(-normal @ centroid)
    if offset < 0:
        normal, offset = -normal, -offset
    signed = flat @ normal.astype(np.float32) + np.float32(offset)
    return (signed > np.float32(distance)).reshape(pts.shape[:-1]), normal, offset
