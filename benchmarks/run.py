"""The benchmark of the whole frame pipeline, baselines measured in the same run.

Run from the repository root: ``make bench`` or ``python benchmarks/run.py [--quick]``.

One core: the process pins itself to CPU 0 and sets NUMBA/OpenBLAS/OpenMP/MKL threads to 1
before numpy is imported (OPENBLAS_CORETYPE is left as the machine has it). On real frames (the
PCL Kinect scene and mOSD frames from ``../shared/data``), for each stage — load,
back-projection, plane removal (fresh fit and stream reuse), segmentation, signatures of all
regions, classification of all regions — and for the whole pipeline: min and median over
repeated runs (wall clock; the whole pipelines also in thread CPU time, which does not count
the time a loaded machine keeps the process waiting), the project's plain numpy reference
path and Open3D (``create_from_depth_image``, ``segment_plane``, ``cluster_dbscan(eps=0.01)``;
only when ``open3d`` is installed: ``pip install -e .[bench]``) timed in the same run, and
the ratio ``baseline median / ours median``.
Then: first-call time (numba cache load, or compile on a fresh clone), peak memory of one
frame (tracemalloc) and of the process (ru_maxrss), frames per second on a stream of frames,
and the training time of 100,000 samples × 10 classes.

The classifier is fitted on synthetic paper-sized clusters (10 classes, Table I's counts:
``rgbd_rbf.datasets.synthetic_clusters``): its scores on these frames mean nothing, its cost is
that of a real model of the same size.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PCL_SCENE = "pcl-test-kinect/milk_cartoon_all_small_clorox.pcd"
MOSD = [
    f"osd-mosd-pcl/{f}"
    for f in (
        "learn/learn0.pcd",
        "learn/learn10.pcd",
        "test/test0.pcd",
        "test/test33.pcd",
        "test/test40.pcd",
    )
]
#: the depth-gap pipeline and its stages, and the convexity default (whole)
TARGETS_MS = {
    "whole pipeline": 4.0,
    "segmentation": 1.5,
    "signatures": 1.0,
    "whole pipeline (convexity)": 15.0,
}


def _one_core() -> None:
    """One thread everywhere, on CPU 0 (must run before numpy is imported)."""
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {0})


def _timed(fn, repeats):
    """(min, median) milliseconds of ``fn()`` over ``repeats`` calls, after one warm-up."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times) * 1e3, statistics.median(times) * 1e3


def _model():
    """RBFSetClassifier on paper-sized synthetic clusters (10 classes, Table I's counts)."""
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.datasets import synthetic_clusters

    X, y = synthetic_clusters(seed=0)
    return RBFSetClassifier().fit(X, y)


class Frame:
    """One real frame and the intermediate results every stage needs as input."""

    def __init__(self, path: Path):
        import numpy as np

        from rgbd_rbf.io import read_pcd

        self.path = path
        self.cloud = read_pcd(path)
        self.xyz = np.ascontiguousarray(self.cloud.xyz)
        self.rgb = np.ascontiguousarray(self.cloud.rgb)
        self.depth = self.xyz[..., 2].copy()
        self.finite = np.isfinite(self.xyz).all(axis=2)


