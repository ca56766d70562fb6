"""Containers and multi-part objects under the default segmentation: the desk mug, YCB frames.

    python benchmarks/bench_containers.py [--data ../shared/data] [--figures docs/figures]

Writes ``benchmarks/bench_containers.json`` and the overlays ``docs/figures/segment_*.png``
(320 × 240, every region tinted, the supports striped) that ``docs/segmentation.md`` shows.

- UW RGB-D Scenes desk_1: every frame whose annotation holds the coffee mug (37 frames; the
  annotation is a bounding box). The mug's *pieces* are the regions (default
  `rgbd_rbf.segment`, 200-pixel minimum) with at least half their pixels inside its box and
  at least 5 % of the box's valid pixels: one piece = the mug is one region. Regions of
  other objects reaching into the box count too when they fill half their pixels there, so
  a count above one is read on the overlay before it is called a split.
- YCB (PoseCNN demo) 000001–000005: no annotation ships, so the containers and multi-part
  objects have boxes drawn by hand on the colour images (`HAND_BOXES`, rows and columns of
  the 640 × 480 frame), and are counted the same way. The overlays are described in
  ``docs/segmentation.md``.

Nothing here is tuned: it runs the package defaults, whose container join (a container's
inside seen over its near rim joins its outside) is the choice of the fourth container rule
of ``benchmarks/bench_clutter.py``. It is a benchmark, not a test. Beside the defaults it
counts the same pieces with the join off (`JOIN_OFF`), and draws the desk overlay with it
off too (``segment_desk_1_25_off.png``).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
JSON_OUT = Path(__file__).resolve().parent / "bench_containers.json"
FIGURES = ROOT / "docs" / "figures"
DESK = Path("uw-rgbd-scenes-v1-desk1-cv2015")
YCB = Path("posecnn-demo-ycb-objects")
#: (frame, object): (top, bottom, left, right) pixels, drawn by hand on the colour images
HAND_BOXES = {
    ("000001", "drill"): (120, 370, 40, 270),
    ("000002", "mug"): (10, 130, 495, 590),
    ("000003", "bowl"): (190, 410, 325, 540),
    ("000004", "pitcher"): (70, 360, 235, 455),
    ("000005", "drill"): (195, 420, 255, 490),
}
UW_K = (570.3, 570.3, 319.0, 239.0)
YCB_K = (1066.778, 1067.487, 312.9869, 241.3109)
#: the desk frame of the package's demo, drawn as the desk overlay
DEMO_DESK_FRAME = "desk_1_25"
#: the defaults with the container join off, shown beside them
JOIN_OFF = {"container_depth": 0.0}


def _pieces(labels: np.ndarray, box: tuple[int, int, int, int], valid: np.ndarray) -> int:
    """Regions with half their pixels in the box and 5 % of the box's valid pixels."""
    top, bottom, left, right = box
    inside = np.zeros(labels.shape, bool)
    inside[top:bottom, left:right] = True
    total = np.bincount(labels.ravel())
    within = np.bincount(labels[inside], minlength=total.size)
    area = np.count_nonzero(valid[inside])
    ids = np.arange(total.size)
    ok = (ids > 0) & (2 * within >= total) & (within >= 0.05 * max(area, 1))
    return int(np.count_nonzero(ok))


def _frame(depth: Path, color: Path, k: tuple[float, ...], encoding: str | None):
    from rgbd_rbf import CameraIntrinsics, read_rgbd

    cam = CameraIntrinsics(*k, 640, 480)
    extra = {} if encoding is None else {"depth_encoding": encoding}
    return read_rgbd(depth, color, intrinsics=cam, **extra)


def _overlay(scene, path: Path) -> None:
    from PIL import Image

    from rgbd_rbf.plots import overlay_regions

    image = overlay_regions(scene.rgb, scene.labels, planes=[p.mask for p in scene.planes])
    small = Image.fromarray(image).resize((320, 240), Image.Resampling.BILINEAR)
    # 64 colours: a small file for the docs, the regions still told apart
    small.convert("P", palette=Image.Palette.ADAPTIVE, colors=64).save(path, optimize=True)


def _desk(data: Path, figures: Path, options: dict, suffix: str) -> dict:
    from rgbd_rbf import segment

    folder = data / DESK
    with (folder / "objects_index.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["category"] == "coffee_mug"]
    counts = {}
    for row in rows:
        frame = _frame(folder / row["depth_file"], folder / row["file"], UW_K, None)
        scene = segment(frame, **options)
        box = tuple(int(row[k]) for k in ("top", "bottom", "left", "right"))
        valid = np.isfinite(scene.xyz).all(axis=2)
        counts[Path(row["file"]).stem] = _pieces(scene.labels, box, valid)  # type: ignore[arg-type]
        if Path(row["file"]).stem == DEMO_DESK_FRAME:
            _overlay(scene, figures / f"segment_desk_1_25{suffix}.png")
    one = sum(n == 1 for n in counts.values())
    print(f"desk_1 mug {options}: one region in {one} of {len(counts)} frames; pieces {counts}")
    return {"frames": len(counts), "one_region": one, "pieces": counts}


def _ycb(data: Path, figures: Path | None, options: dict) -> dict:
    from rgbd_rbf import segment

    out = {}
    for k in range(1, 6):
        name = f"{k:06d}"
        frame = _frame(data / YCB / f"{name}-depth.png", data / YCB / f"{name}-color.png",
                       YCB_K, "ycb")  # fmt: skip
        scene = segment(frame, **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        pieces = {
            obj: _pieces(scene.labels, box, valid)
            for (frame_name, obj), box in HAND_BOXES.items()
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
