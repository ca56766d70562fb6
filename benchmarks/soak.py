"""Soak test of ``recognize``: a long stream of real frames with sensor-like noise and dropouts.

    python benchmarks/soak.py --frames 100000 --source shared      # the documented long run
    python benchmarks/soak.py --frames 200 --source tests          # what CI runs (a test)

Real frames are replayed in a loop (``--source shared``: the mOSD learn/test organized PCDs
with colour and the UW desk_1 / YCB RGB-D frames in ``../shared/data``; ``--source tests``: the
two 640×480 depth frames shipped in ``tests/data/images``). Every frame is perturbed the way a
Kinect-class sensor misbehaves (Khoshelham & Elberink 2012): depth noise with σ = 1.4 mm · z²
(z in metres) along the viewing ray, 0–10 % of pixels dropped, 0–4 rectangular NaN holes (up
to a quarter of the image, as glare or absorbing surfaces give), and now and then an empty
frame (every pixel NaN) or a frame with a handful of valid pixels.

Reported: frames run, documented errors (``rgbd_rbf.errors``; anything else stops the run),
p50 / p99 / max per-frame seconds, resident set after warm-up and at the end (from
``/proc/self/statm``), its growth, and the median time of the first and last tenth (slowdown).
The model is an ``RBFSetClassifier`` trained on the signatures of the real UW crops in
``tests/data/uw`` (the soak is about stability and speed, not accuracy).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data"


def rss_bytes() -> int:
    """Resident set size of this process, bytes (Linux ``/proc/self/statm``)."""
    with open("/proc/self/statm") as handle:
        return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def train_model():
    """An RBFSetClassifier fitted on the signatures of the shipped real UW crops."""
    from rgbd_rbf import RBFSetClassifier
    from rgbd_rbf.features import compute_signature
    from rgbd_rbf.io import read_uw_crop

    xs, ys = [], []
    for crop_path in sorted((REPO / "tests/data/uw").glob("*_crop.png")):
        crop = read_uw_crop(crop_path, mask="optional")
        xs.append(compute_signature(crop.points, crop.colors))
        ys.append(crop_path.name.split("_")[0])
    return RBFSetClassifier().fit(np.array(xs), np.array(ys))


def load_frames(source: str) -> list[Any]:
    """The real frames to replay: RGBDFrame or organized PointCloud objects."""
    from rgbd_rbf.io import KINECT_V1, read_intrinsics, read_pcd, read_rgbd

    images = REPO / "tests/data/images"
    frames = [
        read_rgbd(images / "frame_20121214T142255.814212_depth.tiff", intrinsics=KINECT_V1),
        read_rgbd(images / "000002-depth.png", depth_encoding="ycb",
                  intrinsics=read_intrinsics(images / "camera_LOV.json")),
    ]  # fmt: skip
    if source == "shared":
        mosd = sorted((SHARED / "osd-mosd-pcl").glob("*/*.pcd"))
        frames += [read_pcd(p) for p in mosd[:: max(len(mosd) // 12, 1)]]
        ycb = SHARED / "posecnn-demo-ycb-objects"
        cam = read_intrinsics(images / "camera_LOV.json")
        for i in range(1, 6):
            frames.append(read_rgbd(ycb / f"{i:06d}-depth.png", ycb / f"{i:06d}-color.png",
                                    intrinsics=cam, depth_encoding="ycb"))  # fmt: skip
    return frames


def crop(frame: Any, height: int, width: int) -> Any:
    """The centre ``height × width`` of a frame (intrinsics shifted), for short CI runs."""
    from rgbd_rbf.io import CameraIntrinsics, PointCloud, RGBDFrame

    h, w = frame.depth.shape if isinstance(frame, RGBDFrame) else frame.xyz.shape[:2]
    r0, c0 = (h - height) // 2, (w - width) // 2
    box = (slice(r0, r0 + height), slice(c0, c0 + width))
    if isinstance(frame, PointCloud):
        return PointCloud(frame.xyz[box], None if frame.rgb is None else frame.rgb[box])
    cam = frame.intrinsics
    shifted = CameraIntrinsics(cam.fx, cam.fy, cam.cx - c0, cam.cy - r0, width, height)
    color = None if frame.color is None else frame.color[box]
    return RGBDFrame(frame.depth[box], color, shifted)


def _holes(shape: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """Pixel dropouts and rectangular holes, True = no reading."""
    h, w = shape
    drop = rng.random(shape) < rng.uniform(0, 0.1)
    for _ in range(int(rng.integers(0, 5))):
        dh, dw = int(rng.integers(1, h // 2)), int(rng.integers(1, w // 2))
        r, c = int(rng.integers(0, h - dh)), int(rng.integers(0, w - dw))
        drop[r : r + dh, c : c + dw] = True
    event = rng.random()
    if event < 0.01:
        drop[:] = True  # the sensor returned nothing
    elif event < 0.02:
        keep = rng.integers(0, h * w, 5)
        drop[:] = True
        drop.flat[keep] = False  # a handful of valid pixels
    return drop


def perturb(frame: Any, rng: np.random.Generator) -> Any:
    """A noisy copy of ``frame`` (depth noise along the ray, dropouts, holes)."""
    from rgbd_rbf.io import PointCloud, RGBDFrame

    if isinstance(frame, RGBDFrame):
        z = frame.depth
        noisy = (z + rng.normal(size=z.shape) * 0.0014 * z * z).astype(np.float32)
        noisy[_holes(z.shape, rng)] = np.nan
        return RGBDFrame(noisy, frame.color, frame.intrinsics)
    xyz = frame.xyz
    z = xyz[..., 2]
    ratio = 1.0 + rng.normal(size=z.shape) * 0.0014 * z  # (z + n) / z with σ(n) = 1.4 mm z²
    noisy = (xyz * ratio[..., None]).astype(np.float32)
    noisy[_holes(z.shape, rng)] = np.nan
    return PointCloud(noisy, frame.rgb)


def run(
    frames: list[Any],
    model: Any,
    n_frames: int,
    seed: int = 0,
    progress: int = 0,
    report: Any = None,
) -> dict[str, Any]:
    """Recognize ``n_frames`` perturbed frames; return the figures (see the module docstring).

    Every ``progress`` frames, the figures so far are printed (and passed to ``report``).
    """
    from rgbd_rbf import recognize
    from rgbd_rbf.errors import RGBDRBFError

    rng = np.random.default_rng(seed)
    warmup = min(max(n_frames // 20, 20), n_frames // 2)
    times = np.empty(n_frames)
    state: dict[str, Any] = {"errors": {}, "objects": 0, "rss_warm": rss_bytes()}
    state["rss_peak"] = state["rss_warm"]
    for i in range(n_frames):
        frame = perturb(frames[i % len(frames)], rng)
        start = time.perf_counter()
        try:
            state["objects"] += len(recognize(frame, model))
        except RGBDRBFError as err:  # documented refusals are counted; anything else stops
            name = type(err).__name__
            state["errors"][name] = state["errors"].get(name, 0) + 1
        times[i] = time.perf_counter() - start
        if i + 1 == warmup:
            state["rss_warm"] = rss_bytes()
        if i >= warmup and i % 50 == 0:
            state["rss_peak"] = max(state["rss_peak"], rss_bytes())
        if progress and (i + 1) % progress == 0 and i + 1 > warmup:
            partial = _figures(times[: i + 1], warmup, state)
            print(json.dumps(partial), file=sys.stderr, flush=True)
            if report is not None:
                report(partial)
    return _figures(times, warmup, state)


def _figures(times: np.ndarray, warmup: int, state: dict[str, Any]) -> dict[str, Any]:
    rss_end = rss_bytes()
    rss_warm, rss_peak = state["rss_warm"], max(state["rss_peak"], rss_end)
    after = times[warmup:]
    tenth = max(len(after) // 10, 1)
    return {
        "frames": len(times), "warmup_frames": warmup, "objects": state["objects"],
        "errors": dict(state["errors"]),
        "p50_s": float(np.percentile(after, 50)), "p99_s": float(np.percentile(after, 99)),
        "max_s": float(after.max()),
        "first_tenth_p50_s": float(np.median(after[:tenth])),
        "last_tenth_p50_s": float(np.median(after[-tenth:])),
        "rss_after_warmup_mb": rss_warm / 2**20, "rss_end_mb": rss_end / 2**20,
        "rss_peak_mb": rss_peak / 2**20,
        "rss_growth_mb": (rss_end - rss_warm) / 2**20,
        "rss_growth_pct": 100.0 * (rss_end - rss_warm) / rss_warm,
    }  # fmt: skip


def main() -> None:
    """Command line: see the module docstring."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--source", choices=["shared", "tests"], default="shared")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--progress", type=int, default=2000, help="report every N frames")
    args = parser.parse_args()
    frames = load_frames(args.source)
    model = train_model()
    print(f"{len(frames)} real frames, {args.frames} to run", file=sys.stderr, flush=True)

    def save(stats: dict[str, Any]) -> None:
        if args.json:
            args.json.write_text(json.dumps(stats, indent=2) + "\n")

    stats = run(frames, model, args.frames, args.seed, progress=args.progress, report=save)
    save(stats)
    print(json.dumps(stats, indent=2))


if __name__ == "__main__":
    main()
