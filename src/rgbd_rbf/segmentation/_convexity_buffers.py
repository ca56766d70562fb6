"""Reused per-pixel buffers of the convexity segmentation (private; see `convexity`).

`segment_convex` works on the smallest box of the grid that holds every usable pixel (the
rest can neither hold a region nor give a normal), in arrays of that box's shape. A stream
keeps one `ConvexityBuffers` so that no frame allocates them again: each array is a view of a
flat buffer made once, at the frame's size: the regions stage's scratch too (the growing
rings' pixels, the boundary links and the bridges), so that none is made per frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["ConvexityBuffers", "CropArrays", "carved", "usable_box"]


@dataclass(frozen=True, eq=False)
class CropArrays:
    """The arrays of one crop of ``(h, w)`` pixels, all C-contiguous.

    Attributes
    ----------
    points : (h, w, 3) float32
    mask : (h, w) bool
    ok, has_normal, seeds : (h, w) bool
    rows, cols, labels : (h, w) int32
    normals : (h * w, 3) float32
    queue : (h * w,) int64
    parent : (h * w + 1,) int32
    todo : (h * w,) int64, taken : (h * w,) int32
        The growing rings' scratch (the pixels a ring labelled, the labels it gives).
    links_a, links_b : (2 * h * w,) int32, links_join : (2 * h * w,) bool
        Room for every link between grid neighbours (two per pixel): the boundary links'
        regions and verdicts, then the bridges' regions.
    keys : (2 * h * w,) int64
        The links' region pairs, sorted to count them.
    """

    points: NDArray[np.float32]
    mask: NDArray[np.bool_]
    ok: NDArray[np.bool_]
    has_normal: NDArray[np.bool_]
    seeds: NDArray[np.bool_]
    rows: NDArray[np.int32]
    cols: NDArray[np.int32]
    labels: NDArray[np.int32]
    normals: NDArray[np.float32]
    queue: NDArray[np.int64]
    parent: NDArray[np.int32]
    todo: NDArray[np.int64]
    taken: NDArray[np.int32]
    links_a: NDArray[np.int32]
    links_b: NDArray[np.int32]
    links_join: NDArray[np.bool_]
    keys: NDArray[np.int64]


class ConvexityBuffers:
    """Flat buffers for crops of at most ``size`` pixels, made once.

    Examples
    --------
    >>> buffers = ConvexityBuffers(12)
    >>> a = buffers.crop(3, 4)
    >>> a.points.shape, a.normals.shape, a.links_a.shape, a.points.flags.c_contiguous
    ((3, 4, 3), (12, 3), (24,), True)
    """

    def __init__(self, size: int) -> None:
        self.size = size
        view = carved({
            "keys": (2 * size, np.int64),
            "queue": (size, np.int64),
            "todo": (size, np.int64),
            "f4": (6 * size, np.float32),  # points, normals
            "i4": (3 * size, np.int32),  # rows, cols, labels
            "links": (4 * size, np.int32),
            "taken": (size, np.int32),
            "parent": (size + 1, np.int32),  # union-find of the seeds' labels
            "b1": (4 * size, np.bool_),  # mask, ok, has_normal, seeds
            "joins": (2 * size, np.bool_),
        })  # fmt: skip
        self._f4, self._b1, self._i4 = view["f4"], view["b1"], view["i4"]
        self._queue, self._todo, self._taken = view["queue"], view["todo"], view["taken"]
        self._links = view["links"].reshape(2, 2 * size)
        self._joins, self._keys, self._parent = view["joins"], view["keys"], view["parent"]

    def crop(self, h: int, w: int) -> CropArrays:
        """Return views of the buffers shaped for an ``(h, w)`` crop (``h * w <= size``)."""
        n = h * w
        if n > self.size:
            raise ValueError(f"a crop of {h}×{w} pixels does not fit buffers of {self.size}")
        f4, b1, i4 = self._f4, self._b1, self._i4
        return CropArrays(
            points=f4[: 3 * n].reshape(h, w, 3),
            normals=f4[3 * n : 6 * n].reshape(n, 3),
            mask=b1[:n].reshape(h, w),
            ok=b1[n : 2 * n].reshape(h, w),
            has_normal=b1[2 * n : 3 * n].reshape(h, w),
            seeds=b1[3 * n : 4 * n].reshape(h, w),
            rows=i4[:n].reshape(h, w),
            cols=i4[n : 2 * n].reshape(h, w),
            labels=i4[2 * n : 3 * n].reshape(h, w),
            queue=self._queue[:n],
            parent=self._parent[: n + 1],
            todo=self._todo[:n],
            taken=self._taken[:n],
            links_a=self._links[0, : 2 * n],
            links_b=self._links[1, : 2 * n],
            links_join=self._joins[: 2 * n],
            keys=self._keys[: 2 * n],
        )


#: bytes each array `carved` from a block starts on (a cache line)
ALIGN = 64


def carved(parts: dict[str, tuple[int, type]]) -> dict[str, NDArray[Any]]:
    """Return new uninitialised 1-D arrays, ``name → (count, dtype)``, carved from one block.

    One block rather than an array each: numpy asks the kernel for huge pages on an
    allocation of 4 MB or more, so a call that makes its buffers for one frame (as
    `segment_convex` and `remove_support_planes` do) faults a few pages in, not thousands
    (the regions of a VGA frame took 4 ms more on their own than in a stream's buffers).
    Each array starts on an `ALIGN`-byte boundary.

    Examples
    --------
    >>> parts = carved({"a": (3, np.int64), "b": (5, np.bool_)})
    >>> parts["a"].shape, parts["b"].dtype, np.shares_memory(parts["a"], parts["b"])
    ((3,), dtype('bool'), False)
    """
    starts, end = {}, 0
    for name, (count, dtype) in parts.items():
        starts[name] = end
        end += -(-count * np.dtype(dtype).itemsize // ALIGN) * ALIGN
    block = np.empty(end + ALIGN, dtype=np.uint8)
    base = -block.ctypes.data % ALIGN  # the first aligned byte
    return {
        name: block[base + at : base + at + count * np.dtype(dtype).itemsize].view(dtype)
        for (name, (count, dtype)), at in zip(parts.items(), starts.values(), strict=True)
    }


#: A box whose columns span more than this share of the width takes whole rows: a band of
#: rows is a view of the frame (no copy), and copying would cost more than it saves.
WHOLE_ROWS = 0.75


def usable_box(
    points: NDArray[np.float32], mask: NDArray[np.bool_] | None
) -> tuple[int, int, int, int] | None:
    """``(r0, r1, c0, c1)``: the rows and columns holding every pixel that may be usable.

    With a mask, its pixels; without, the pixels with a finite depth (a superset of the
    usable ones is enough: outside the box no pixel is usable). Columns spanning more than
    `WHOLE_ROWS` of the width widen to the whole width. None when there is no such pixel.

    Examples
    --------
    >>> mask = np.zeros((4, 5), bool); mask[1, 2] = mask[2, 3] = True
    >>> usable_box(np.zeros((4, 5, 3), np.float32), mask)
    (1, 3, 2, 4)
    """
    inside = mask if mask is not None else np.isfinite(points[..., 2])
    rows = np.flatnonzero(inside.any(axis=1))
    if rows.size == 0:
        return None
    cols = np.flatnonzero(inside[rows[0] : rows[-1] + 1].any(axis=0))
    c0, c1 = int(cols[0]), int(cols[-1]) + 1
    if c1 - c0 > WHOLE_ROWS * inside.shape[1]:
        c0, c1 = 0, inside.shape[1]
    return int(rows[0]), int(rows[-1]) + 1, c0, c1
