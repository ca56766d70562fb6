"""Recognition on a stream of frames: buffers reused, plane reused, time per stage.

``run_stream(frames, model)`` yields one `FrameResult` per frame. Behind it one
`rgbd_rbf.recognition.pipeline.FrameRecognizer` keeps its per-pixel buffers (labels, masks,
union-find, sort, back-projection) from frame to frame, so after the first frame no allocation
grows with the pixel count, and each frame starts from the previous frame's support plane,
refitted only when it no longer holds (`rgbd_rbf.segmentation.refine_plane`). A `StreamStats`
collects the time of every stage of every frame and prints a per-stage summary.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.classify import RBFSetClassifier
>>> from rgbd_rbf.io import PointCloud
>>> model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)),
...                                ["a", "b"] * 10)
>>> xyz = np.full((6, 6, 3), np.nan, np.float32); xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
>>> stats = StreamStats()
>>> results = run_stream([PointCloud(xyz=xyz)] * 3, model, stats=stats,
...                      remove_plane=False, min_size=1)
>>> [len(r.objects) for r in results], stats.n_frames
([1, 1, 1], 3)
"""

from __future__ import annotations

import os
import statistics
import sys
from collections import deque
from collections.abc import Iterable, Iterator, Sized
from dataclasses import dataclass, field
from pathlib import Path
from time import perf_counter
from typing import Any, Protocol, TextIO

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import Frame, PointCloud, read_frame
from rgbd_rbf.io.frame import CLOUD_SUFFIXES
from rgbd_rbf.recognition.pipeline import STAGES, DetectedObject, FrameRecognizer

__all__ = ["FrameResult", "StreamStats", "run_stream"]


@dataclass(frozen=True, eq=False)
class FrameResult:
    """What one frame of a stream gave.

    Attributes
    ----------
    index : int
        Position in the stream, from 0.
    source : str or None
        The file the frame was read from, when the stream gave a path.
    objects : list of DetectedObject
        As `rgbd_rbf.recognition.pipeline.recognize` returns (they own their arrays).
    labels : (H, W) int32
        The frame's label image. **A reused buffer**: the next frame overwrites it; copy it to
        keep it.
    plane : PlaneFit or None
        The support plane removed (``plane.inliers`` is a reused buffer too).
    plane_reused : bool
        True when the previous frame's plane still held and was kept.
    timings : dict of str to float
        Seconds per stage (keys of `rgbd_rbf.recognition.pipeline.STAGES` that ran, plus
        ``"total"``).

    Examples
    --------
    >>> from rgbd_rbf.io import Frame
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> model = RBFSetClassifier().fit(np.random.default_rng(0).random((20, 12)), ["a"] * 20)
    >>> xyz = np.zeros((30, 30, 3), np.float32); xyz[..., 2] = 1.0
    >>> result = next(run_stream([Frame(xyz=xyz)], model, max_gap=0.05, min_size=10))
    >>> result.index, result.labels.shape, "total" in result.timings
    (0, (30, 30), True)
    """

    index: int
    source: str | None
    objects: list[DetectedObject]
    labels: np.ndarray
    plane: Any
    plane_reused: bool
    timings: dict[str, float]


# Frames whose times the median is taken over: enough for a steady estimate, and a bound on
# memory however long a stream runs (counts, sums and minima cover every frame).
MEDIAN_WINDOW = 10_000


@dataclass
class _StageTimes:
    """Running figures of one stage: every frame's count, sum and minimum, recent values."""

    count: int = 0
    total: float = 0.0
    minimum: float = float("inf")
    recent: deque[float] = field(default_factory=lambda: deque(maxlen=MEDIAN_WINDOW))

    def add(self, sec: float) -> None:
        self.count += 1
        self.total += sec
        self.minimum = min(self.minimum, sec)
        self.recent.append(sec)


