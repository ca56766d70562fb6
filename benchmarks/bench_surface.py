"""CPU time per region of the surface cues: the numpy reference against the compiled kernel.

    python benchmarks/bench_surface.py [--repeats 3] [--data ../shared/data] [--json OUT.json]

`rgbd_rbf.features.surface_cues_of_regions` with ``engine="numpy"`` (`surface_cues`, one
region at a time: scipy's ``cKDTree`` for candidates, a stable order by distance, numpy's
batched ``eigh``) and with the default
compiled kernel, on the same regions in the same process: the shipped sample's 88 objects,
and every region `segment_frame` finds on the UW desk_1 frames of ``--data`` (all 49 when
``../shared/data`` is there, else the sample's four). Per set, the minimum over
``--repeats`` passes of the thread CPU time (``time.thread_time``) over all its regions,
divided by their count, and the ratio; compile time is excluded (one untimed pass of each
dtype first). The cues are compared too: the largest difference per cue and how many regions
differ by more than 1e-12 (both pick the same neighbours, ties to the earlier sample; before
the reference did, cKDTree's tree order moved 409 of the 704 desk_1 regions). This is a
benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from rgbd_rbf.datasets import load_sample_manifest, load_samples
from rgbd_rbf.features import SURFACE_CUE_NAMES, surface_cues_of_regions
from rgbd_rbf.geometry import backproject
from rgbd_rbf.io import read_frame
from rgbd_rbf.segmentation import segment_frame

ROOT = Path(__file__).resolve().parents[1]
DESK_SHARED = "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"
DESK_SAMPLE = ROOT / "src/rgbd_rbf/datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"

Regions = tuple[np.ndarray, np.ndarray]  # points (M, 3) sorted by region, starts (n + 1,)


def _batch(regions: list[np.ndarray]) -> Regions:
    starts = np.r_[0, np.cumsum([len(r) for r in regions])].astype(np.int64)
    return np.ascontiguousarray(np.concatenate(regions)), starts


def _sample_objects() -> list[Regions]:
    objects, _ = load_samples(load_sample_manifest())
    return [_batch([np.asarray(o.points, np.float64) for o in objects])]


def _desk_frames(folder: Path) -> list[Regions]:
    """One batch per frame: its regions' float32 points, as a recognizer holds them."""
    frames = []
    for path in sorted(folder.glob("desk_1_*_depth.png")):
        frame = read_frame(path)
        xyz = backproject(frame.depth, frame.intrinsics)
        labels = segment_frame(xyz).labels.ravel()
        order = np.argsort(labels, kind="stable")
        order = order[labels[order] > 0]
        sizes = np.bincount(labels, minlength=labels.max() + 1)[1:]
        starts = np.r_[0, np.cumsum(sizes)].astype(np.int64)
        frames.append((np.ascontiguousarray(xyz.reshape(-1, 3)[order]), starts))
    return frames


def _cpu_per_region(batches: list[Regions], engine: str, repeats: int) -> tuple[float, np.ndarray]:
    best, cues = np.inf, np.empty((0, len(SURFACE_CUE_NAMES)))
    for _ in range(repeats):
        start = time.thread_time()
        cues = np.concatenate([surface_cues_of_regions(p, s, engine=engine) for p, s in batches])
        best = min(best, time.thread_time() - start)
    return best / len(cues), cues


def _compare(name: str, batches: list[Regions], repeats: int) -> dict:
    reference_s, reference = _cpu_per_region(batches, "numpy", repeats)
    kernel_s, cues = _cpu_per_region(batches, "numba", repeats)
    gap = np.nan_to_num(np.abs(cues - reference))  # NaN rows (too few points) are NaN in both
    row = {
        "regions": len(cues),
        "numpy_ms_per_region": round(reference_s * 1e3, 3),
        "kernel_ms_per_region": round(kernel_s * 1e3, 3),
        "ratio": round(reference_s / kernel_s, 2),
        "largest_difference": dict(zip(SURFACE_CUE_NAMES, gap.max(axis=0).tolist(), strict=True)),
        "regions_differing": int((gap.max(axis=1) > 1e-12).sum()),
    }
    print(
        f"{name}: {row['regions']} regions, numpy {row['numpy_ms_per_region']} ms, kernel "
        f"{row['kernel_ms_per_region']} ms per region (x{row['ratio']}); "
        f"{row['regions_differing']} regions differ by more than 1e-12"
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    desk = args.data / DESK_SHARED if (args.data / DESK_SHARED).is_dir() else DESK_SAMPLE
    sets = {"sample_objects": _sample_objects(), "desk_1_regions": _desk_frames(desk)}
    for batches in sets.values():  # untimed: numba compiles each dtype on first use
        surface_cues_of_regions(*batches[0])
    from rgbd_rbf._runtime.kernels import kernels_compiled

    print(f"compiled kernels: {kernels_compiled()}; load average {os.getloadavg()[0]:.2f}")
    where = DESK_SHARED if desk != DESK_SAMPLE else "the shipped sample's desk_1"
    out = {"compiled": kernels_compiled(), "desk_frames": where}
    out |= {name: _compare(name, batches, args.repeats) for name, batches in sets.items()}
    if args.json:
        args.json.write_text(json.dumps(out, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
