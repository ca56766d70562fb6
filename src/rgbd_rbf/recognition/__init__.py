"""Whole frames in one call, streams of frames, and objects followed over time.

- `pipeline`: ``recognize(frame, model)`` (support surfaces removed, regions, signatures,
  label sets) and ``segment(frame)``; `FrameRecognizer` the same with buffers reused frame
  after frame.
- `stream`: ``run_stream(frames, model)``, per-frame results and timing statistics.
- `tracking`: `Tracker` follows the objects of a stream and fuses their label sets over time
  (bounded state); ``watch(frames, model)`` runs a stream through it.

The names below are imported on first use, so ``import rgbd_rbf.recognition`` stays cheap.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.io import PointCloud
>>> from rgbd_rbf.recognition import segment
>>> xyz = np.full((4, 6, 3), np.nan, np.float32)
>>> xyz[1:3, 1:3] = [0.0, 0.0, 1.0]
>>> segment(PointCloud(xyz=xyz), remove_plane=False, min_size=1).n_regions
1
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below are imported on first use (``__getattr__``)
    from .pipeline import (
        MODES,
        STAGES,
        DetectedObject,
        FrameRecognizer,
        Scene,
        frame_arrays,
        label_sets,
        recognize,
        segment,
    )
    from .stream import FrameResult, StreamStats, run_stream
    from .tracking import (
        FUSION_RULES,
        FrameHeader,
        Track,
        Tracker,
        WatchedFrame,
        track_summary,
        watch,
    )

# public name -> the submodule defining it
_EXPORTS = {
    "MODES": "pipeline",
    "STAGES": "pipeline",
    "DetectedObject": "pipeline",
    "FrameRecognizer": "pipeline",
    "Scene": "pipeline",
    "frame_arrays": "pipeline",
    "label_sets": "pipeline",
    "recognize": "pipeline",
    "segment": "pipeline",
    "FrameResult": "stream",
    "StreamStats": "stream",
    "run_stream": "stream",
    "FUSION_RULES": "tracking",
    "FrameHeader": "tracking",
    "Track": "tracking",
    "Tracker": "tracking",
    "WatchedFrame": "tracking",
    "track_summary": "tracking",
    "watch": "tracking",
}

__all__ = [
    "FUSION_RULES",
    "MODES",
    "STAGES",
    "DetectedObject",
    "FrameHeader",
    "FrameRecognizer",
    "FrameResult",
    "Scene",
    "StreamStats",
    "Track",
    "Tracker",
    "WatchedFrame",
    "frame_arrays",
    "label_sets",
    "recognize",
    "run_stream",
    "segment",
    "track_summary",
    "watch",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
