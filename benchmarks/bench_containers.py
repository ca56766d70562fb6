"""Containers and multi-part objects under the default segmentation: the desk mug, YCB frames.

    python benchmarks/bench_containers.py [--data ../shared/data] [--figures docs/figures]

Writes ``benchmarks/bench_containers.json`` and the overlays ``docs/figures/segment_*.png``
(320 × 240, every region tinted, the supports striped) that ``docs/segmentation.md`` shows.

- UW RGB-D Scenes desk_1: every frame whose annotation holds the coffee mug (37 frames; the
  annotation is a bounding box). The mug's *pieces* are the regions (default
  `rgbd_rbf.segment`, 200-pixel minimum) counted by
  `rgbd_rbf.evaluation.containers.pieces_in_box`: at least half their pixels inside its box
  and at least 5 % of the box's valid pixels; one piece = the mug is one region.
- YCB (PoseCNN demo) 000001–000005: no annotation ships, so the containers and multi-part
  objects have boxes drawn by hand on the colour images
  (`rgbd_rbf.evaluation.containers.YCB_HAND_BOXES`), and are counted the same way. The
  overlays are described in ``docs/segmentation.md``.

Nothing here is tuned: it runs the package defaults, whose container join (a container's
inside seen over its near rim joins its outside) is the choice of the fourth container rule
of ``benchmarks/bench_clutter.py`` and whose part join (a small part floating within the one
region it touches joins it: a handle) the choice of its part rule (``--parts``). It is a
benchmark, not a test. Beside the defaults it counts the same pieces with both joins off
(`JOIN_OFF`), and draws the desk overlay with them off too (``segment_desk_1_25_off.png``).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
JSON_OUT = Path(__file__).resolve().parent / "bench_containers.json"
FIGURES = ROOT / "docs" / "figures"
#: the desk frame of the package's demo, drawn as the desk overlay
DEMO_DESK_FRAME = "desk_1_25"
#: the defaults with the container and part joins off, shown beside them
JOIN_OFF = {"container_depth": 0.0, "part_share": 0.0}


def _overlay(scene, path: Path) -> None:
    from PIL import Image

    from rgbd_rbf.plots import overlay_regions

    image = overlay_regions(scene.rgb, scene.labels, planes=[p.mask for p in scene.planes])
    small = Image.fromarray(image).resize((320, 240), Image.Resampling.BILINEAR)
    # 64 colours: a small file for the docs, the regions still told apart
    small.convert("P", palette=Image.Palette.ADAPTIVE, colors=64).save(path, optimize=True)


def _desk(data: Path, figures: Path, options: dict, suffix: str) -> dict:
    from rgbd_rbf import segment
    from rgbd_rbf.evaluation.containers import desk_mug_frames, pieces_in_box

    counts = {}
    for name, frame, box in desk_mug_frames(data):
        scene = segment(frame, **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        counts[name] = pieces_in_box(scene.labels, box, valid)
        if name == DEMO_DESK_FRAME:
            _overlay(scene, figures / f"segment_desk_1_25{suffix}.png")
    one = sum(n == 1 for n in counts.values())
    print(f"desk_1 mug {options}: one region in {one} of {len(counts)} frames; pieces {counts}")
    return {"frames": len(counts), "one_region": one, "pieces": counts}


def _ycb(data: Path, figures: Path | None, options: dict) -> dict:
    from rgbd_rbf import segment
    from rgbd_rbf.evaluation.containers import YCB_HAND_BOXES, pieces_in_box, ycb_frame

    out = {}
    for k in range(1, 6):
        name = f"{k:06d}"
        scene = segment(ycb_frame(data, name), **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        pieces = {
            obj: pieces_in_box(scene.labels, box, valid)
            for (frame_name, obj), box in YCB_HAND_BOXES.items()
            if frame_name == name
        }
        if figures is not None:
            _overlay(scene, figures / f"segment_ycb_{name}.png")
        out[name] = {"regions": scene.n_regions, "planes": len(scene.planes), "pieces": pieces}
        print(f"YCB {name}: {scene.n_regions} regions, {len(scene.planes)} supports, {pieces}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    parser.add_argument("--figures", type=Path, default=FIGURES, help="where the PNGs go")
    parser.add_argument("--json", type=Path, default=JSON_OUT, help="where the figures go")
    args = parser.parse_args()
    args.figures.mkdir(parents=True, exist_ok=True)
    result = {
        "desk_mug": _desk(args.data, args.figures, {}, ""),
        "ycb": _ycb(args.data, args.figures, {}),
        "join_off": JOIN_OFF,
        "desk_mug_off": _desk(args.data, args.figures, JOIN_OFF, "_off"),
        "ycb_off": _ycb(args.data, None, JOIN_OFF),
    }
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"figures written to {args.json} and {args.figures}")


if __name__ == "__main__":
    main()
