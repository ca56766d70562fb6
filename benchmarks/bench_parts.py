"""The part join (a mug's handle, a piece of its inside) chosen by a rule on two rotations.

Run from the repository root: ``nice .venv/bin/python benchmarks/bench_parts.py`` (``--no-pcl``
skips PCL's column). Writes ``benchmarks/bench_parts.json`` (``--json`` elsewhere), rendered
into the docs by ``benchmarks/make_results.py``.

The join (`rgbd_rbf.segmentation.segment_convex`'s ``part_share``, ``part_lift``,
``part_rise``; the tests are the docstring of `rgbd_rbf.segmentation._parts`): a small region
that touches one region only in 3-D, floats above the support and lies within that region's
height joins it. Its constants `REACH`, `MIN_CONTACTS` and `TOP_SLACK` are fixed, not
tuned.

PART RULE (written and committed before any run of it)
------------------------------------------------------
- Data and rotations. The mOSD halves of ``benchmarks/bench_clutter.py`` (H1, H2: every
  scene kind, mixed and complex on both) and the desk_1 frames of UW RGB-D Scenes whose
  annotation holds the coffee mug (``benchmarks/bench_containers.py``): D1 the 14 numbered
  up to 33 (``bench_scenes``' first desk block), D2 the 23 numbered 35 and up. Rotation 1
  tunes on H1 + D1 and reports on H2 + D2; rotation 2 tunes on H2 + D2 and reports on H1 +
  D1. Each rotation segments with its own recorded choices of ``bench_clutter.json``: stages
  1–5 (``rotations``) and the fourth container rule (``containers``); rotation 1's are the
  package defaults.
- Grid (`GRID`): off (``part_share`` 0) first, then ``part_share`` 0.2, 0.35, 0.5 ×
  ``part_lift`` 0.02, 0.03 m × ``part_rise`` 0.005, 0.01 m, in that order (the share
  outermost).
- A grid point is *admissible* when, on every scene kind of the mOSD tuning half, it matches
  at IoU ≥ 0.8 at least as many objects as off (off always is).
- Criterion among the admissible points: the most mOSD tuning objects at IoU ≥ 0.8; then the
  most tuning desk frames with the mug in one region (``bench_containers``' pieces: regions
  with half their pixels in the mug's box and 5 % of the box's valid pixels); then the
  higher mean best IoU on the mOSD tuning half; then the earlier point.
- Outcome: if both rotations choose a point with ``part_share`` > 0, the package default
  becomes rotation 1's choice, and the docs, ``bench_containers``, ``bench_scenes``,
  ``bench_speed`` and the demo follow; otherwise the default stays off and the choices are
  recorded.
- Report, on each rotation's report side, once: objects at IoU ≥ 0.8 per scene kind for the
  depth gap, convexity off, convexity with the choice and PCL LCCP (the rotation's recorded
  parameters), the failure kinds; the desk mug in one region, off and with the choice. The
  five YCB frames of ``bench_containers`` (hand-drawn boxes), off and with each rotation's
  choice: report only, no rotation tunes on them.
- What was seen before the rule was written: a prototype of the join (share 0.35, lift
  0.02, rise 0.005; contacts counted a little differently) on H1 per scene kind (108 → 109
  objects at IoU ≥ 0.8, one cylinder frame better, no kind worse), on all 37 desk mug frames
  (one region in 18 → 26) and on the YCB frames (no piece count moved), with three desk
  overlays; then the package's join at that point on the same frames, with the same counts.
  H2 was not used. So rotation 1's mOSD report side (H2) is unseen; its desk report side
  (D2) and rotation 2's whole report side (H1 + D1) were in view of the design.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_clutter as clutter  # the benchmarks folder, beside this file
import bench_containers as containers

JSON_OUT = Path(__file__).resolve().parent / "bench_parts.json"
#: off first, then share × lift × rise (the share outermost)
GRID = [{"part_share": 0.0}] + [
    {"part_share": share, "part_lift": lift, "part_rise": rise}
    for share in (0.2, 0.35, 0.5)
    for lift in (0.02, 0.03)
    for rise in (0.005, 0.01)
]
#: desk_1 frame numbers of the first desk block of ``bench_scenes`` (D1); D2 the rest
D1_LAST = 33


def _desk_mug_frames(data: Path) -> dict[int, list]:
    """``{1: D1, 2: D2}``: (stem, frame, box) of every desk_1 frame annotated with the mug."""
    folder = data / containers.DESK
    with (folder / "objects_index.csv").open() as fh:
        rows = [r for r in csv.DictReader(fh) if r["category"] == "coffee_mug"]
    halves: dict[int, list] = {1: [], 2: []}
    for row in rows:
        stem = Path(row["file"]).stem
        frame = containers._frame(folder / row["depth_file"], folder / row["file"],
                                  containers.UW_K, None)  # fmt: skip
        box = tuple(int(row[k]) for k in ("top", "bottom", "left", "right"))
        halves[1 if int(stem.rsplit("_", 1)[1]) <= D1_LAST else 2].append((stem, frame, box))
    return halves


def _mug_pieces(frames: list, options: dict) -> dict[str, int]:
    from rgbd_rbf import segment

    out = {}
    for stem, frame, box in frames:
        scene = segment(frame, **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        out[stem] = containers._pieces(scene.labels, box, valid)
    return out


def _rotation_options(recorded: dict, key: str) -> dict:
    """A rotation's stages 1–5 and its container choice, as one dict of options."""
    return {**recorded["rotations"][key]["convexity_options"],
            **recorded["containers"]["rotations"][key]["choice"]}  # fmt: skip