def _ours(frame, model, repeats):
    """Our stages on one frame: {stage: (min, median)}, plus region count and labels."""
    import numpy as np

    from rgbd_rbf.features.signature import gather_regions, signatures_from_order
    from rgbd_rbf.geometry import backproject
    from rgbd_rbf.io import KINECT_V1, read_pcd
    from rgbd_rbf.recognition.pipeline import FrameRecognizer, label_sets
    from rgbd_rbf.segmentation import FrameBuffers
    from rgbd_rbf.segmentation._components import label_components_ordered
    from rgbd_rbf.segmentation._ransac import DEFAULTS
    from rgbd_rbf.segmentation.planes import _remove_plane_into

    xyz, shape = frame.xyz, frame.xyz.shape[:2]
    buf = FrameBuffers(shape)
    n_pix = shape[0] * shape[1]
    xyz_out, order_buf = np.empty_like(xyz), np.empty(n_pix, np.int64)
    cart, arange = np.empty((n_pix, 3)), np.arange(n_pix)

    def plane(previous=None):
        return _remove_plane_into(
            xyz,
            buf.valid,
            buf.inliers,
            settings=DEFAULTS,
            remove_below=True,
            previous_plane=previous,
            require_plane=False,
            rng=np.random.default_rng(0),
        )

    fitted, _ = plane()
    valid = buf.valid.copy()

    def segmentation():  # labels, and the region pixels counting-sorted in the same pass
        return label_components_ordered(
            xyz,
            valid,
            True,
            np.float32(0.01),
            False,
            False,
            200,
            -1,
            buf.labels,
            buf.parent,
            order_buf,
        )

    starts = segmentation()
    n, m = len(starts) - 1, int(starts[-1])
    labels = buf.labels.copy()

    def signatures():  # as FrameRecognizer: gather the region pixels, then the kernels
        order = order_buf[:m].copy()
        points, colors = np.empty((m, 3), np.float32), np.empty((m, 3), np.uint8)
        gather_regions(xyz.reshape(-1, 3), frame.rgb.reshape(-1, 3), order, points, colors)
        return signatures_from_order(points, colors, arange[:m], starts, "si", cart)

    sigs = signatures()
    # "whole pipeline" is the depth-gap one, as its baselines; the default mode apart
    fresh = FrameRecognizer(model, reuse_plane=False, mode="depth-gap")
    stream = FrameRecognizer(model, mode="depth-gap")
    convex = FrameRecognizer(model, reuse_plane=False)
    stages = {
        "load": (lambda: read_pcd(frame.path), max(3, repeats // 5)),
        "back-projection": (lambda: backproject(frame.depth, KINECT_V1, out=xyz_out), repeats),
        "plane removal (fit)": (plane, repeats),
        "plane removal (reuse)": (lambda: plane(fitted), repeats),
        "segmentation": (segmentation, repeats),
        "signatures": (signatures, repeats),
        "classification": (lambda: label_sets(model, sigs), repeats),
        "whole pipeline": (lambda: fresh(frame.cloud), repeats),
        "whole pipeline (stream)": (lambda: stream(frame.cloud), repeats),
        "whole pipeline (convexity)": (lambda: convex(frame.cloud), repeats),
    }
    timed = {k: _timed(f, r) for k, (f, r) in stages.items()}
    timed["whole pipeline (convexity), CPU"] = _cpu_timed(lambda: convex(frame.cloud), repeats)
    timed["whole pipeline, CPU"] = _cpu_timed(lambda: fresh(frame.cloud), repeats)
    return timed, n, labels, valid


def _cpu_timed(fn, repeats):
    """(min, median) thread CPU ms of ``fn()`` (time waiting for a shared core not counted)."""
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.thread_time()
        fn()
        times.append(time.thread_time() - t0)
    return min(times) * 1e3, statistics.median(times) * 1e3


def _reference(frame, model, valid, repeats):
    """The plain numpy reference path: {stage: (min, median)} and its labels."""
    from rgbd_rbf.features import signatures_from_labels
    from rgbd_rbf.geometry import backproject_reference
    from rgbd_rbf.io import KINECT_V1
    from rgbd_rbf.segmentation.reference import (
        remove_support_plane_reference,
        segment_points_reference,
    )

    def seg(ok):
        return segment_points_reference(frame.xyz, ok, 0.01, min_size=200)

    def whole():
        keep = remove_support_plane_reference(frame.xyz)[0]
        sigs = signatures_from_labels(
            frame.xyz, frame.rgb, seg(keep & frame.finite), engine="numpy"
        )
        return model.predict_set(sigs), model.decision_function(sigs)

    labels = seg(valid)
    reps = max(3, repeats // 5)
    stages = {
        "back-projection": lambda: backproject_reference(frame.depth, KINECT_V1),
        "plane removal (fit)": lambda: remove_support_plane_reference(frame.xyz),
        "segmentation": lambda: seg(valid),
        "signatures": lambda: signatures_from_labels(frame.xyz, frame.rgb, labels, engine="numpy"),
        "whole pipeline": whole,
    }
    return {k: _timed(f, reps) for k, f in stages.items()}, labels


def _open3d(frame, valid, repeats, dbscan_repeats):
    """Open3D's route on the same frame, or {} when open3d is not installed."""
    try:
        import open3d as o3d
    except ImportError:
        return {}
    import numpy as np

    h, w = frame.depth.shape
    intrinsic = o3d.camera.PinholeCameraIntrinsic(w, h, 525.0, 525.0, 319.5, 239.5)
    image = o3d.geometry.Image(np.nan_to_num(frame.depth, nan=0.0).astype(np.float32))
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(frame.xyz[frame.finite]))
    rest = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(frame.xyz[valid]))
    reps = max(3, repeats // 5)
    out = {
        "back-projection": _timed(
            lambda: o3d.geometry.PointCloud.create_from_depth_image(
                image, intrinsic, depth_scale=1.0, depth_trunc=100.0
            ),
            reps,
        ),
        "plane removal (fit)": _timed(lambda: cloud.segment_plane(0.01, 3, 1000), reps),
        "segmentation": _timed(lambda: rest.cluster_dbscan(eps=0.01, min_points=1), dbscan_repeats),
    }
    out["whole pipeline"] = tuple(sum(out[k][i] for k in out) for i in (0, 1))
    return out


def _print_frame(name, n, same, ours, ref, o3d):
    print(f"\n### {name}  ({n} regions ≥ 200 px; identical to the numpy reference: {same})")
    head = f"| {'stage':24s} | {'min ms':>7s} | {'median ms':>9s} | {'numpy ref':>9s} | {'×':>6s}"
    print(head + (f" | {'Open3D':>9s} | {'×':>7s} |" if o3d else " |"))
    print("|" + "---|" * (7 if o3d else 5))
    for stage, (lo, med) in ours.items():
        base = stage.replace(" (stream)", "")
        cells = f"| {stage:24s} | {lo:7.2f} | {med:9.2f} | "
        cells += (
            f"{ref[base][1]:9.2f} | {ref[base][1] / med:6.1f}"
            if base in ref
            else (f"{'':9s} | {'':6s}")
        )
        if o3d:
            cells += (
                f" | {o3d[base][1]:9.1f} | {o3d[base][1] / med:7.0f}"
                if base in o3d
                else (f" | {'':9s} | {'':7s}")
            )
        print(cells + " |")


def _first_call(frame, model):
    """Milliseconds of the first recognize call in this process (numba cache load / compile)."""
    from rgbd_rbf.recognition.pipeline import recognize

    t0 = time.perf_counter()
    recognize(frame.cloud, model)
    return (time.perf_counter() - t0) * 1e3


# the child fits the model of `_model` first; only its first recognize call is timed
_COLD = """
import time
from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.datasets import synthetic_clusters
from rgbd_rbf.io import read_pcd
model = RBFSetClassifier().fit(*synthetic_clusters(seed=0))
cloud = read_pcd({path!r})
t0 = time.perf_counter()
from rgbd_rbf.recognition.pipeline import recognize
recognize(cloud, model)
print((time.perf_counter() - t0) * 1e3)
"""


def _cold_first_call(path):
    """Milliseconds of the first recognize call with an empty numba cache (a fresh clone)."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        code = _COLD.format(path=str(path))
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)  # fmt: skip
    return float(done.stdout.split()[-1])


def _memory(frame, model):
    """Peak Python-traced allocation (MiB) of one warm recognize call."""
    from rgbd_rbf.recognition.pipeline import recognize

    recognize(frame.cloud, model)
    tracemalloc.start()
    recognize(frame.cloud, model)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def _stream_fps(paths, model, rounds):
    """Frames per second of run_stream on frames in memory, and reading them from disk."""
    from rgbd_rbf.io import read_pcd
    from rgbd_rbf.recognition.stream import StreamStats, run_stream

    clouds = [read_pcd(p) for p in paths]
    stats = StreamStats()
    for _ in run_stream(clouds * rounds, model, stats=stats):
        pass
    from_disk = StreamStats()
    for _ in run_stream(paths, model, stats=from_disk):
        pass
    return stats, from_disk


def _training(n_per_class):
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.datasets import synthetic_clusters

    X, y = synthetic_clusters([n_per_class] * 10, seed=1)
    RBFSetClassifier().fit(X[:50], y[:50] % 2)  # compiled kernels loaded first
    t0 = time.perf_counter()
    RBFSetClassifier().fit(X, y)
    return len(X), time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 frames, few repeats, no training")
    parser.add_argument("--repeats", type=int, default=None, help="runs per stage (default 50)")
    parser.add_argument("--data", type=Path, default=DATA, help="the shared data folder")
    parser.add_argument("--no-open3d", action="store_true", help="skip the Open3D baselines")
    args = parser.parse_args(argv)
    _one_core()
    repeats = args.repeats or (10 if args.quick else 50)
    names = [PCL_SCENE, *(MOSD[:2] if args.quick else MOSD)]
    missing = [n for n in names if not (args.data / n).is_file()]
    if missing:
        print(f"benchmark frames not found under {args.data}: {missing}", file=sys.stderr)
        return 2

    t0 = time.perf_counter()
    import numpy as np

    import rgbd_rbf.recognition.pipeline  # noqa: F401

    import_ms = (time.perf_counter() - t0) * 1e3
    model = _model()
    frames = [Frame(args.data / n) for n in names]
    first_ms = _first_call(frames[0], model)
    have_o3d = not args.no_open3d and _has_open3d()
    print(
        f"# rgbd-rbf frame pipeline — one core (CPU 0), {repeats} repeats, "
        f"load average {os.getloadavg()[0]:.1f} at start"
    )
    print(
        f"python {sys.version.split()[0]}, numpy {np.__version__}; Open3D: "
        f"{_o3d_version() if have_o3d else 'not installed (pip install -e .[bench])'}"
    )
    print("ours: min and median ms; baselines: median ms, × = baseline median / ours median")
    print("segmentation includes sorting the region pixels; Open3D's whole pipeline is the sum")
    print("of its three stages (create_from_depth_image, segment_plane 1000 iterations,")
    print("cluster_dbscan eps=0.01 min_points=1 on the off-plane points)")
    summary = {}
    for frame, name in zip(frames, names, strict=True):
        ours, n, labels, valid = _ours(frame, model, repeats)
        ref, ref_labels = _reference(frame, model, valid, repeats)
        o3d = _open3d(frame, valid, repeats, 1 if args.quick else 2) if have_o3d else {}
        _print_frame(name, n, bool(np.array_equal(labels, ref_labels)), ours, ref, o3d)
        summary[name] = ours
    _print_targets(summary[PCL_SCENE])
    _print_extras(frames, model, names, import_ms, first_ms, args)
    return 0


def _has_open3d() -> bool:
    try:
        import open3d  # noqa: F401
    except ImportError:
        return False
    return True


def _o3d_version() -> str:
    import open3d

    return str(open3d.__version__)


def _print_targets(pcl):
    print("\n### targets, PCL scene, median ms")
    for stage, target in TARGETS_MS.items():
        med = pcl[stage][1]
        print(f"- {stage}: {med:.2f} (target ≤ {target}) {'met' if med <= target else 'NOT met'}")
    print(f"- whole pipeline on a stream (plane reused): {pcl['whole pipeline (stream)'][1]:.2f}")
    for name in ("whole pipeline (convexity)", "whole pipeline"):
        lo, med = pcl[f"{name}, CPU"]
        print(f"- {name}, thread CPU time: min {lo:.2f}, median {med:.2f}")


def _print_extras(frames, model, names, import_ms, first_ms, args):
    print("\n### first call, memory, stream")
    print(
        f"- import rgbd_rbf.recognition.pipeline: {import_ms:.0f} ms; first recognize call "
        "(numba cache "
        f"load, or compile on a fresh clone): {first_ms:.0f} ms"
    )
    if not args.quick:
        cold = _cold_first_call(frames[0].path)
        print(f"- first recognize call with an empty numba cache (compile): {cold:.0f} ms")
    print(
        f"- peak traced memory of one recognize call (PCL scene): "
        f"{_memory(frames[0], model):.1f} MiB"
    )
    paths = sorted((args.data / "osd-mosd-pcl" / "test").glob("*.pcd"))[: 5 if args.quick else 28]
    stats, from_disk = _stream_fps(paths, model, 2 if args.quick else 4)
    print(
        f"- stream of {stats.n_frames} mOSD test frames in memory: {stats.fps:.0f} frames/s "
        f"on one core (plane reused on {stats.plane_reused}); read from disk: "
        f"{from_disk.fps:.0f} frames/s"
    )
    print("\nper-stage summary of the in-memory stream (StreamStats.summary):")
    print(stats.summary())
    if not args.quick:
        n, sec = _training(10_000)
        print(f"\n- training RBFSetClassifier on {n:,} samples × 10 classes: {sec:.2f} s")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"- process peak resident memory (ru_maxrss, incl. baselines): {rss:.0f} MiB")


if __name__ == "__main__":
    sys.exit(main())
