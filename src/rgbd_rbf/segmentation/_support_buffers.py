"""Per-pixel arrays of `remove_support_planes` for one frame size (private).

`remove_support_planes` makes a new set on every call (the masks it returns are the caller's
to keep); a `rgbd_rbf.recognition.FrameRecognizer` keeps one set from frame to frame, so its
supports stage allocates no frame-sized array after the first frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["SupportBuffers"]


class SupportBuffers:
    """The supports stage's (H, W) masks and (H·W,) scratch for one frame size.

    Attributes
    ----------
    valid, inliers, removed : (H, W) bool
        The pixels left to segment, the dominant plane's band, its removed pixels.
    queue : (H·W,) int64
        The walks' pixels (only what a walk reaches is written).
    members, seen : (H·W,) bool
        All False between uses (each user clears what it set).
    patch, support : (H·W,) bool
        A further support's refitted patch and its band's component.
    patch_index : (H·W,) int64
        The patch's pixels, ascending.
    index : (H·W,) int64, normals : (H·W, 3) float32
        The pixels facing up and their normals (the first ones written).
    normals64 : (H·W, 3) float64, dots : (H·W,) float64, facing : (H·W,) bool
        Those normals widened, their dot products with ``up``, the exact angle test; then
        the facing pixels' points widened, their heights, and a height window's pixels.
    cells : (H·W,) float64, near : (H·W,) int64
        The facing pixels' grid cells, m², and the pixels of a height window.

    Examples
    --------
    >>> buffers = SupportBuffers((4, 6))
    >>> buffers.valid.shape, buffers.queue.shape, buffers.mask(1).shape
    ((4, 6), (24,), (4, 6))
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        size = shape[0] * shape[1]
        self.shape = shape
        self.valid: NDArray[np.bool_] = np.empty(shape, dtype=np.bool_)
        self.inliers: NDArray[np.bool_] = np.empty(shape, dtype=np.bool_)
        self.removed: NDArray[np.bool_] = np.empty(shape, dtype=np.bool_)
        self.queue: NDArray[np.int64] = np.empty(size, dtype=np.int64)
        self.members: NDArray[np.bool_] = np.zeros(size, dtype=np.bool_)
        self.seen: NDArray[np.bool_] = np.zeros(size, dtype=np.bool_)
        self.patch: NDArray[np.bool_] = np.empty(size, dtype=np.bool_)
        self.support: NDArray[np.bool_] = np.empty(size, dtype=np.bool_)
        self.patch_index: NDArray[np.int64] = np.empty(size, dtype=np.int64)
        self.index: NDArray[np.int64] = np.empty(size, dtype=np.int64)
        self.normals: NDArray[np.float32] = np.empty((size, 3), dtype=np.float32)
        self.normals64: NDArray[np.float64] = np.empty((size, 3), dtype=np.float64)
        self.dots: NDArray[np.float64] = np.empty(size, dtype=np.float64)
        self.facing: NDArray[np.bool_] = np.empty(size, dtype=np.bool_)
        self.cells: NDArray[np.float64] = np.empty(size, dtype=np.float64)
        self.near: NDArray[np.int64] = np.empty(size, dtype=np.int64)
        self._masks: list[NDArray[np.bool_]] = []

    def mask(self, k: int) -> NDArray[np.bool_]:
        """``(H, W) bool`` mask of the ``k``-th further support (made on first need)."""
        while len(self._masks) <= k:
            self._masks.append(np.empty(self.shape, dtype=np.bool_))
        return self._masks[k]
