"""``stream``: recognize a sequence of frame files with reused buffers and plane, timed."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from rgbd_rbf.errors import InputError

from . import _common as c
from ._paths import PathRoles


def register(sub: Any) -> None:
    """Add the ``stream`` subcommand."""
    p = sub.add_parser(
        "stream",
        help="recognize a sequence of PCD/PLY frames; per-frame sets, per-stage timing summary",
    )
    p.add_argument("model", metavar="MODEL")
    p.add_argument("frames", nargs="+", metavar="FRAME", help=".pcd or .ply frames, in order")
    p.add_argument("--json", action="store_true", help="one JSON line per frame on stdout")
    p.add_argument("--paper-features", action="store_true", help=argparse.SUPPRESS)
    c.add_region_options(p)
    c.add_background_option(p)
    p.set_defaults(  # reads its model without sklearn
        func=cmd_stream, predict_only=True, paths=PathRoles(inputs=("model", "frames"))
    )


def cmd_stream(args: argparse.Namespace) -> int:
    """``stream MODEL FRAME...``: label sets per frame, then the timing summary on stderr."""
    from rgbd_rbf.recognition.stream import StreamStats, run_stream

    model = c.trained_model(args, args.model)  # with the signature settings it records
    stats = StreamStats()
    frames = [Path(f) for f in args.frames]
    results = run_stream(
        frames, model, progress=c.progress(args), stats=stats, **c.segment_options(args)
    )
    _print_results(results, frames, args.json)
    if not c.progress(args):  # run_stream printed it already with a progress bar
        print(stats.summary(), file=sys.stderr)
    return 0


def _print_results(results: Any, frames: list[Path], as_json: bool) -> None:
    """Print each frame's result; an input error names the frame it is about."""
    done = 0
    try:
        for result in results:
            _print_frame(result, as_json)
            done += 1
    except InputError as err:  # name the frame it is about, as c.about does
        with c.about(frames[min(done, len(frames) - 1)]):
            raise err from err.__cause__


def _print_frame(result: Any, as_json: bool) -> None:
    objects = [o.to_dict() for o in result.objects]
    if as_json:
        print(json.dumps({"input": result.source, "objects": objects}))
        return
    print(f"{result.source}: {len(objects)} region(s)")
    for o in objects:
        print(f"  {c.region_text(o)}")