def _stage(tuning: list, desk: list, options: dict) -> dict:
    """The grid on one rotation's tuning side: table, admissible points, the choice."""
    sup_kw, conv_kw = clutter._split(options)
    supports = [clutter._supports(f, sup_kw) for f in tuning]
    rows = []
    for k, point in enumerate(GRID):
        failures: dict[str, int] = {}
        qs = []
        for f, s in zip(tuning, supports, strict=True):
            labels = clutter._convexity(f, s, {**conv_kw, **point})
            qs.append(clutter._quality(labels, f))
            clutter._count_failures(failures, labels, f, qs[-1])
        matched, mean = clutter._score(qs)
        pieces = _mug_pieces(desk, {**options, **point})
        rows.append({
            "point": point, "matched_80": matched, "mean_best_iou": round(mean, 4),
            "per_kind": clutter._kind_counts(qs, tuning),
            "failures": dict(sorted(failures.items())),
            "desk_one_region": sum(n == 1 for n in pieces.values()), "desk_frames": len(pieces),
            "order": k,
        })  # fmt: skip
        print(f"  {point}: {matched} at 0.8, mean IoU {mean:.4f}, per kind "
              f"{rows[-1]['per_kind']}, desk mug one region {rows[-1]['desk_one_region']}/"
              f"{len(pieces)}", flush=True)  # fmt: skip
    off = rows[0]["per_kind"]
    for row in rows:
        row["admissible"] = all(row["per_kind"][kind] >= off[kind] for kind in off)
    best = min((r for r in rows if r["admissible"]),
               key=lambda r: (-r["matched_80"], -r["desk_one_region"], -r["mean_best_iou"],
                              r["order"]))  # fmt: skip
    return {"stage": rows, "choice": best["point"]}


def _report(report: list, desk: list, options: dict, choice: dict, lccp, lccp_params) -> dict:
    """The report side, once: per kind, every method; failure kinds; the desk mug."""
    from rgbd_rbf.segmentation import segment_frame

    sup_kw, conv_kw = clutter._split(options)
    supports = {f.name: clutter._supports(f, sup_kw) for f in report}
    methods = {"convexity-off": {**conv_kw, **GRID[0]}, "convexity": {**conv_kw, **choice}}
    results: dict[str, list] = {"depth-gap": [], **{m: [] for m in methods}}
    failures: dict[str, dict[str, int]] = {}
    for f in report:
        results["depth-gap"].append(clutter._quality(segment_frame(f.xyz).labels, f))
        for method, opts in methods.items():
            labels = clutter._convexity(f, supports[f.name], opts)
            results[method].append(clutter._quality(labels, f))
            clutter._count_failures(failures.setdefault(method, {}), labels, f, results[method][-1])
    if lccp is not None:
        sups = [supports[f.name] for f in report]
        labels = clutter._lccp_run(lccp, report, sups, tuple(lccp_params))[0]
        results["pcl-lccp"] = [clutter._quality(lab, f)
                               for lab, f in zip(labels, report, strict=True)]  # fmt: skip
    per_kind = {
        kind: {m: clutter._summary([q for q, f in zip(qs, report, strict=True)
                                    if kind in ("all", f.category)])
               for m, qs in results.items()}
        for kind in (*clutter.KINDS, "all")
        if any(kind in ("all", f.category) for f in report)
    }  # fmt: skip
    desk_off = _mug_pieces(desk, {**options, **GRID[0]})
    desk_on = _mug_pieces(desk, {**options, **choice})
    return {
        "per_kind": per_kind, "failures": failures,
        "desk_mug": {"frames": len(desk_on),
                     "one_region_off": sum(n == 1 for n in desk_off.values()),
                     "one_region": sum(n == 1 for n in desk_on.values()),
                     "pieces_off": desk_off, "pieces": desk_on},
    }  # fmt: skip


