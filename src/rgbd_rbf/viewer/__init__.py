"""Frames, regions and label sets logged to `Rerun <https://rerun.io>`_ (extra ``viewer``).

``pip install 'rgbd-rbf[viewer]'`` installs ``rerun-sdk``; it is imported only here. Per frame
(timeline ``frame``) the logger writes the colour image (``camera/rgb``), the depth in metres
(``camera/depth``), the region image (``camera/regions``), one box per object with its track,
label set and fused label set (``camera/objects``), the objects' centroids in metres
(``world/objects``) and a text line (``log``). Target: an ``.rrd`` file to open later with
``rerun out.rrd``, or ``"spawn"`` for a live viewer.
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.errors import MissingExtraError

__all__ = ["RerunLogger"]

PROBE_BYTES = 16 * 1024
"""Room the recording's folder must have before rerun starts writing (a file's header and
first frame need more): rerun 0.47's ``save`` never returns when it fails within its first
bytes, so a disk that is already full is told before it is handed the file."""


def _rerun() -> Any:
    try:
        import rerun
    except ImportError as err:
        raise MissingExtraError("--rerun", "viewer") from err
    return rerun


class RerunLogger:
    """Log a stream's frames and objects to Rerun.

    Parameters
    ----------
    target : str or path-like
        An ``.rrd`` file to write (its folder is created; an existing file is replaced), or
        ``"spawn"`` to start (or reach) a live viewer.

    application_id : str, default "rgbd-rbf"

    Raises
    ------
    OSError
        The file cannot be created (a read-only folder); from `close`, the file could not be
        written whole (a full disk).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "run.rrd"
    >>> log = RerunLogger(out)  # doctest: +SKIP
    >>> log.close(); out.is_file()  # doctest: +SKIP
    True
    """

    def __init__(self, target: str | os.PathLike[str], application_id: str = "rgbd-rbf") -> None:
        self.rr = _rerun()
        self.rec = self.rr.RecordingStream(application_id)
        self.path: Path | None = None
        if os.fspath(target) == "spawn":
            self.rec.spawn()
            return
        path = self.path = Path(target)
        path.parent.mkdir(parents=True, exist_ok=True)  # as every output of the package
        _check_room(path)
        try:
            self.rec.save(os.fspath(path))
        except RuntimeError as err:  # what rerun's save raises when the file cannot be made
            raise OSError(f"{path}: cannot write the Rerun recording ({err})") from err

    def log(self, watched: Any, tracker: Any) -> None:
        """Log one :class:`~rgbd_rbf.recognition.tracking.WatchedFrame` (images, regions, objects).

        Examples
        --------
        >>> from rgbd_rbf.recognition.tracking import Tracker, watch  # doctest: +SKIP
        >>> log, tracker = RerunLogger("spawn"), Tracker(model.classes_)  # doctest: +SKIP
        >>> for watched in watch(named_frames, model, tracker):  # doctest: +SKIP
        ...     log.log(watched, tracker)
        """
        rr, rec = self.rr, self.rec
        rec.set_time("frame", sequence=int(watched.index))
        rgb, depth = _images(watched.frame)
        if rgb is not None:
            rec.log("camera/rgb", rr.Image(rgb))
        rec.log("camera/depth", rr.DepthImage(np.nan_to_num(depth, nan=0.0), meter=1.0))
        rec.log("camera/regions", rr.SegmentationImage(watched.labels.astype(np.uint16)))
        texts, boxes, centroids = [], [], []
        for obj, tid in zip(watched.objects, watched.track_ids, strict=True):
            fused = tracker.labels(tracker.tracks[tid])
            texts.append(f"#{tid} {{{', '.join(obj.label_set)}}} fused {{{', '.join(fused)}}}")
            rows, cols = np.divmod(obj.indices, obj.shape[1])
            boxes.append(
                (cols.min(), rows.min(), cols.max() + 1 - cols.min(), rows.max() + 1 - rows.min())
            )
            centroids.append(np.nanmean(obj.points, axis=0))
        if boxes:
            b = np.array(boxes, dtype=np.float32)
            ids = list(watched.track_ids)
            rec.log(
                "camera/objects",
                rr.Boxes2D(mins=b[:, :2], sizes=b[:, 2:], labels=texts, class_ids=ids),
            )
            rec.log("world/objects", rr.Points3D(np.array(centroids), labels=texts, class_ids=ids))
        else:
            rec.log("camera/objects", rr.Clear(recursive=False))
            rec.log("world/objects", rr.Clear(recursive=False))
        rec.log(
            "log",
            rr.TextLog(f"{watched.name}: {len(watched.objects)} object(s); " + "; ".join(texts)),
        )

    def close(self) -> None:
        """Flush everything to the file or viewer.

        Examples
        --------
        >>> log = RerunLogger("run.rrd")  # doctest: +SKIP
        >>> log.close()  # doctest: +SKIP
        """
        try:
            self.rec.flush()
        except RuntimeError as err:  # rerun's writer thread stopped: the file took no more
            if self.path is None:
                raise
            raise OSError(f"{self.path}: cannot write the Rerun recording ({err})") from err
        finally:
            self.rec.disconnect()


def _check_room(path: Path) -> None:
    """Raise OSError naming ``path`` unless its folder takes `PROBE_BYTES` more.

    Probed with a temporary sibling (same file system), so an earlier recording at ``path``
    stays whole when the disk is full.
    """
    probe = path.with_name(f".{path.name}.{secrets.token_hex(4)}.probe")
    try:
        with probe.open("xb") as handle:
            handle.write(bytes(PROBE_BYTES))
            handle.flush()
            os.fsync(handle.fileno())
    except OSError as err:
        reason = err.strerror or str(err)
        raise OSError(f"{path}: cannot write the Rerun recording ({reason})") from err
    finally:
        probe.unlink(missing_ok=True)


def _images(frame: Any) -> tuple[np.ndarray | None, np.ndarray]:
    """``(rgb (H, W, 3) uint8 or None, depth (H, W) float32 metres)`` of a frame.

    The depth of a cloud frame is its points' z (distance along the optical axis).
    """
    from rgbd_rbf.io import as_frame

    frame = as_frame(frame)
    return frame.color, frame.z
