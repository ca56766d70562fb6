"""Per-pixel buffers a `rgbd_rbf.recognition.pipeline.FrameRecognizer` keeps from frame to frame."""

from __future__ import annotations

from time import perf_counter
from typing import Any

import numpy as np

from rgbd_rbf.recognition._segment_options import dominant, supports

__all__ = ["FrameScratch"]


class FrameScratch:
    """A recognizer's per-pixel buffers for one frame size (segmentation's plus its own).

    The back-projection and black-colour buffers are made on first need; the signature
    scratch grows with the labelled pixel count (doubling), so a frame costs no allocation
    proportional to the pixels once the stream has seen its largest regions.
    """

    def __init__(self, shape: tuple[int, int]) -> None:
        from rgbd_rbf.segmentation import FrameBuffers

        self.shape = shape
        self.segmentation = FrameBuffers(shape)
        self.order = np.empty(shape[0] * shape[1], dtype=np.int64)
        self._xyz: np.ndarray | None = None
        self._black: np.ndarray | None = None
        self._arange = np.arange(0, dtype=np.int64)
        self._cart = np.empty((0, 3))
        self._heights = np.empty(0, dtype=np.float32)
        self._convex: tuple[dict[str, Any], Any] | None = None
        self._supports: Any = None

    @property
    def labels(self) -> np.ndarray:
        """``(H, W) int32`` labels of the last frame."""
        return self.segmentation.labels

    def segment(self, xyz: np.ndarray, **options: Any) -> tuple[int, Any, bool]:
        """`FrameBuffers.segment` into these buffers, sorting the regions' pixels too."""
        return self.segmentation.segment(xyz, order=self.order, **options)

    def segment_convex(
        self, xyz: np.ndarray, options: dict[str, Any], previous_plane: Any = None
    ) -> tuple[int, Any]:
        """Segment in the convexity mode into these buffers; return ``(R, SupportSurfaces)``.

        The regions' arrays are kept from frame to frame (`ConvexSegmenter`), and so are
        the supports' (`SupportBuffers`: the planes' masks returned are views of them,
        overwritten by the next frame).
        """
        from rgbd_rbf.segmentation.regions import region_order_into

        t0 = perf_counter()
        found, opts = supports(xyz, options, previous_plane, self._support_buffers())
        t1 = perf_counter()
        labels = self.segmentation.labels
        segmenter = self._convex_segmenter(opts)
        segmenter(xyz, found.valid, labels, dominant(found.planes))
        # the regions' pixels counting-sorted straight into the kept buffer (labels are
        # 0..R from segment_convex: no check, no int64 copy, no frame-sized order per frame),
        # scanning only the rows that may hold a label, then shifted to frame indices
        (r0, r1), width = segmenter.rows, self.shape[1]
        starts = region_order_into(labels[r0:r1].ravel(), segmenter.count, self.order)
        if r0 > 0:
            self.order[: starts[-1]] += r0 * width
        self.segmentation.starts = starts
        self.segmentation.timings = {"plane": t1 - t0, "segmentation": perf_counter() - t1}
        return len(starts) - 1, found

    def _support_buffers(self) -> Any:
        """Return the supports' `SupportBuffers` (made on first need)."""
        from rgbd_rbf.segmentation.supports import support_buffers

        if self._supports is None:
            self._supports = support_buffers(self.shape)
        return self._supports

    def _convex_segmenter(self, options: dict[str, Any]) -> Any:
        """Return the regions' `ConvexSegmenter` for these options (kept while they hold)."""
        from rgbd_rbf.segmentation.convexity import ConvexSegmenter

        if self._convex is None or self._convex[0] != options:
            self._convex = (
                dict(options),
                ConvexSegmenter(self.shape[0] * self.shape[1], **options),
            )
        return self._convex[1]

    @property
    def timings(self) -> dict[str, float]:
        """Seconds of the last segmentation's stages."""
        return self.segmentation.timings

    def xyz(self) -> np.ndarray:
        """``(H, W, 3) float32`` back-projection buffer."""
        if self._xyz is None:
            self._xyz = np.empty((*self.shape, 3), dtype=np.float32)
        return self._xyz

    def black(self) -> np.ndarray:
        """``(H, W, 3) uint8`` zeros: the colour of a frame without one."""
        if self._black is None:
            self._black = np.zeros((*self.shape, 3), dtype=np.uint8)
        return self._black

    def arange(self, m: int) -> np.ndarray:
        """``0..m−1`` int64 (a view of a buffer that grows by doubling)."""
        if len(self._arange) < m:
            self._arange = np.arange(max(m, 2 * len(self._arange)), dtype=np.int64)
        return self._arange[:m]

    def heights(self, m: int) -> np.ndarray:
        """``(≥ m,) float32`` scratch for the background tests' heights (grows by doubling)."""
        if len(self._heights) < m:
            self._heights = np.empty(max(m, 2 * len(self._heights)), dtype=np.float32)
        return self._heights

    def cart(self, m: int) -> np.ndarray:
        """``(≥ m, 3) float64`` scratch for Cartesian colours (grows by doubling)."""
        if len(self._cart) < m:
            self._cart = np.empty((max(m, 2 * len(self._cart)), 3))
        return self._cart
