"""``watch SOURCE --model MODEL``: recognize a bag or a folder of frames as a stream."""

from __future__ import annotations

import argparse
import heapq
import json
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from time import perf_counter
from typing import Any

from . import _common as c
from ._paths import Output, PathRoles


def register(sub: Any) -> None:
    """Add the ``watch`` subcommand."""
    p = sub.add_parser(
        "watch", help="recognize a stream (bag or folder of frames), track and fuse objects"
    )
    p.add_argument(
        "source", metavar="SOURCE", nargs="+",
        help="ROS 1/2 or RealSense bag, or a folder; several bags are merged by time",
    )  # fmt: skip
    p.add_argument("-m", "--model", required=True, metavar="MODEL")
    p.add_argument("--json", action="store_true", help="one JSON line per frame, then a summary")
    p.add_argument("--intrinsics", help="for depth PNGs: preset (kinect_v1, uw) or JSON file")
    p.add_argument("--depth-encoding", default="mm", help="depth PNG encoding (default mm)")
    p.add_argument("--depth-topic")
    p.add_argument("--color-topic")
    p.add_argument("--info-topic")
    p.add_argument("--cloud-topic", help="organized sensor_msgs/PointCloud2 topic to read")
    p.add_argument(
        "--tolerance", type=c.bounded("tolerance"), default=0.02, help="colour/depth pairing, s"
    )
    p.add_argument(
        "--gate",
        type=c.bounded("gate"),
        default=0.1,
        help="largest move between frames, m (default 0.1)",
    )
    p.add_argument(
        "--max-missed", type=c.bounded("max_missed", int), default=30, metavar="N",
        help="frames an object may go unseen before its track is closed (default 30)",
    )  # fmt: skip
    p.add_argument(
        "--fusion-rule", default="intersection",
        choices=("intersection", "product", "mean", "min", "geometric"),
    )  # fmt: skip
    c.add_region_options(p)
    c.add_background_option(p)
    p.add_argument("--limit", type=c.bounded("limit", int), metavar="N", help="stop after N frames")
    p.add_argument(
        "--fixed-frame", metavar="FRAME",
        help="track objects in this /tf frame of the bags (odom, map …): a moving camera",
    )  # fmt: skip
    p.add_argument(
        "--record", metavar="OUT",
        help="write a ROS 2 bag of Detection3DArray + MarkerArray per frame into this new "
        "folder (extra 'bags')",
    )  # fmt: skip
    p.add_argument(
        "--record-storage", choices=("mcap", "sqlite3"), default="mcap",
        help="storage of the --record bag (default mcap, schemas inside)",
    )  # fmt: skip
    p.add_argument(
        "--rerun", metavar="OUT.rrd|spawn",
        help="log to Rerun: a recording file (replaced when it exists) or 'spawn', a live "
        "viewer (extra 'viewer')",
    )  # fmt: skip
    p.set_defaults(  # reads its model without sklearn
        func=cmd_watch,
        predict_only=True,
        paths=PathRoles(inputs=("model", "intrinsics"), folders=("source",), outputs=_outputs),
    )


def _outputs(args: argparse.Namespace) -> list[Output]:
    """Return ``--record``'s new bag folder and ``--rerun``'s file (`rgbd_rbf.cli._paths`)."""
    outputs = []
    if args.record:
        outputs.append(Output(Path(args.record), "--record", "new"))
    if args.rerun and args.rerun != "spawn":
        outputs.append(Output(Path(args.rerun), "--rerun"))
    return outputs


def _natural(path: Path) -> list[Any]:
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", path.name)]


def _is_bag(path: Path) -> bool:
    return (path.is_file() and path.suffix in (".bag", ".mcap", ".db3")) or (
        path.is_dir() and (path / "metadata.yaml").is_file()
    )


def frame_source(path: Path, args: argparse.Namespace) -> Iterator[tuple[str, Any, Any]]:
    """``(name, frame, FrameHeader or None)`` of a bag, or of a folder's frame files."""
    from rgbd_rbf.errors import InputError

    if _is_bag(path):
        yield from _bag_frames(path, args)
        return
    if args.fixed_frame:
        raise InputError(f"{path}: --fixed-frame needs a bag with /tf, not a folder of frames")
    for name, frame in _folder_frames(path, args):
        yield name, frame, None


def _bag_frames(path: Path, args: argparse.Namespace) -> Iterator[tuple[str, Any, Any]]:
    from rgbd_rbf.io import BagPoses, read_bag_stamped
    from rgbd_rbf.recognition.tracking import FrameHeader

    poses = BagPoses(path, args.fixed_frame) if args.fixed_frame else None
    try:
        for stamp, frame_id, frame in read_bag_stamped(
            path, depth_topic=args.depth_topic, color_topic=args.color_topic,
            info_topic=args.info_topic, tolerance=args.tolerance, cloud_topic=args.cloud_topic,
        ):  # fmt: skip
            pose = None if poses is None else poses.cam2world(frame_id, stamp)
            header = FrameHeader(stamp, frame_id, pose, args.fixed_frame)
            yield f"t={stamp / 1e9:.6f}", frame, header
    finally:
        if poses is not None:
            poses.close()


def _sources(paths: list[Path], args: argparse.Namespace) -> Iterator[tuple[str, Any, Any]]:
    """Every source's frames: bags merged by stamp (robots recording at once), else in turn."""
    if len(paths) > 1 and all(_is_bag(p) for p in paths):
        streams = [frame_source(p, args) for p in paths]
        yield from heapq.merge(*streams, key=lambda item: item[2].stamp_ns)
        return
    for path in paths:
        yield from frame_source(path, args)


