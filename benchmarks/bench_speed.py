"""Speed of the whole frame against a single-pass C program and PCL LCCP, timed in one run.

Run from the repository root: ``python benchmarks/bench_speed.py [--quick]`` (writes
``benchmarks/bench_speed.json``; ``--output`` elsewhere). A C compiler is needed; PCL
(``libpcl-dev``) for the LCCP column, which is left out without it.

One core: the process and the programs it starts are pinned to CPU 0 (``sched_setaffinity``,
inherited), with one thread in numba, OpenMP and the BLAS. Every frame is given as a depth
image with its camera (a PCD's z channel with the Kinect model), so all programs start from the
same depth and back-project it themselves.

- **C single pass** (``benchmarks/single_pass/single_pass.c``, built here with ``cc -O2``, no
  ``-ffast-math``): back-projection, 4-connected components joined under a 1 cm gap, regions of
  ≥ 200 pixels, per region its centroid, principal axes and box extents. Its labels are checked
  equal to `rgbd_rbf.segmentation.segment_points` on the same points (the same job).
- **ours**: `FrameRecognizer` (depth → classified regions, a fresh support fit every frame) in
  the default (convexity) mode and in ``mode="depth-gap"``; per stage from its ``timings``.
- **PCL LCCP** (``benchmarks/pcl_lccp/lccp_harness.cpp``): supervoxels + LCCP at the clutter
  benchmark's chosen point, on the points our supports leave; beside it our convexity regions
  (`segment_convex`) on the same points, and our whole segmentation (supports + regions).

Clock: process CPU time (the time a loaded machine keeps us waiting does not count), the
median over ``rounds × repeats`` calls; the rounds alternate C and ours, so both see the same
load. Ratios: our median over the baseline's median on the same frame, in the same run (LCCP:
the harness's minimum over its repeats, which favours LCCP). Stages of the default mode: each
called alone through the public API, CPU medians (back-projection, supports, regions,
signatures, classification: standalone calls, so they need not add up to the whole call);
``FrameRecognizer.timings`` (wall clock) are kept beside them. Segmentation = supports
+ regions. The model is an `RBFSetClassifier` trained on the shipped sample (the demo's).

JSON (``bench_speed.json``): ``load_before``/``load_after`` (load averages), ``repeats``,
``rounds``, ``frames``: per frame ``c_single_pass_ms``, ``c_labels_equal_depth_gap``,
``default`` and ``depth_gap`` (``cpu_ms`` min/median, ``over_c``, ``regions``,
``stages_wall_ms``; ``default.stages_cpu_ms``), ``segmentation_cpu_ms``, ``lccp_cpu_ms``,
``regions_over_lccp``, ``segmentation_over_lccp``; ``targets``: each target, its value on the
PCL scene and on the worst frame, and whether it is met on the PCL scene.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: ``../shared/data`` beside the checkout (or beside the folder holding a worktree)
DATA = next(
    (d / "shared" / "data" for d in ROOT.parents if (d / "shared" / "data").is_dir()),
    ROOT.parent / "shared" / "data",
)
SINGLE_PASS = Path(__file__).resolve().parent / "single_pass" / "single_pass.c"
HARNESS = Path(__file__).resolve().parent / "pcl_lccp" / "lccp_harness.cpp"
PCL_INCLUDE = Path("/usr/include/pcl-1.13")
#: The clutter benchmark's chosen supervoxel + LCCP point (``bench_clutter.LCCP_CHOSEN``).
LCCP_POINT = (0.0075, 0.02, 0.0, 1.0, 4.0, 20.0, 0.1, 0, 0, 1)
MAX_GAP, MIN_SIZE = 0.01, 200
MOSD = ["learn0", "learn10", "test0", "test33", "test40", "test44", "test60"]
#: The PCL Kinect scene: the targets are stated on it.
PCL_SCENE = "pcl-kinect"
#: the targets: default recognize ≤ 3× the C single pass; segmentation ≤ 0.33× LCCP
TARGETS = {"default_over_c": 3.0, "segmentation_over_lccp": 0.33}


def _one_core() -> None:
    """One thread everywhere, on CPU 0 (before numpy is imported; children inherit it)."""
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})


def _frames(data: Path, quick: bool) -> dict:
    """name → depth `Frame` (with colour and camera): the PCL scene, mOSD, the desk, YCB."""
    from rgbd_rbf.datasets import sample_path
    from rgbd_rbf.io import KINECT_V1, CameraIntrinsics, Frame, read_frame, read_pcd

    def from_cloud(path):
        cloud = read_pcd(path)
        return Frame(cloud.xyz[..., 2].copy(), cloud.rgb, KINECT_V1)

    frames = {PCL_SCENE: from_cloud(data / "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd")}
    for name in MOSD[:2] if quick else MOSD:
        split = "learn" if name.startswith("learn") else "test"
        frames[f"mosd-{name}"] = from_cloud(data / "osd-mosd-pcl" / split / f"{name}.pcd")
    desk = sample_path() / "uw-scenes-v1/rgbd-dataset/desk/desk_1"
    frames["uw-desk_1_25"] = read_frame(
        desk / "desk_1_25_depth.png", desk / "desk_1_25.png", intrinsics="uw"
    )
    if not quick:
        ycb = data / "posecnn-demo-ycb-objects"
        camera = CameraIntrinsics(1066.778, 1067.487, 312.9869, 241.3109, 640, 480)
        frames["ycb-000001"] = read_frame(
            ycb / "000001-depth.png", ycb / "000001-color.png", camera, depth_encoding="ycb"
        )
    return frames


def _model():
    """The demo's classifier: RBFSetClassifier on the shipped sample's training split."""
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.datasets import compute_features, load_sample_manifest

    train = compute_features(load_sample_manifest(), cache=False, progress=False).select("train")
    return RBFSetClassifier().fit(train.X, train.labels)


def _build(cmd: list[str]) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"bench_speed: building {cmd[-1]} failed:\n{done.stderr}")


class SinglePass:
    """The C program, built into ``workdir`` and fed depth images through files."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.exe = workdir / "single_pass"
        cc = shutil.which("cc") or shutil.which("gcc") or "cc"
        _build([cc, "-O2", "-std=c11", str(SINGLE_PASS), "-lm", "-o", str(self.exe)])

    def run(self, name, frame, repeats):
        """``(min CPU ms, median CPU ms, labels (H, W) int32)`` of ``repeats`` runs on a frame."""
        import numpy as np

        src, out = self.workdir / f"{name}.depth", self.workdir / f"{name}.out"
        depth = np.ascontiguousarray(frame.depth, dtype=np.float32)
        with src.open("wb") as fh:
            fh.write(np.array(depth.shape, dtype=np.int32).tobytes())
            fh.write(depth.tobytes())
        k = frame.intrinsics
        args = [str(self.exe), *(repr(float(v)) for v in (k.fx, k.fy, k.cx, k.cy, MAX_GAP))]
        line = subprocess.run(
            [*args, str(MIN_SIZE), str(repeats)],
            input=f"{src} {out}\n",
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()
        labels = np.fromfile(out, dtype=np.int32, count=depth.size).reshape(depth.shape)
        return float(line[1]), float(line[2]), labels


class Lccp:
    """The PCL supervoxel + LCCP harness, fed the points of each frame's usable pixels."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        self.exe = workdir / "lccp_harness"
        libs = ("segmentation", "octree", "search", "kdtree", "features", "common")
        cxx = shutil.which("g++") or "g++"
        _build(
            [
                cxx,
                "-O2",
                "-std=c++17",
                f"-I{PCL_INCLUDE}",
                "-I/usr/include/eigen3",
                str(HARNESS),
                *(f"-lpcl_{m}" for m in libs),
                "-o",
                str(self.exe),
            ]
        )

    def cpu_ms(self, name, xyz, rgb, usable, repeats) -> float:
        """Minimum process CPU ms over ``repeats`` runs of supervoxels + LCCP on one frame."""
        import numpy as np

        idx = np.flatnonzero(usable)
        colour = rgb.reshape(-1, 3)[idx].astype(np.uint32)
        rec = np.zeros(idx.size, dtype=[("p", "<f4", 3), ("c", "<u4")])
        rec["p"] = xyz.reshape(-1, 3)[idx]
        rec["c"] = (colour[:, 0] << 16) | (colour[:, 1] << 8) | colour[:, 2] | np.uint32(255 << 24)
        src = self.workdir / f"{name}.points"
        with src.open("wb") as fh:
            fh.write(np.int32(idx.size).tobytes())
            fh.write(rec.tobytes())
        out = subprocess.run(
            [str(self.exe), *map(str, LCCP_POINT), str(repeats)],
            input=f"{src} {self.workdir / f'{name}.lccp'}\n",
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        return float(out.split()[3])  # "IN wall_ms n cpu_ms"


def _cpu_calls(fn, repeats: int) -> list[float]:
    """Process CPU ms of each of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append((time.process_time() - t0) * 1e3)
    return times


def _ours(frame, recognizer, repeats):
    """CPU ms per call and wall ms per stage (``recognizer.timings``) over ``repeats`` calls."""
    whole, stages = [], {}
    for _ in range(repeats):
        t0 = time.process_time()
        recognizer(frame)
        whole.append((time.process_time() - t0) * 1e3)
        for stage, sec in recognizer.timings.items():
            stages.setdefault(stage, []).append(sec * 1e3)
    return whole, stages


def _summary(times: list[float]) -> dict:
    return {"min": round(min(times), 3), "median": round(statistics.median(times), 3)}


def _stages(frame, model, repeats):
    """CPU ms (median) of the default mode's stages, each called alone through the public API.

    Back-projection, the supports (`remove_support_planes`), the regions on them
    (`segment_convex`), the signatures of those regions (`signatures_from_labels`), one
    classifier call (`label_sets`). Also returns what the LCCP comparison needs: the points,
    the usable pixels, and the regions' CPU ms of every call.
    """
    from rgbd_rbf.features import signatures_from_labels
    from rgbd_rbf.geometry import backproject
    from rgbd_rbf.recognition import label_sets
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex

    xyz = frame_points(frame)
    found = remove_support_planes(xyz)
    labels = segment_convex(xyz, valid=found.valid)
    sigs = signatures_from_labels(xyz, frame.color, labels)
    calls = {
        "backprojection": lambda: backproject(frame.depth, frame.intrinsics),
        "supports": lambda: remove_support_planes(xyz),
        "regions": lambda: segment_convex(xyz, valid=found.valid),
        "signatures": lambda: signatures_from_labels(xyz, frame.color, labels),
        "classification": lambda: label_sets(model, sigs),
    }
    times = {name: _cpu_calls(fn, repeats) for name, fn in calls.items()}
    return xyz, found.valid, times


def frame_points(frame):
    from rgbd_rbf.recognition import frame_arrays

    return frame_arrays(frame)[0]


def _check_single_pass(frame, labels) -> bool:
    """Whether the C program's regions are our depth-gap regions of the same points."""
    import numpy as np

    from rgbd_rbf.segmentation import segment_points

    ours = segment_points(frame_points(frame), max_gap=MAX_GAP, min_size=MIN_SIZE)
    return bool(np.array_equal(ours, labels))


def _measure(frames, model, single, lccp, args) -> dict:
    from rgbd_rbf.recognition import FrameRecognizer

    runs = {
        "default": FrameRecognizer(model, reuse_plane=False),
        "depth_gap": FrameRecognizer(model, reuse_plane=False, mode="depth-gap"),
    }
    c_ms = {name: [] for name in frames}
    ours = {name: {mode: ([], {}) for mode in runs} for name in frames}
    same_labels = {}
    for _ in range(args.rounds):  # C and ours alternate: both see the same load
        for name, frame in frames.items():
            _, med, labels = single.run(name, frame, args.repeats)
            c_ms[name].append(med)
            same_labels[name] = _check_single_pass(frame, labels)
            for mode, run in runs.items():
                run(frame)  # warm: buffers of this frame size
                whole, stages = _ours(frame, run, args.repeats)
                ours[name][mode][0].extend(whole)
                for stage, ms in stages.items():
                    ours[name][mode][1].setdefault(stage, []).extend(ms)
    result = {}
    for name, frame in frames.items():
        c_med = statistics.median(c_ms[name])
        entry = {
            "c_single_pass_ms": round(c_med, 3),
            "c_labels_equal_depth_gap": same_labels[name],
        }
        for mode in runs:
            whole, stages = ours[name][mode]
            entry[mode] = {
                "cpu_ms": _summary(whole),
                "over_c": round(statistics.median(whole) / c_med, 3),
                "stages_wall_ms": {k: round(statistics.median(v), 3) for k, v in stages.items()},
                "regions": len(runs[mode](frame)),
            }
        xyz, usable, stage_ms = _stages(frame, model, args.repeats)
        stages = {k: round(statistics.median(v), 3) for k, v in stage_ms.items()}
        entry["default"]["stages_cpu_ms"] = stages
        segmentation = round(stages["supports"] + stages["regions"], 3)
        entry["segmentation_cpu_ms"] = {"regions": stages["regions"], "with_supports": segmentation}
        if lccp is not None:
            lccp_ms = lccp.cpu_ms(name, xyz, frame.color, usable, args.lccp_repeats)
            entry["lccp_cpu_ms"] = round(lccp_ms, 3)
            entry["regions_over_lccp"] = round(stages["regions"] / lccp_ms, 3)
            entry["segmentation_over_lccp"] = round(segmentation / lccp_ms, 3)
        result[name] = entry
        print(_line(name, entry), flush=True)
    return result


def _line(name: str, e: dict) -> str:
    default, gap = e["default"], e["depth_gap"]
    text = (
        f"{name:14s} C {e['c_single_pass_ms']:6.2f} ms"
        f" | default {default['cpu_ms']['median']:6.2f} ms = {default['over_c']:5.2f}× C"
        f" | depth-gap {gap['cpu_ms']['median']:6.2f} ms = {gap['over_c']:5.2f}× C"
    )
    if "lccp_cpu_ms" in e:
        text += f" | LCCP {e['lccp_cpu_ms']:7.1f} ms, ours {e['segmentation_over_lccp']:.3f}×"
    return text


def _load() -> dict:
    one, five, fifteen = os.getloadavg()
    return {"1min": round(one, 2), "5min": round(five, 2), "15min": round(fifteen, 2)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 frames, few repeats, no YCB")
    parser.add_argument("--repeats", type=int, default=None, help="calls per round (default 20)")
    parser.add_argument("--rounds", type=int, default=3, help="alternations of C and ours")
    parser.add_argument("--lccp-repeats", type=int, default=3)
    parser.add_argument("--no-lccp", action="store_true", help="leave PCL LCCP out")
    parser.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    parser.add_argument("--output", type=Path, default=Path(__file__).with_suffix(".json"))
    args = parser.parse_args(argv)
    args.repeats = args.repeats or (5 if args.quick else 20)
    _one_core()
    load_before = _load()
    frames = _frames(args.data, args.quick)
    model = _model()
    with tempfile.TemporaryDirectory() as tmp:
        single = SinglePass(Path(tmp))
        have_pcl = not args.no_lccp and PCL_INCLUDE.is_dir()
        lccp = Lccp(Path(tmp)) if have_pcl else None
        measured = _measure(frames, model, single, lccp, args)
    pcl = measured[PCL_SCENE]
    figures = {
        "what": __doc__.splitlines()[0],
        "date": time.strftime("%Y-%m-%d", time.gmtime()),
        "load_before": load_before,
        "load_after": _load(),
        "repeats": args.repeats,
        "rounds": args.rounds,
        "python": sys.version.split()[0],
        "lccp": lccp is not None,
        "frames": measured,
        "targets": _targets(pcl, measured),
    }
    args.output.write_text(json.dumps(figures, indent=1) + "\n", encoding="utf-8")
    print(f"load {load_before} → {figures['load_after']}; wrote {args.output}")
    return 0


def _targets(pcl: dict, measured: dict) -> dict:
    worst = max(e["default"]["over_c"] for e in measured.values())
    out = {
        "default_over_c": {
            "target": TARGETS["default_over_c"],
            "pcl_scene": pcl["default"]["over_c"],
            "worst_frame": worst,
            "met": pcl["default"]["over_c"] <= TARGETS["default_over_c"],
        }
    }
    if "segmentation_over_lccp" in pcl:
        worst_seg = max(e["segmentation_over_lccp"] for e in measured.values())
        out["segmentation_over_lccp"] = {
            "target": TARGETS["segmentation_over_lccp"],
            "pcl_scene": pcl["segmentation_over_lccp"],
            "worst_frame": worst_seg,
            "met": pcl["segmentation_over_lccp"] <= TARGETS["segmentation_over_lccp"],
        }
    return out


if __name__ == "__main__":
    sys.exit(main())
