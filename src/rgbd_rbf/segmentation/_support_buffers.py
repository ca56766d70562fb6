"""Per-pixel arrays of `remove_support_planes` for one frame size (private).

`remove_support_planes` makes a new set on every call (the masks it returns are the caller's
to keep); a `rgbd_rbf.recognition.FrameRecognizer` keeps one set from frame to frame, so its
supports stage allocates no frame-sized array after the first frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.segmentation._convexity_buffers import carved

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
        # the scratch in one block (`carved`: huge pages, for a call that makes its own);
        # the masks a caller may keep are arrays of their own
        part = carved({
            "queue": (size, np.int64),
            "patch_index": (size, np.int64),
            "index": (size, np.int64),
            "normals64": (3 * size, np.float64),
            "dots": (size, np.float64),
            "cells": (size, np.float64),
            "near": (size, np.int64),
            "normals": (3 * size, np.float32),
            "members": (size, np.bool_),
            "seen": (size, np.bool_),
            "patch": (size, np.bool_),
            "support": (size, np.bool_),
            "facing": (size, np.bool_),
        })  # fmt: skip
        part["members"][:] = False
        part["seen"][:] = False
        self.queue: NDArray[np.int64] = part["queue"]
        self.members: NDArray[np.bool_] = part["members"]
        self.seen: NDArray[np.bool_] = part["seen"]
        self.patch: NDArray[np.bool_] = part["patch"]
        self.support: NDArray[np.bool_] = part["support"]
        self.patch_index: NDArray[np.int64] = part["patch_index"]
        self.index: NDArray[np.int64] = part["index"]
        self.normals: NDArray[np.float32] = part["normals"].reshape(size, 3)
        self.normals64: NDArray[np.float64] = part["normals64"].reshape(size, 3)
        self.dots: NDArray[np.float64] = part["dots"]
        self.facing: NDArray[np.bool_] = part["facing"]
        self.cells: NDArray[np.float64] = part["cells"]
        self.near: NDArray[np.int64] = part["near"]
        self._masks: list[NDArray[np.bool_]] = []

    def mask(self, k: int) -> NDArray[np.bool_]:
        """``(H, W) bool`` mask of the ``k``-th further support (made on first need)."""
        while len(self._masks) <= k:
            self._masks.append(np.empty(self.shape, dtype=np.bool_))
        return self._masks[k]
