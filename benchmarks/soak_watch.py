"""Soak of ``rgbd-rbf watch`` itself: the CLI on a long stream of real frames, time and memory.

    python benchmarks/soak_watch.py --frames 100000 --json soak_watch.json   # the documented run
    python benchmarks/soak_watch.py --frames 2000                            # a short look

The stream is a folder of symbolic links to real organized Kinect PCDs (``../shared/data``):
the PCL test frame ``milk_cartoon_all_small_clorox.pcd`` and four mOSD test frames, in blocks of
``--block`` frames per scene, so that objects disappear for longer than ``--max-missed`` frames
and their tracks are closed (the bounded tracker's closing path runs all along, not only its
matching). The CLI runs as a child process (``watch FOLDER --model M --json -q``, one core:
``NUMBA_NUM_THREADS=1``); the parent timestamps every JSON line as it arrives and samples the
child's resident set (``/proc/PID/status`` VmRSS) every ``--rss-every`` frames.

Reported: per-frame seconds (time between consecutive output lines) p50 / p99 over the first
and the last ``--window`` frames after ``--warmup``, their ratio, the child's mean CPU time per
frame over the same windows (``/proc/PID/stat``: what the frame costs, whatever else the
machine runs — wall-clock times on a shared machine include waiting for a core), the RSS after
warm-up and at the end and its growth, and the RSS samples over the run. The model is an
``RBFSetClassifier`` trained on the real UW crops in ``tests/data/uw`` (as in ``soak.py``).

Two windows cannot tell a process that slows down from a machine that got busier, so the run
also keeps a trend and a control:

* every block of ``--window`` frames after the warm-up (``block_*`` keys; the first block is the
  start window, and each holds the same scene mix when ``--window`` is a multiple of
  ``--block`` × 5): its mean CPU ms per frame, its p50, and the machine's one-minute load
  average (``os.getloadavg``) when the block ends; and the least-squares slope of the blocks'
  CPU ms per frame (and of their p50) against the frame number, in ms per 10,000 frames;
* right after the long run, the start window again in a fresh process (``fresh_*`` keys, the
  same command on the first ``--warmup`` + ``--window`` + 1 frames of the same stream: the
  window's last frame time ends at the next line; unless ``--no-fresh``): a fresh process as
  slow as the end of the long one says the machine changed, not the process. Its CPU ms per
  frame beside the end window's is the comparison measured minutes apart, not an hour apart.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data"
SCENES = (
    "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd",
    *(f"osd-mosd-pcl/test/test{n}.pcd" for n in (1, 5, 13, 35)),
)


def make_stream(folder: Path, n_frames: int, block: int, data: Path = SHARED) -> None:
    """``frame_000000.pcd`` … links, ``block`` frames per scene, scenes in turn."""
    for i in range(n_frames):
        scene = SCENES[(i // block) % len(SCENES)]
        (folder / f"frame_{i:06d}.pcd").symlink_to(data / scene)


def make_model(path: Path) -> None:
    """The paper's RBFSetClassifier on the signatures of the real UW crops in tests/data."""
    from rgbd_rbf import RBFSetClassifier, save_model
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.features import compute_signature
    from rgbd_rbf.io import read_uw_crop

    xs, ys = [], []
    for crop_path in sorted((REPO / "tests/data/uw").glob("*_crop.png")):
        crop = read_uw_crop(crop_path, mask="optional")
        xs.append(compute_signature(crop.points, crop.colors))
        ys.append(crop_path.name.split("_")[0])
    # the signatures were computed with the default settings: recorded, as watch requires
    save_model(RBFSetClassifier().fit(np.array(xs), np.array(ys)), path, settings=DEFAULT_SETTINGS)