def _folder_frames(path: Path, args: argparse.Namespace) -> Iterator[tuple[str, Any]]:
    from rgbd_rbf.errors import InputError

    if not path.is_dir():
        raise InputError(f"{path}: expected a bag (.bag, ROS 2 bag folder) or a folder of frames")
    from rgbd_rbf.io import read_frame, resolve_intrinsics

    clouds = sorted(path.glob("*.pcd"), key=_natural)
    depths = sorted(path.glob("*_depth.png"), key=_natural)
    if clouds:
        for f in clouds:
            yield f.name, read_frame(f)
        return
    if not depths:
        raise InputError(f"{path}: no *.pcd files and no *_depth.png + *.png pairs")
    cam = resolve_intrinsics(args.intrinsics)  # once, not a JSON read per frame
    for d in depths:
        color = d.with_name(d.name[: -len("_depth.png")] + ".png")
        yield (
            d.name,
            read_frame(
                d, color if color.is_file() else None, cam, depth_encoding=args.depth_encoding
            ),
        )


def _limited(frames: Iterator[Any], limit: int | None) -> Iterator[Any]:
    for k, item in enumerate(frames):
        if limit is not None and k >= limit:
            return
        yield item


def cmd_watch(args: argparse.Namespace) -> int:
    """Per frame the objects and label sets; at the end the tracks, their sets and the fps."""
    from rgbd_rbf.recognition.tracking import Tracker, watch

    model = c.trained_model(args, args.model)  # with the signature settings it records
    tracker = Tracker(
        model.classes_, gate=args.gate, rule=args.fusion_rule, max_missed=args.max_missed
    )
    frames = _limited(_sources([Path(s) for s in args.source], args), args.limit)
    n, seconds, after_first = _follow(watch(frames, model, tracker, **c.segment_options(args)),
                                      tracker, args)  # fmt: skip
    _print_summary(tracker, list(tracker.tracks.values()), n, seconds, after_first, args.json)
    return 0


def _follow(
    watched: Iterator[Any], tracker: Any, args: argparse.Namespace
) -> tuple[int, float, float]:
    """Print (and log, record) every frame; return (frames, seconds, seconds after the first).

    The ``--rerun`` and ``--record`` outputs are opened at the first frame: a source refused
    before it (damaged, or giving no frame) leaves no empty recording behind.
    """
    logger = recorder = None
    bar = _bar(args)
    n, t0, t_first = 0, perf_counter(), 0.0
    try:
        for frame in watched:
            n += 1
            if n == 1:
                logger, recorder = _logger(args.rerun), _recorder(args)
                t_first = perf_counter()  # after the first frame (compiled code loads)
            bar.update(1)
            if logger is not None:
                logger.log(frame, tracker)
            if recorder is not None:
                recorder.write(frame)
            _print_frame(frame, tracker, args.json)
    finally:
        bar.close()
        try:
            if logger is not None:
                logger.close()
        finally:  # the bag is closed (its metadata written) even when the Rerun file failed
            if recorder is not None:
                recorder.__exit__(None, None, None)
    end = perf_counter()
    return n, end - t0, end - (t_first or end)


def _recorder(args: argparse.Namespace) -> Any:
    if not args.record:
        return None
    from rgbd_rbf.ros import DetectionRecorder

    return DetectionRecorder(args.record, storage=args.record_storage).__enter__()


def _logger(target: str | None) -> Any:
    if not target:
        return None
    from rgbd_rbf.viewer import RerunLogger

    return RerunLogger(target)


def _bar(args: argparse.Namespace) -> Any:
    from tqdm.auto import tqdm

    return tqdm(desc="frames", unit="frame", disable=not c.progress(args), leave=False)


def _print_frame(watched: Any, tracker: Any, as_json: bool) -> None:
    doc = watched.to_dict(tracker)
    if as_json:
        print(json.dumps(doc), flush=True)
        return
    parts = [
        f"#{o['track']} {c.sets_text(o['labels'])}→{c.sets_text(o['fused_labels'])}"
        for o in doc["objects"]
    ]
    closed = [f"#{o['track']} ({o['views']}×)" for o in doc.get("closed", [])]
    tail = f"; closed {' '.join(closed)}" if closed else ""
    print(f"{doc['name']}: {len(parts)} object(s) " + " ".join(parts) + tail, flush=True)


def _print_summary(
    tracker: Any,
    open_tracks: list[Any],
    n_frames: int,
    seconds: float,
    after_first: float,
    as_json: bool,
) -> None:
    """Print the fps and the tracks still open (closed ones were reported as they closed)."""
    from rgbd_rbf.recognition.tracking import track_summary

    fps = n_frames / seconds if seconds > 0 else 0.0
    steady = (n_frames - 1) / after_first if n_frames > 1 and after_first > 0 else fps
    objects = [track_summary(t, tracker) for t in open_tracks]
    summary = {
        "frames": n_frames,
        "seconds": round(seconds, 3),
        "fps": round(fps, 2),
        "fps_after_first": round(steady, 2),
        "closed_tracks": tracker.n_closed,
    }
    if as_json:
        print(json.dumps({"summary": {**summary, "objects": objects}}))
        return
    closed = f", {tracker.n_closed} closed before" if tracker.n_closed else ""
    print(
        f"{n_frames} frames in {seconds:.2f} s ({fps:.1f} frames/s, {steady:.1f} after the "
        f"first); {len(objects)} object(s) open at the end{closed}"
    )
    for o in objects:
        print(f"  #{o['track']} seen {o['views']}×: {c.sets_text(o['labels'])}", file=sys.stdout)
