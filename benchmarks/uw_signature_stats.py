"""Signature statistics on every UW RGB-D Object turntable view (apple, ball, bowl, banana).

Not a test: it reads all 1,906 views of ``../shared/data/uw-rgbd-object-cv2015`` and prints

1. per category, the median and the 5–95 % range of each of the 12 signature entries (paper
   units: mm, mm²; Cartesian HSV colour), without and with ``clean_object_points``;
2. the hue problem: per apple video, the mean hue in degrees (``colour="degrees"``, circular
   mean per view) against the Cartesian components (s·cos h, s·sin h) of the default signature.

Usage: ``python benchmarks/uw_signature_stats.py [DATA_ROOT]``
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from rgbd_rbf.features import SIGNATURE_NAMES, cleaned_points, compute_signature
from rgbd_rbf.io.uw import read_uw_crop

DEFAULT_ROOT = Path(__file__).resolve().parents[2] / "shared" / "data" / "uw-rgbd-object-cv2015"


def view_signatures(path: Path) -> dict[str, np.ndarray] | None:
    """Raw and cleaned signatures (paper units) and the degrees-form colour of one view."""
    crop = read_uw_crop(path, mask="optional")
    if not crop.mask_from_file:
        return None  # apple_1_1_22: no mask, the object is not separated from the table
    raw = compute_signature(crop.points, crop.colors, units="paper")
    points, colours = cleaned_points(crop.organized_points, crop.color, crop.mask)
    clean = compute_signature(points, colours, units="paper")
    degrees = compute_signature(points, colours, units="paper", colour="degrees")
    return {"raw": raw, "clean": clean, "degrees": degrees}


def collect(root: Path) -> tuple[dict, dict, int]:
    """Signatures per category and per (category, video); count of skipped views."""
    by_cat: dict = defaultdict(lambda: defaultdict(list))
    by_video: dict = defaultdict(lambda: defaultdict(list))
    skipped = 0
    for path in sorted((root / "rgbd-dataset").rglob("*_crop.png")):
        sigs = view_signatures(path)
        if sigs is None:
            skipped += 1
            continue
        category, _, video = path.name.split("_")[:3]
        for kind, sig in sigs.items():
            by_cat[category][kind].append(sig)
            by_video[(category, video)][kind].append(sig)
    return by_cat, by_video, skipped


def print_category_table(category: str, kinds: dict) -> None:
    """Median [5 %, 95 %] of every entry, raw vs cleaned."""
    raw, clean = np.array(kinds["raw"]), np.array(kinds["clean"])
    print(f"\n## {category}: {len(raw)} views (paper units: mm, mm²; colour Cartesian HSV)")
    print("| entry | raw median [5 %, 95 %] | cleaned median [5 %, 95 %] |\n|---|---|---|")
    for k, name in enumerate(SIGNATURE_NAMES):
        cells = [_spread(a[:, k]) for a in (raw, clean)]
        print(f"| {name} | {cells[0]} | {cells[1]} |")


def _spread(values: np.ndarray) -> str:
    p5, p50, p95 = np.percentile(values, [5, 50, 95])
    return f"{_fmt(p50)} [{_fmt(p5)}, {_fmt(p95)}]"


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def print_hue_table(by_video: dict) -> None:
    """Apple per video: circular mean hue in degrees vs the Cartesian colour components."""
    print("\n## apple: mean hue per view (cleaned), per turntable video")
    print(
        "| video | views | hue ° median [5 %, 95 %] | views with hue > 180° | "
        "s·cos h median [5, 95] | s·sin h median [5, 95] | v median [5, 95] |"
    )
    print("|---|---|---|---|---|---|---|")
    for (category, video), kinds in sorted(by_video.items()):
        if category != "apple":
            continue
        hue = np.array(kinds["degrees"])[:, 6]
        cart = np.array(kinds["clean"])[:, 6:9]
        cols = " | ".join(_spread(cart[:, j]) for j in range(3))
        print(f"| {video} | {len(hue)} | {_spread(hue)} | {np.mean(hue > 180):.0%} | {cols} |")


def main(argv: list[str]) -> None:
    root = Path(argv[1]) if len(argv) > 1 else DEFAULT_ROOT
    by_cat, by_video, skipped = collect(root)
    n_views = sum(len(k["raw"]) for k in by_cat.values())
    print(f"# UW signature statistics: {n_views} views read, {skipped} skipped (no mask file)")
    for category in sorted(by_cat):
        print_category_table(category, by_cat[category])
    print_hue_table(by_video)


if __name__ == "__main__":
    main(sys.argv)
