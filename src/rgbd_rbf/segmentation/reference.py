"""The plain numpy references of the compiled depth-gap path: slow, obvious, for checking.

Every fast path of `rgbd_rbf.segmentation` keeps a reference written with whole-array numpy
and scipy, tested equal to it. Those of the depth-gap pipeline (regions, their pixel
indices, the support plane's removal) are public so that a user can check a result of the
compiled path on their own frames, or time the two side by side
(``benchmarks/bench_segmentation.py``, ``benchmarks/run.py``).

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.segmentation import segment_points
>>> from rgbd_rbf.segmentation.reference import segment_points_reference
>>> xyz = np.zeros((4, 6, 3), np.float32)
>>> xyz[..., 0], xyz[..., 1] = np.meshgrid(np.arange(6) * 0.01, np.arange(4) * 0.01)
>>> xyz[..., 2] = 1.0
>>> xyz[:, 3:, 2] = 1.5  # a depth gap between columns 2 and 3
>>> ok = np.ones((4, 6), bool)
>>> fast = segment_points(xyz, max_gap=0.02, valid=ok)
>>> slow = segment_points_reference(xyz, ok, 0.02)
>>> bool((fast == slow).all()), int(slow.max())
(True, 2)
"""

from __future__ import annotations

from rgbd_rbf.segmentation._reference import (
    region_indices_reference,
    remove_support_plane_reference,
    segment_points_reference,
)

__all__ = [
    "region_indices_reference",
    "remove_support_plane_reference",
    "segment_points_reference",
]
