"""Start-up cost of the installed command: wall time of `rgbd-rbf classify` on one frame.

    python benchmarks/bench_startup.py [--runs 15] [--model MODEL] [--json OUT.json]

Issue 15 item 5 asks for `rgbd-rbf classify` of one frame in at most 0.5 s once installed
(the numba kernels already in their on-disk cache). Each case is a fresh subprocess, timed
from spawn to exit; the cases run interleaved, ``--runs`` times each after one untimed warm-up
round (which fills numba's cache on a new install), and the report gives the median and the
90th percentile, and the median as a ratio of ``python -c pass`` timed in the same rounds:

* ``python -c pass``: the interpreter alone (the baseline);
* ``rgbd-rbf --version``: the command's own import (argparse, no subcommand work);
* ``classify object``: a real object cloud (PCL's ``milk_color.pcd``): signature + networks;
* ``classify frame``: a real RGB-D frame of the shipped sample (UW desk_1 view 25, 640×480):
  back-projection, plane removal, segmentation, one signature per region, networks.

The model is the shipped sample's (trained once, untimed, unless ``--model`` names one). The
command is the console script beside this interpreter (``rgbd-rbf``), else ``python -m
rgbd_rbf``. ``--importtime`` adds the modules that cost most in one ``classify frame`` run
(``python -X importtime``, cumulative microseconds). This is a benchmark, not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SAMPLE = ROOT / "src/rgbd_rbf/datasets/sample"
DESK = SAMPLE / "uw-scenes-v1/rgbd-dataset/desk/desk_1"
OBJECT = ROOT / "tests/data/pcd/milk_color.pcd"
TARGET_S = 0.5


def _command() -> list[str]:
    script = Path(sys.executable).with_name("rgbd-rbf")
    return [str(script)] if script.exists() else [sys.executable, "-m", "rgbd_rbf"]


def _cases(model: Path) -> dict[str, list[str]]:
    cmd = _command()
    frame = [str(DESK / "desk_1_25_depth.png"), "--color", str(DESK / "desk_1_25.png")]
    return {
        "python -c pass": [sys.executable, "-c", "pass"],
        "rgbd-rbf --version": [*cmd, "--version"],
        "classify object": [*cmd, "classify", str(model), str(OBJECT)],
        "classify frame": [*cmd, "classify", str(model), *frame, "--intrinsics", "uw"],
    }


def _run(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return time.perf_counter() - start


def _sample_model(folder: Path) -> Path:
    out = folder / "sample-model.npz"
    train = [*_command(), "train", str(SAMPLE / "manifest.csv"), "-o", str(out), "-q"]
    subprocess.run([*train, "--no-cache"], check=True, stdout=subprocess.DEVNULL)
    return out


def _import_costs(argv: list[str], top: int = 12) -> list[tuple[int, str]]:
    done = subprocess.run(
        [sys.executable, "-X", "importtime", *argv[argv.index("-m") :]]
        if "-m" in argv
        else [sys.executable, "-X", "importtime", "-m", "rgbd_rbf", *argv[1:]],
        capture_output=True,
        text=True,
        check=True,
    )
    cumulative: dict[str, int] = {}
    for line in done.stderr.splitlines():
        parts = line.split("|")
        if line.startswith("import time:") and len(parts) == 3 and parts[1].strip().isdigit():
            name = parts[2].strip()
            cumulative[name] = max(cumulative.get(name, 0), int(parts[1]))
    return sorted(((us, name) for name, us in cumulative.items()), reverse=True)[:top]


def _summary(times: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    base = statistics.median(times["python -c pass"])
    out = {}
    for name, values in times.items():
        ordered = sorted(values)
        median = statistics.median(ordered)
        out[name] = {
            "median_s": median,
            "p90_s": ordered[min(len(ordered) - 1, round(0.9 * (len(ordered) - 1)))],
            "min_s": ordered[0],
            "ratio_to_python": median / base,
        }
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15)
    parser.add_argument("--model", type=Path)
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--importtime", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        model = args.model or _sample_model(Path(tmp))
        cases = _cases(model)
        for argv in cases.values():  # warm-up: numba's cache, the OS file cache
            _run(argv)
        times: dict[str, list[float]] = {name: [] for name in cases}
        for _ in range(args.runs):
            for name, argv in cases.items():
                times[name].append(_run(argv))
        costs = _import_costs(cases["classify frame"]) if args.importtime else []
    summary = _summary(times)
    print(f"{args.runs} runs each, interleaved; {os.cpu_count()} cores; {sys.version.split()[0]}")
    print(f"{'case':<22}{'median s':>10}{'p90 s':>9}{'min s':>8}{'× python':>10}")
    for name, s in summary.items():
        print(
            f"{name:<22}{s['median_s']:>10.3f}{s['p90_s']:>9.3f}{s['min_s']:>8.3f}"
            f"{s['ratio_to_python']:>10.1f}"
        )
    frame = summary["classify frame"]["median_s"]
    verdict = "meets" if frame <= TARGET_S else "misses"
    print(f"classify frame: median {frame:.3f} s {verdict} the {TARGET_S} s target")
    for us, module in costs:
        print(f"  import {module.strip():<40} {us / 1e3:8.1f} ms (cumulative)")
    if args.json:
        args.json.write_text(json.dumps({"runs": args.runs, "cases": summary}, indent=2) + "\n")


if __name__ == "__main__":
    main()