def _ycb(data: Path, options: dict) -> dict:
    """Pieces of the hand-boxed YCB objects and regions per frame (report only)."""
    from rgbd_rbf import segment

    out = {}
    for k in range(1, 6):
        name = f"{k:06d}"
        frame = containers._frame(data / containers.YCB / f"{name}-depth.png",
                                  data / containers.YCB / f"{name}-color.png",
                                  containers.YCB_K, "ycb")  # fmt: skip
        scene = segment(frame, **options)
        valid = np.isfinite(scene.xyz).all(axis=2)
        pieces = {obj: containers._pieces(scene.labels, box, valid)
                  for (frame_name, obj), box in containers.HAND_BOXES.items()
                  if frame_name == name}  # fmt: skip
        out[name] = {"regions": scene.n_regions, "pieces": pieces}
    return out


def main() -> None:
    from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=clutter.DATA)
    parser.add_argument("--no-pcl", action="store_true", help="skip PCL supervoxels + LCCP")
    parser.add_argument("--json", type=Path, default=JSON_OUT, help="where the figures go")
    parser.add_argument("--cpu", type=int, default=0, help="the one core to run on")
    args = parser.parse_args()
    clutter._one_core(args.cpu)
    start = time.perf_counter()
    recorded = json.loads(clutter.JSON_OUT.read_text())
    frames = clutter._frames(args.data / clutter.MOSD)
    halves = {h: [f for f in frames if f.half == h] for h in (1, 2)}
    desk = _desk_mug_frames(args.data)
    print(f"mOSD H1 {len(halves[1])}, H2 {len(halves[2])} frames; desk mug D1 {len(desk[1])}, "
          f"D2 {len(desk[2])} frames", flush=True)  # fmt: skip
    record: dict = {"grid": GRID, "load_average_start": round(os.getloadavg()[0], 1),
                    "rotations": {}}  # fmt: skip
    use_pcl = not args.no_pcl and pcl_lccp_available()
    with tempfile.TemporaryDirectory() as tmp:
        lccp = LccpHarness(clutter.HARNESS, Path(tmp)) if use_pcl else None
        for key, (tune, report) in {"1": (1, 2), "2": (2, 1)}.items():
            t0 = time.perf_counter()
            options = _rotation_options(recorded, key)
            print(f"rotation {key}: tuning on H{tune} + D{tune}", flush=True)
            entry = _stage(halves[tune], desk[tune], options)
            lccp_params = recorded["rotations"][key].get("lccp_params")
            entry["report"] = _report(halves[report], desk[report], options, entry["choice"],
                                      lccp if lccp_params else None, lccp_params)  # fmt: skip
            entry["options"] = options
            entry["seconds"] = round(time.perf_counter() - t0, 1)
            record["rotations"][key] = entry
            _print_report(key, entry)
    both = all(record["rotations"][k]["choice"]["part_share"] > 0 for k in ("1", "2"))
    record["both_on"] = both
    record["ycb"] = {"off": _ycb(args.data, GRID[0]),
                     **{f"rotation {k}": _ycb(args.data, {**record["rotations"][k]["options"],
                                                          **record["rotations"][k]["choice"]})
                        for k in ("1", "2")}}  # fmt: skip
    record["seconds"] = round(time.perf_counter() - start, 1)
    args.json.write_text(json.dumps(record, indent=1, default=clutter._plain) + "\n")
    outcome = "becomes rotation 1's choice" if both else "stays off"
    print(f"\nthe join on both rotations: {both}; the package default {outcome}")
    print(f"figures written to {args.json}")


def _print_report(key: str, entry: dict) -> None:
    print(f"\nrotation {key}: chose {entry['choice']} ({entry['seconds']} s); report side, "
          "objects at IoU ≥ 0.8:")  # fmt: skip
    for kind, methods in entry["report"]["per_kind"].items():
        cells = ", ".join(f"{m} {s['matched_80']}/{s['objects']}" for m, s in methods.items())
        print(f"  {kind}: {cells}", flush=True)
    mug = entry["report"]["desk_mug"]
    print(f"  desk mug one region: {mug['one_region_off']} off, {mug['one_region']} with the "
          f"choice, of {mug['frames']}", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