@dataclass
class StreamStats:
    """Per-stage times of the frames of a stream, in bounded memory.

    Frame counts, means, minima and frames per second cover every frame; the median is over
    the last `MEDIAN_WINDOW` frames, so a stream run for hours keeps a fixed amount of state
    and costs the same per frame at frame 100,000 as at frame 10.

    Attributes
    ----------
    stages : dict of str to running figures
        For each stage (and ``"total"``): frames, summed seconds, minimum, recent values.
    plane_reused : int
        Frames that kept the previous frame's plane.

    Examples
    --------
    >>> stats = StreamStats()
    >>> stats.add({"plane": 0.001, "total": 0.002}, plane_reused=True)
    >>> stats.n_frames, round(stats.fps), stats.rows()[0]["stage"]
    (1, 500, 'plane')
    """

    stages: dict[str, _StageTimes] = field(default_factory=dict)
    plane_reused: int = 0

    def add(self, timings: dict[str, float], *, plane_reused: bool = False) -> None:
        """Record one frame's ``timings`` (seconds per stage).

        Examples
        --------
        >>> stats = StreamStats()
        >>> stats.add({"total": 0.01}); stats.add({"total": 0.03}, plane_reused=True)
        >>> stats.n_frames, stats.plane_reused
        (2, 1)
        """
        for stage, sec in timings.items():
            times = self.stages.get(stage)
            if times is None:
                times = self.stages[stage] = _StageTimes()
            times.add(sec)
        self.plane_reused += bool(plane_reused)

    @property
    def n_frames(self) -> int:
        """Frames recorded."""
        total = self.stages.get("total")
        return total.count if total is not None else 0

    @property
    def fps(self) -> float:
        """Frames per second sustained (frames over the summed total time; 0 when empty)."""
        total = self.stages.get("total")
        return total.count / total.total if total is not None and total.total > 0 else 0.0

    def rows(self) -> list[dict[str, Any]]:
        """One dict per stage, in pipeline order: ``stage, frames, min_ms, median_ms, mean_ms``.

        ``median_ms`` is over the last `MEDIAN_WINDOW` frames, the others over every frame.

        Examples
        --------
        >>> stats = StreamStats()
        >>> stats.add({"segmentation": 0.001, "total": 0.004})
        >>> [(r["stage"], round(r["median_ms"], 3)) for r in stats.rows()]
        [('segmentation', 1.0), ('total', 4.0)]
        """
        order = [s for s in (*STAGES, "total") if s in self.stages]
        order += sorted(set(self.stages) - set(order))
        return [
            {
                "stage": s,
                "frames": self.stages[s].count,
                "min_ms": self.stages[s].minimum * 1e3,
                "median_ms": statistics.median(self.stages[s].recent) * 1e3,
                "mean_ms": self.stages[s].total / self.stages[s].count * 1e3,
            }
            for s in order
        ]

    def summary(self) -> str:
        """Return the per-stage table as text (milliseconds), with frames per second.

        Examples
        --------
        >>> stats = StreamStats()
        >>> stats.add({"total": 0.005})
        >>> stats.summary().splitlines()[-1]
        '1 frames, 200.0 frames/s, plane reused on 0'
        """
        lines = [f"{'stage':16s} {'frames':>6s} {'min ms':>8s} {'median ms':>10s} {'mean ms':>8s}"]
        for row in self.rows():
            lines.append(
                f"{row['stage']:16s} {row['frames']:6d} {row['min_ms']:8.2f} "
                f"{row['median_ms']:10.2f} {row['mean_ms']:8.2f}"
            )
        lines.append(
            f"{self.n_frames} frames, {self.fps:.1f} frames/s, plane reused on {self.plane_reused}"
        )
        return "\n".join(lines)


def _read_file(path: str | os.PathLike[str]) -> Frame:
    """Read one frame file of a stream: ``.pcd`` or ``.ply``, with `rgbd_rbf.io.read_frame`.

    Raises
    ------
    InputError
        Any other suffix: depth images need intrinsics (read them with ``read_frame`` and pass
        the frames).
    """
    path = Path(path)
    if path.suffix.lower() not in CLOUD_SUFFIXES:
        raise InputError(
            f"a stream file must be .pcd or .ply; got {str(path)!r} "
            "(read depth images with read_frame(path, color=, intrinsics=) and pass the Frame)"
        )
    return read_frame(path)