def rss_bytes(pid: int) -> int:
    """Resident set of process ``pid``, bytes (``VmRSS`` of ``/proc/PID/status``)."""
    with open(f"/proc/{pid}/status") as handle:
        for line in handle:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def cpu_seconds(pid: int) -> float:
    """User + system CPU seconds of process ``pid`` so far (``/proc/PID/stat``)."""
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def run_cli(folder: Path, model: Path, args: argparse.Namespace) -> dict[str, Any]:
    """Run ``watch`` and collect the arrival time of each frame line and RSS samples.

    Every ``--progress`` frames the figures so far are printed (stderr) and written to
    ``--json``, so that a run stopped early still reports what it reached.
    """
    env = {**os.environ, "NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    env["RGBD_RBF_KERNELS"] = "manual" if args.kernels == "compiled" else "jit"
    cmd = [sys.executable, "-m", "rgbd_rbf", "watch", str(folder), "--model", str(model)]
    cmd += ["--json", "-q", "--max-missed", str(args.max_missed)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None
    arrivals, cpu, rss, closed, summary = [], [], [], 0, None
    loads: list[tuple[int, float]] = []  # (lines so far, one-minute load average)
    for line in proc.stdout:
        doc = json.loads(line)
        if "summary" in doc:
            summary = doc["summary"]
            continue
        arrivals.append(time.perf_counter())
        cpu.append(cpu_seconds(proc.pid))
        closed += len(doc.get("closed", []))
        n = len(arrivals)
        if n % args.rss_every == 0 or n == args.warmup:
            rss.append((n, rss_bytes(proc.pid)))
        if n > args.warmup and (n - args.warmup - 1) % args.window == 0:
            loads.append((n, os.getloadavg()[0]))  # a block of frame times has just ended
        if n % args.progress == 0 and n >= args.warmup + 2 * args.window:
            partial = {"arrivals": np.array(arrivals), "cpu": np.array(cpu), "rss": rss,
                       "closed": closed, "summary": None, "loads": loads}  # fmt: skip
            _report(figures(partial, args), args, sys.stderr)
    if proc.wait() != 0:
        raise SystemExit(f"watch exited with {proc.returncode}")
    return {"arrivals": np.array(arrivals), "cpu": np.array(cpu), "rss": rss, "closed": closed,
            "summary": summary, "loads": loads}  # fmt: skip


def figures(run: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """p50/p99 at the start and the end, RSS growth."""
    per = np.diff(run["arrivals"])  # per[i]: seconds of frame i + 1
    start = per[args.warmup : args.warmup + args.window]
    end = per[-args.window :]
    rss = dict(run["rss"])
    first = rss.get(args.warmup, run["rss"][0][1])
    last = run["rss"][-1][1]

    def ms(values: np.ndarray, q: float) -> float:
        return round(float(np.percentile(values, q)) * 1e3, 2)

    def cpu_ms(first_frame: int, last_frame: int) -> float:
        return cpu_ms_between(run["cpu"], first_frame, last_frame)

    return {
        "frames": len(run["arrivals"]),
        "start_frames": [args.warmup + 1, args.warmup + len(start)],
        "end_frames": [len(per) - len(end) + 1, len(per)],
        "start_p50_ms": ms(start, 50),
        "start_p99_ms": ms(start, 99),
        "end_p50_ms": ms(end, 50),
        "end_p99_ms": ms(end, 99),
        "p50_ratio_end_over_start": round(ms(end, 50) / ms(start, 50), 3),
        "start_cpu_ms_per_frame": cpu_ms(args.warmup + 1, args.warmup + len(start)),
        "end_cpu_ms_per_frame": cpu_ms(len(per) - len(end) + 1, len(per)),
        "rss_after_warmup_mib": round(first / 2**20, 1),
        "rss_end_mib": round(last / 2**20, 1),
        "rss_growth_mib": round((last - first) / 2**20, 1),
        "rss_samples_mib": [[n, round(b / 2**20, 1)] for n, b in run["rss"]],
        "tracks_closed": run["closed"],
        "open_at_end": len(run["summary"]["objects"]) if run["summary"] else None,
        "kernels": args.kernels,
        **trend(run, args),
    }


def cpu_ms_between(cpu: np.ndarray, first_frame: int, last_frame: int) -> float:
    """Mean CPU ms per frame between the lines of two frames (clock ticks: only a mean)."""
    spent = cpu[last_frame - 1] - cpu[first_frame - 1]
    return round(float(spent) / (last_frame - first_frame) * 1e3, 2)


def slope_per_10k(frames: np.ndarray, values: np.ndarray) -> float | None:
    """Least-squares slope of ``values`` against ``frames``, per 10,000 frames."""
    if len(values) < 2:
        return None
    return round(float(np.polyfit(frames, values, 1)[0]) * 1e4, 3)


def trend(run: dict[str, Any], args: argparse.Namespace) -> dict[str, Any]:
    """CPU ms per frame, p50 and load of every whole block of ``--window`` frames; slopes."""
    per = np.diff(run["arrivals"])
    firsts = list(range(args.warmup + 1, len(per) - args.window + 2, args.window))
    cpu = [cpu_ms_between(run["cpu"], f, f + args.window - 1) for f in firsts]
    p50 = [round(float(np.median(per[f - 1 : f - 1 + args.window])) * 1e3, 2) for f in firsts]
    loads = dict(run["loads"])
    middles = np.array(firsts, dtype=float) + (args.window - 1) / 2
    return {
        "block_frames": args.window,
        "block_first_frames": firsts,
        "block_cpu_ms_per_frame": cpu,
        "block_p50_ms": p50,
        # the load when the block's last frame time arrived (line f + window, see run_cli)
        "block_load_avg_1min": [round(loads[f + args.window], 2) for f in firsts],
        "cpu_slope_ms_per_10k_frames": slope_per_10k(middles, np.array(cpu)),
        "p50_slope_ms_per_10k_frames": slope_per_10k(middles, np.array(p50)),
    }


def fresh_start(tmp: Path, model: Path, args: argparse.Namespace, ended: float) -> dict[str, Any]:
    """The start window again, in a new child on the first frames of the same stream.

    ``ended`` is the ``time.perf_counter`` of the long run's last frame line.
    """
    folder = tmp / "fresh"
    folder.mkdir()
    # + 1: the window's last frame time ends at the line after that frame
    make_stream(folder, args.warmup + args.window + 1, args.block, args.data)
    run = run_cli(folder, model, args)
    per = np.diff(run["arrivals"])[args.warmup : args.warmup + args.window]
    first, last = args.warmup + 1, args.warmup + args.window
    return {
        "fresh_start_frames": [first, last],
        "fresh_start_p50_ms": round(float(np.median(per)) * 1e3, 2),
        "fresh_start_p99_ms": round(float(np.percentile(per, 99)) * 1e3, 2),
        "fresh_start_cpu_ms_per_frame": cpu_ms_between(run["cpu"], first, last),
        "fresh_load_avg_1min": round(os.getloadavg()[0], 2),
        # from the end of the long run's end window to the end of this window
        "fresh_minutes_after_end": round((run["arrivals"][last] - ended) / 60, 1),
    }


def _report(result: dict[str, Any], args: argparse.Namespace, stream: Any) -> None:
    text = json.dumps(result)
    print(text, file=stream, flush=True)
    if args.json:
        args.json.write_text(text + "\n")


def main() -> None:
    """Parse the options, build the stream and the model, run the CLI, print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=100_000)
    parser.add_argument("--block", type=int, default=200, help="frames per scene in turn")
    parser.add_argument("--max-missed", type=int, default=30)
    parser.add_argument("--warmup", type=int, default=100)
    parser.add_argument("--window", type=int, default=1000, help="frames of each p50/p99")
    parser.add_argument("--rss-every", type=int, default=1000)
    parser.add_argument("--progress", type=int, default=2000, help="report every N frames")
    parser.add_argument("--json", type=Path, help="also write the figures here")
    parser.add_argument("--data", type=Path, default=SHARED, help="the real captures' folder")
    parser.add_argument(
        "--no-fresh",
        action="store_true",
        help="skip the start window again in a fresh process after the run",
    )
    parser.add_argument(
        "--kernels",
        choices=("compiled", "jit"),
        default="compiled",
        help="the child's kernels: compiled ahead of time (built first, `rgbd-rbf compile`) "
        "or numba's just in time",
    )
    args = parser.parse_args()
    if args.frames < args.warmup + 2 * args.window:
        parser.error("--frames must be at least --warmup + 2 × --window")
    if args.kernels == "compiled":
        compile_ = [sys.executable, "-m", "rgbd_rbf", "compile", "-q"]
        subprocess.run(compile_, check=True, stdout=subprocess.DEVNULL)
    with tempfile.TemporaryDirectory(prefix="soak-watch-") as tmp:
        folder = Path(tmp) / "frames"
        folder.mkdir()
        make_stream(folder, args.frames, args.block, args.data)
        model = Path(tmp) / "model.npz"
        make_model(model)
        run = run_cli(folder, model, args)
        result = figures(run, args)
        result["end_load_avg_1min"] = round(os.getloadavg()[0], 2)
        _report(result, args, sys.stderr)  # the long run is on record even if the next fails
        if not args.no_fresh:
            result.update(fresh_start(Path(tmp), model, args, run["arrivals"][-1]))
    _report(result, args, sys.stdout)


if __name__ == "__main__":
    main()
