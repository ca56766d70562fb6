"""``segment`` and ``classify``: frames and objects in, regions and label sets out."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from . import _common as c
from ._paths import Output, PathRoles


def register(sub: Any) -> None:
    """Add the ``segment`` and ``classify`` subcommands."""
    p = sub.add_parser("segment", help="segment frames into regions")
    p.add_argument("frames", nargs="+", metavar="FRAME")
    p.add_argument(
        "-o", "--output", required=True, metavar="DIR",
        help="folder of the outputs, per frame <name>.labels.png, .regions.json and "
        ".overlay.png (replaced when they exist)",
    )  # fmt: skip
    c.add_frame_options(p)
    p.set_defaults(
        func=cmd_segment,
        paths=PathRoles(inputs=("frames", "color", "intrinsics"), outputs=_segment_outputs),
    )

    p = sub.add_parser("classify", help="label sets of objects or of the regions of frames")
    p.add_argument("model", metavar="MODEL")
    p.add_argument("inputs", nargs="+", metavar="INPUT")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    p.add_argument("--paper-features", action="store_true", help=argparse.SUPPRESS)
    c.add_frame_options(p)
    c.add_background_option(p)
    p.set_defaults(  # reads its model without sklearn
        func=cmd_classify,
        predict_only=True,
        paths=PathRoles(inputs=("model", "inputs", "color", "intrinsics")),
    )


def _segment_outputs(args: argparse.Namespace) -> list[Output]:
    """Return the folder and the three files of every frame (`rgbd_rbf.cli._paths`)."""
    out = Path(args.output)
    files = [
        Output(f, "-o/--output", source=name)
        for name in args.frames
        for f in c.scene_files(c.scene_stem(Path(name), out))
    ]
    return [Output(out, "-o/--output", "dir"), *files]


def cmd_segment(args: argparse.Namespace) -> int:
    """``segment FRAME... -o DIR``: label image, regions JSON and overlay per frame."""
    from rgbd_rbf.recognition.pipeline import segment

    out = Path(args.output)
    for name in args.frames:
        path = Path(name)
        with c.about(path):
            scene = segment(_read_frame(path, args), **c.segment_options(args))
        for written in c.write_scene(scene, c.scene_stem(path, out)):
            print(written)
    return 0


def _read_frame(path: Path, args: argparse.Namespace) -> Any:
    """`rgbd_rbf.io.read_frame` with ``--color``, ``--intrinsics`` and ``--depth-encoding``."""
    from rgbd_rbf.io import read_frame

    return read_frame(path, args.color, args.intrinsics, depth_encoding=args.depth_encoding)


def cmd_classify(args: argparse.Namespace) -> int:
    """``classify MODEL INPUT...``: objects directly, frames segmented first."""
    model = c.trained_model(args, args.model)  # with the signature settings it records
    c.segment_options(args)  # a bad --background-rule fails before the first input
    results = []
    for name in args.inputs:
        path = Path(name)
        with c.about(path):
            results.append(_classify_one(model, path, args))
    _print_classified(results, args.json)
    return 0


def _classify_one(model: Any, path: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Classify one object file directly, or segment one frame and classify its regions.

    ``model`` is a `TrainedModel`: its signature settings (cleaning included) apply.
    """
    import numpy as np

    from rgbd_rbf.recognition.pipeline import recognize

    obj = c.object_points(path, clean=model.settings.clean)
    if obj is not None:
        sig = model.signature(*obj)[None, :]
        labels = [str(k) for k in np.asarray(model.classes_)[model.predict_set(sig)[0]]]
        return {"input": str(path), "kind": "object", "labels": labels}
    frame = _read_frame(path, args)
    found = recognize(frame, model, **c.segment_options(args))
    return {"input": str(path), "kind": "frame", "objects": [o.to_dict() for o in found]}


def _print_classified(results: list[dict[str, Any]], as_json: bool) -> None:
    if as_json:
        print(json.dumps({"results": results}))
        return
    for r in results:
        if r["kind"] == "object":
            print(f"{r['input']}: {c.sets_text(r['labels'])}")
            continue
        print(f"{r['input']}: {len(r['objects'])} region(s)")
        for o in r["objects"]:
            print(f"  {c.region_text(o)}")
