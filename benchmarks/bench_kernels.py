"""Per-frame cost of the compiled kernels against numba's just-in-time ones, same run.

    python benchmarks/bench_kernels.py [--rounds 5] [--repeats 10] [--json OUT.json]

`rgbd-rbf compile` builds the kernels ahead of time (``numba.pycc``) so that commands start
without numba; this checks that frames then cost no more. The kernels are built into a
temporary cache folder; two child processes, one with them and one with
``RGBD_RBF_KERNELS=jit`` (numba's cache warm after an untimed pass), each recognize the same
real frames in memory (``FrameRecognizer``, convexity segmentation, the default: what
`watch` and `stream` run per frame) ``--repeats`` times, and report the CPU time
(``time.process_time``) of each frame's median repeat. The children alternate for
``--rounds`` rounds, so both see the same machine; the report gives, per frame, the median
over rounds and the ratio compiled / just in time, and the answers are checked equal.

Frames: the PCL Kinect scene and mOSD test frames 1, 13, 35 (``../shared/data``), and the
shipped UW desk_1 frame 25 (640×480 each). The model: the shipped sample's, trained first.
This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "data"
DESK = ROOT / "src/rgbd_rbf/datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"

_CHILD = r"""
import json, statistics, sys, time
from pathlib import Path
from rgbd_rbf._runtime.kernels import kernels_compiled
from rgbd_rbf.io import UW_KINECT, read_frame, read_pcd
from rgbd_rbf.models.persistence import load_predictor
from rgbd_rbf.recognition.pipeline import FrameRecognizer

model_path, repeats = sys.argv[1], int(sys.argv[2])
shared, desk = Path(sys.argv[3]), Path(sys.argv[4])
frames = {"desk_1_25": read_frame(desk / "desk_1_25_depth.png", desk / "desk_1_25.png", UW_KINECT)}
if shared.is_dir():
    scene = shared / "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd"
    frames["pcl_milk_scene"] = read_pcd(scene)
    for n in (1, 13, 35):
        frames[f"mosd_test{n}"] = read_pcd(shared / f"osd-mosd-pcl/test/test{n}.pcd")
model = load_predictor(model_path)
recognizer = FrameRecognizer(model)
out = {"compiled": kernels_compiled(), "frames": {}, "answers": {}}
for name, frame in frames.items():
    recognizer(frame)  # untimed: first call (numba's cache load when just in time)
    cpu = []
    for _ in range(repeats):
        start = time.process_time()
        objects = recognizer(frame)
        cpu.append(time.process_time() - start)
    out["frames"][name] = statistics.median(cpu)
    out["answers"][name] = [[sorted(o.label_set), len(o.indices)] for o in objects]
out["numba_imported"] = "numba" in sys.modules
print(json.dumps(out))
"""


def _child(model: Path, repeats: int, env: dict[str, str]) -> dict:
    argv = [sys.executable, "-c", _CHILD, str(model), str(repeats), str(SHARED), str(DESK)]
    done = subprocess.run(argv, capture_output=True, text=True, env=env, check=True)
    return json.loads(done.stdout.splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "RGBD_RBF_CACHE": str(Path(tmp) / "cache"), "NUMBA_NUM_THREADS": "1"}
        rgbd = [sys.executable, "-m", "rgbd_rbf"]
        subprocess.run([*rgbd, "compile", "-q"], check=True, stdout=subprocess.DEVNULL, env=env)
        model = Path(tmp) / "sample.npz"
        manifest = ROOT / "src/rgbd_rbf/datasets/sample/manifest.csv"
        train = [*rgbd, "train", str(manifest), "-o", str(model), "-q", "--no-cache"]
        subprocess.run(train, check=True, stdout=subprocess.DEVNULL, env=env)
        modes = {"compiled": env, "jit": {**env, "RGBD_RBF_KERNELS": "jit"}}
        runs: dict[str, list[dict]] = {mode: [] for mode in modes}
        load = os.getloadavg()[0]
        for _ in range(args.rounds):
            for mode, mode_env in modes.items():
                runs[mode].append(_child(model, args.repeats, mode_env))
        load = max(load, os.getloadavg()[0])
    first = {mode: r[0] for mode, r in runs.items()}
    assert first["compiled"]["compiled"] and not first["compiled"]["numba_imported"]
    assert not first["jit"]["compiled"] and first["jit"]["numba_imported"]
    assert first["compiled"]["answers"] == first["jit"]["answers"], "answers differ"
    print(
        f"{args.rounds} rounds × {args.repeats} repeats, {os.cpu_count()} cores, "
        f"load average {load:.1f}; CPU ms per frame (median over rounds of each round's median)"
    )
    print(f"{'frame':<18}{'compiled':>10}{'jit':>10}{'ratio':>8}")
    report = {}
    for name in first["jit"]["frames"]:
        ms = {m: 1e3 * statistics.median(r["frames"][name] for r in runs[m]) for m in modes}
        report[name] = {**ms, "ratio": ms["compiled"] / ms["jit"]}
        print(f"{name:<18}{ms['compiled']:>10.2f}{ms['jit']:>10.2f}{report[name]['ratio']:>8.2f}")
    total = {m: sum(r[m] for r in report.values()) for m in modes}
    print(f"{'all frames':<18}{total['compiled']:>10.2f}{total['jit']:>10.2f}"
          f"{total['compiled'] / total['jit']:>8.2f}")  # fmt: skip
    if args.json:
        doc = {"rounds": args.rounds, "repeats": args.repeats, "load_average": load}
        args.json.write_text(json.dumps({**doc, "frames_ms": report}, indent=2) + "\n")


if __name__ == "__main__":
    main()