def run_stream(
    frames: Iterable[Frame | PointCloud | str | os.PathLike[str]],
    model: Any,
    *,
    progress: bool = False,
    stats: _Stats | None = None,
    reuse_plane: bool = True,
    summary_file: TextIO | None = None,
    **options: Any,
) -> Iterator[FrameResult]:
    """Recognize the frames of a stream one after the other, reusing buffers and the plane.

    Parameters
    ----------
    frames : iterable of Frame, PointCloud or path
        Frames (``read_frame``), organized clouds, or ``.pcd`` / ``.ply`` files read as they
        come (timed as ``"load"``).
        A lazy iterable (a camera, a generator) is consumed one frame at a time.
    model : fitted RBFSetClassifier
    progress : bool, default False
        Show a progress bar (tqdm, on stderr, only when it is a terminal) and print the
        per-stage summary of ``stats`` at the end (to ``summary_file``, default stderr).
    stats : StreamStats, optional
        Filled frame by frame (pass one to read the summary afterwards).
    reuse_plane : bool, default True
        Start each frame from the previous frame's plane (kept while it still fits).
    summary_file : text file, optional
        Where ``progress`` prints the summary (default ``sys.stderr``).
    **options
        As in `rgbd_rbf.recognition.pipeline.recognize` (segmentation and signature options).

    Yields
    ------
    FrameResult
        One per frame, in order. Its ``labels`` (and ``plane.inliers``) are buffers that the
        next frame overwrites.

    Raises
    ------
    InputError
        Unknown option, a frame that is not organized, or a file that is neither PCD nor PLY.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.classify import RBFSetClassifier
    >>> from rgbd_rbf.io import PointCloud
    >>> model = RBFSetClassifier().fit(np.random.default_rng(0).normal(size=(20, 12)),
    ...                                ["a", "b"] * 10)
    >>> xyz = np.full((6, 6, 3), np.nan, np.float32); xyz[1:4, 1:4] = [0.0, 0.0, 1.0]
    >>> first = next(run_stream([PointCloud(xyz=xyz)], model, remove_plane=False, min_size=1))
    >>> first.index, len(first.objects), "segmentation" in first.timings
    (0, 1, True)
    """
    recognizer = FrameRecognizer(model, reuse_plane=reuse_plane, **options)
    stats = stats if stats is not None else StreamStats()
    bar = _progress_bar(frames, progress)
    try:
        for index, item in enumerate(bar):
            yield _one_frame(recognizer, index, item, stats)
    finally:
        bar.close()
        if progress:
            print(stats.summary(), file=summary_file or sys.stderr)


class _Stats(Protocol):
    """What `run_stream` needs of its ``stats``: a `StreamStats`, or one that keeps less."""

    def add(self, timings: dict[str, float], *, plane_reused: bool = False) -> None: ...
    def summary(self) -> str: ...


def _one_frame(recognizer: FrameRecognizer, index: int, item: Any, stats: _Stats) -> Any:
    t0 = perf_counter()
    source = None
    if isinstance(item, str | os.PathLike):
        source = os.fspath(item)
        item = _read_file(item)
    t1 = perf_counter()
    objects = recognizer(item)
    timings = dict(recognizer.timings)
    if source is not None:
        timings = {"load": t1 - t0, **timings}
    timings["total"] = perf_counter() - t0
    stats.add(timings, plane_reused=recognizer.plane_reused)
    labels = recognizer.labels
    assert labels is not None  # set by every call
    return FrameResult(
        index, source, objects, labels, recognizer.plane, recognizer.plane_reused, timings
    )


def _progress_bar(frames: Iterable[Any], progress: bool) -> Any:
    from tqdm import tqdm

    total = len(frames) if isinstance(frames, Sized) else None
    disable = not (progress and sys.stderr.isatty())
    return tqdm(frames, total=total, unit="frame", disable=disable, file=sys.stderr)
