"""Start-up cost of the installed command: wall time of `rgbd-rbf classify` on one frame.

    python benchmarks/bench_startup.py [--runs 15] [--model MODEL] [--json OUT.json]

The target: `rgbd-rbf classify` of one frame in at most 0.5 s once installed.
"Installed" here means what an installation has after its one set-up step: bytecode written
(the children run without ``PYTHONDONTWRITEBYTECODE``), numba's on-disk cache filled, and the
kernels compiled ahead of time by ``rgbd-rbf compile`` (built first, timed, into a temporary
cache folder given to every child as ``RGBD_RBF_CACHE``). Each case is a fresh subprocess,
timed from spawn to exit; the cases run interleaved, ``--runs`` times each after one untimed
warm-up round, and the report gives the median and the 90th percentile, the median as a ratio
of ``python -c pass`` timed in the same rounds, and the median CPU time (user + system) of the
process, which a loaded machine inflates less than the wall time:

* ``python -c pass``: the interpreter alone (the baseline);
* ``rgbd-rbf --version``: the command's own import (argparse, no subcommand work);
* ``classify object``: a real object cloud (PCL's ``milk_color.pcd``): signature + networks;
* ``classify frame``: a real RGB-D frame of the shipped sample (UW desk_1 view 25, 640×480):
  back-projection, plane removal, segmentation, one signature per region, networks;
* ``… (jit)``: the same two with ``RGBD_RBF_KERNELS=jit``, numba's just-in-time kernels
  (from its cache), as an installation without ``rgbd-rbf compile`` runs them.

The model is the shipped sample's (trained once, untimed, unless ``--model`` names one). The
command is the console script beside this interpreter (``rgbd-rbf``), else ``python -m
rgbd_rbf``. ``--importtime`` adds where the import time of one ``classify frame`` run
goes, per package (``python -X importtime``, each module's own time). This is a benchmark,
not a test.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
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


def _cases(model: Path) -> dict[str, tuple[list[str], dict[str, str]]]:
    cmd = _command()
    frame = [str(DESK / "desk_1_25_depth.png"), "--color", str(DESK / "desk_1_25.png")]
    jit = {"RGBD_RBF_KERNELS": "jit"}
    obj = [*cmd, "classify", str(model), str(OBJECT)]
    rgbd = [*cmd, "classify", str(model), *frame, "--intrinsics", "uw"]
    return {
        "python -c pass": ([sys.executable, "-c", "pass"], {}),
        "rgbd-rbf --version": ([*cmd, "--version"], {}),
        "classify object": (obj, {}),
        "classify frame": (rgbd, {}),
        "classify object (jit)": (obj, jit),
        "classify frame (jit)": (rgbd, jit),
    }


def _environment(cache: Path) -> dict[str, str]:
    """The children's environment: bytecode written, the benchmark's cache folder."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    return {**env, "RGBD_RBF_CACHE": str(cache)}


def _run(argv: list[str], env: dict[str, str]) -> tuple[float, float]:
    """Wall seconds from spawn to exit, and the CPU seconds (user + system) the child used."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def _sample_model(folder: Path, env: dict[str, str]) -> Path:
    out = folder / "sample-model.npz"
    train = [*_command(), "train", str(SAMPLE / "manifest.csv"), "-o", str(out), "-q"]
    subprocess.run([*train, "--no-cache"], check=True, stdout=subprocess.DEVNULL, env=env)
    return out


def _compile(env: dict[str, str]) -> float:
    """Build the compiled kernels into the benchmark's cache folder; the seconds it took."""
    start = time.perf_counter()
    subprocess.run([*_command(), "compile", "-q"], check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - start


def _import_costs(argv: list[str], env: dict[str, str], top: int = 14) -> list[tuple[int, str]]:
    """Self import time (microseconds) per package in one run, largest first.

    Each module's own time (``python -X importtime``'s first column, children excluded),
    summed per top-level package (per subpackage for rgbd_rbf), so the rows add up to the
    run's whole import time.
    """
    done = subprocess.run(
        [sys.executable, "-X", "importtime", *argv[argv.index("-m") :]]
        if "-m" in argv
        else [sys.executable, "-X", "importtime", "-m", "rgbd_rbf", *argv[1:]],
        capture_output=True,
        text=True,
        check=True,
        env=env,
    )
    own: dict[str, int] = {}
    for line in done.stderr.splitlines():
        parts = line.split("|")
        us = parts[0].removeprefix("import time:").strip()
        if line.startswith("import time:") and len(parts) == 3 and us.isdigit():
            name = parts[2].strip().split(".")
            package = ".".join(name[:2]) if name[0] == "rgbd_rbf" else name[0]
            own[package] = own.get(package, 0) + int(us)
    return sorted(((us, name) for name, us in own.items()), reverse=True)[:top]


def _summary(
    times: dict[str, list[float]], cpu: dict[str, list[float]]
) -> dict[str, dict[str, float]]:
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
            "median_cpu_s": statistics.median(cpu[name]),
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
        env = _environment(Path(tmp) / "cache")
        build_s = _compile(env)
        model = args.model or _sample_model(Path(tmp), env)
        cases = _cases(model)
        for argv, extra in cases.values():  # warm-up: bytecode, numba's cache, the OS cache
            _run(argv, {**env, **extra})
        times: dict[str, list[float]] = {name: [] for name in cases}
        cpu: dict[str, list[float]] = {name: [] for name in cases}
        load = os.getloadavg()[0]
        for _ in range(args.runs):
            for name, (argv, extra) in cases.items():
                wall, used = _run(argv, {**env, **extra})
                times[name].append(wall)
                cpu[name].append(used)
        load = max(load, os.getloadavg()[0])
        costs = _import_costs(cases["classify frame"][0], env) if args.importtime else []
    summary = _summary(times, cpu)
    print(
        f"{args.runs} runs each, interleaved; {os.cpu_count()} cores; {sys.version.split()[0]}; "
        f"load average {load:.1f} (the larger of the 1-min averages at start and end); "
        f"`rgbd-rbf compile` took {build_s:.0f} s"
    )
    print(f"{'case':<24}{'median s':>10}{'p90 s':>9}{'min s':>8}{'× python':>10}{'cpu s':>8}")
    for name, s in summary.items():
        print(
            f"{name:<24}{s['median_s']:>10.3f}{s['p90_s']:>9.3f}{s['min_s']:>8.3f}"
            f"{s['ratio_to_python']:>10.1f}{s['median_cpu_s']:>8.3f}"
        )
    frame = summary["classify frame"]["median_s"]
    verdict = "meets" if frame <= TARGET_S else "misses"
    print(f"classify frame: median {frame:.3f} s {verdict} the {TARGET_S} s target")
    if costs:
        print("import time of one classify frame run, per package (own time, children apart):")
    for us, module in costs:
        print(f"  {module:<40} {us / 1e3:8.1f} ms")
    if args.json:
        doc = {"runs": args.runs, "load_average": load, "compile_s": build_s, "cases": summary}
        args.json.write_text(json.dumps(doc, indent=2) + "\n")


if __name__ == "__main__":
    main()
