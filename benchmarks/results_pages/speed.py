"""Speed and long runs: start-up, kernels, the C baseline, the soaks."""

from __future__ import annotations

from collections.abc import Callable

from .core import (
    Column,
    Node,
    Row,
    by_key,
    col,
    count,
    derived,
    fig,
    ms,
    paragraphs,
    table,
    table_of,
    text,
)


def seconds(digits: int) -> Callable[[Node], str]:
    """Seconds with ``digits`` decimals and the unit."""
    return lambda node: f"{fig(node, digits)} s"


def render_startup(data: Node) -> str:
    return paragraphs(
        f"Each case a fresh process, {count(data['runs'])} interleaved rounds after a warm-up; "
        f"load average {fig(data['load_average'], 1)}; `rgbd-rbf compile` took "
        f"{fig(data['compile_s'], 1)} s in that run. CPU time is the process's user + system "
        "time; the `(jit)` cases are the same commands with `RGBD_RBF_KERNELS=jit`.",
        by_key(
            data["cases"],
            "case",
            [
                col("median wall", seconds(3), "median_s"),
                col("p90", seconds(3), "p90_s"),
                col("× `python -c pass`", lambda n: fig(n, 1), "ratio_to_python"),
                col("median CPU", seconds(3), "median_cpu_s"),
            ],
        ),
    )


def headline_startup(data: Node) -> list[Row]:
    frame, jit = data["cases"]["classify frame"], data["cases"]["classify frame (jit)"]
    return [
        Row(
            "`rgbd-rbf classify` of one RGB-D frame, start to finish (compiled kernels)",
            f"{fig(frame['median_s'], 2)} s median ({fig(jit['median_s'], 2)} s just in time)",
            f"p90 {fig(frame['p90_s'], 2)} s at load {fig(data['load_average'], 1)}",
        )
    ]


def milliseconds(node: Node) -> str:
    """Milliseconds (already in ms) with one decimal and the unit."""
    return f"{fig(node, 1)} ms"


def render_kernels(data: Node) -> str:
    return paragraphs(
        f"CPU time per frame of the frame recogniser, compiled and just-in-time kernels in "
        f"alternating child processes, {count(data['rounds'])} rounds of "
        f"{count(data['repeats'])} repeats, answers checked equal; load average "
        f"{fig(data['load_average'], 1)}.",
        by_key(
            data["frames_ms"],
            "frame",
            [
                col("compiled", milliseconds, "compiled"),
                col("just in time", milliseconds, "jit"),
                col("compiled / just in time", fig, "ratio"),
            ],
        ),
    )


def times_c(node: Node) -> str:
    """A ratio to the C single pass, ``2.5×``."""
    return f"{fig(node, 2)}×"


def render_speed(data: Node, previous: Node) -> str:
    frames = data["frames"]
    rows = [
        col("C single pass", milliseconds, "c_single_pass_ms"),
        col("default", milliseconds, "default/cpu_ms/median"),
        col("default / C", times_c, "default/over_c"),
        col("depth-gap", milliseconds, "depth_gap/cpu_ms/median"),
        col("depth-gap / C", times_c, "depth_gap/over_c"),
        col("regions", count, "default/regions"),
    ]
    stages = [
        col(head, milliseconds, f"default/stages_cpu_ms/{key}")
        for head, key in (
            ("back-projection", "backprojection"),
            ("supports", "supports"),
            ("regions", "regions"),
            ("signatures", "signatures"),
            ("classifier", "classification"),
        )
    ]
    parts = [
        "CPU time on one core (the process pinned to the first CPU), median of "
        f"{count(data['rounds'])} rounds × {count(data['repeats'])} calls per frame; the C "
        "program (back-projection, four-connected depth-gap components, per-region PCA box, "
        "optimised by the system C compiler without fast-math) and ours alternate round by "
        "round on the same depth images. Load average "
        f"{fig(data['load_before']['1min'], 1)} at the start, "
        f"{fig(data['load_after']['1min'], 1)} at the end. Whole `FrameRecognizer` call, "
        "depth image to classified regions, a fresh support fit every frame:",
        by_key(frames, "frame", rows),
        "The default mode's stages, each called alone (CPU ms, median):",
        by_key(frames, "frame", stages),
    ]
    if data["lccp"].value:
        parts += [
            "Segmentation (supports + regions) against PCL supervoxels + LCCP on the points "
            "our supports leave (LCCP: the minimum of its repeats):",
            by_key(
                frames,
                "frame",
                [
                    col("ours", milliseconds, "segmentation_cpu_ms/with_supports"),
                    col("regions alone", milliseconds, "segmentation_cpu_ms/regions"),
                    col("PCL LCCP", milliseconds, "lccp_cpu_ms"),
                    col("ours / LCCP", fig, "segmentation_over_lccp"),
                ],
            ),
        ]
    parts += [
        f"The same benchmark on the previous code (`bench_speed_previous.json`: the same "
        f"command in a checkout of commit {text(previous['commit'])} with `--output`), run "
        "minutes apart on the same machine, load average "
        f"{fig(previous['load_before']['1min'], 1)}: the C pass's own time moves with the "
        "machine's state from run to run, so the ratios of one code are compared only within "
        "such a pair of runs.",
        table_of(
            [(key, node, previous["frames"][key.value]) for key, node in frames.items()],
            [
                ("frame", lambda r: text(r[0])),
                ("previous: C", lambda r: milliseconds(r[2]["c_single_pass_ms"])),
                ("previous: default / C", lambda r: times_c(r[2]["default"]["over_c"])),
                ("now: C", lambda r: milliseconds(r[1]["c_single_pass_ms"])),
                ("now: default / C", lambda r: times_c(r[1]["default"]["over_c"])),
            ],
        ),
    ]
    return paragraphs(*parts)


def headline_speed(data: Node, previous: Node) -> list[Row]:
    pcl = data["frames"]["pcl-kinect"]
    target = data["targets"]["default_over_c"]
    return [
        Row(
            "Default recognition of a frame against a single-pass C program, same run, one core "
            "(PCL Kinect scene)",
            f"{times_c(pcl['default']['over_c'])} the C program's CPU time "
            f"({milliseconds(pcl['default']['cpu_ms']['median'])}); target "
            f"{times_c(target['target'])}",
            f"worst frame {times_c(target['worst_frame'])}, load "
            f"{fig(data['load_before']['1min'], 1)}; the previous code minutes apart "
            f"{times_c(previous['frames']['pcl-kinect']['default']['over_c'])} (C pass "
            f"{milliseconds(previous['frames']['pcl-kinect']['c_single_pass_ms'])})",
        )
    ]


def start_end(start: str, end: str, digits: int = 1) -> Callable[[Node], str]:
    """``a → b`` of two entries of one object."""
    return lambda node: f"{fig(node[start], digits)} → {fig(node[end], digits)}"


WATCH_SOAK_ROWS: list[Column] = [
    ("frames", lambda d: count(d["frames"])),
    ("median ms per frame, start → end", start_end("start_p50_ms", "end_p50_ms")),
    ("p99 ms per frame, start → end", start_end("start_p99_ms", "end_p99_ms")),
    ("CPU ms per frame, start → end", start_end("start_cpu_ms_per_frame", "end_cpu_ms_per_frame")),
    ("resident MiB, after warm-up → end", start_end("rss_after_warmup_mib", "rss_end_mib")),
    ("tracks closed", lambda d: count(d["tracks_closed"])),
    ("tracks open at the end", lambda d: count(d["open_at_end"])),
]


def render_soak(watch_jit: Node, watch_compiled: Node, library: Node) -> str:
    library_rows: list[Column] = [
        ("frames", lambda d: count(d["frames"])),
        ("objects", lambda d: count(d["objects"])),
        (
            "median / p99 / max per frame",
            lambda d: " / ".join(ms(d[key]) for key in ("p50_s", "p99_s", "max_s")),
        ),
        (
            "median, first tenth → last tenth",
            lambda d: f"{ms(d['first_tenth_p50_s'])} → {ms(d['last_tenth_p50_s'])}",
        ),
        ("resident MB, after warm-up → end", start_end("rss_after_warmup_mb", "rss_end_mb")),
    ]
    return paragraphs(
        "One process each; memory and time per frame must stay flat (bounded state). `watch`: a "
        "folder of real Kinect PCD frames (the PCL scene and mOSD test frames, in blocks so that "
        "tracks close); start = frames "
        f"{count(watch_compiled['start_frames'][0])}–{count(watch_compiled['start_frames'][1])}, "
        f"end = frames {count(watch_compiled['end_frames'][0])}–"
        f"{count(watch_compiled['end_frames'][1])}. The library run: `recognize` on real frames "
        "with sensor-like noise, holes and empty frames.",
        table_of(
            WATCH_SOAK_ROWS,
            [
                ("`rgbd-rbf watch` on real Kinect frames", lambda row: row[0]),
                ("just in time", lambda row: row[1](watch_jit)),
                ("compiled", lambda row: row[1](watch_compiled)),
            ],
        ),
        *filter(None, [render_watch_trend(watch_compiled)]),
        table_of(
            library_rows,
            [
                ("frame recogniser on noisy real frames (library)", lambda row: row[0]),
                ("", lambda row: row[1](library)),
            ],
        ),
    )


def _block_row(data: Node, name: str, i: int) -> list[str]:
    """One block of a watch soak: where it starts, CPU ms and p50 per frame, load average."""
    keys = ("block_cpu_ms_per_frame", "block_p50_ms", "block_load_avg_1min")
    first = count(data["block_first_frames"][i])
    return [name, first, *(fig(data[key][i], 1 if key != keys[2] else 2) for key in keys)]


def _block_extremes(data: Node, op: str) -> list[str]:
    """The lowest or highest block figures of a watch soak (each column on its own)."""
    keys = ("block_cpu_ms_per_frame", "block_p50_ms", "block_load_avg_1min")
    name = "lowest block" if op == "min" else "highest block"
    cells = [fig(derived(op, list(data[key])), 1 if key != keys[2] else 2) for key in keys]
    return [name, "–", *cells]


def render_watch_trend(data: Node) -> str:
    """The trend of a watch soak over its blocks and the fresh process beside its end."""
    if data.get("block_cpu_ms_per_frame") is None:
        return ""
    n = len(data["block_first_frames"].value)
    rows = [_block_row(data, "first block (the start window)", 0)]
    rows += [_block_row(data, "middle block", n // 2), _block_row(data, "last block", n - 1)]
    rows += [_block_extremes(data, "min"), _block_extremes(data, "max")]
    head = ["block", "from frame", "CPU ms per frame", "p50 ms", "load average, one minute"]
    trend = (
        f"The compiled run block by block ({count(data['block_frames'])} frames each after the "
        "warm-up, the same scene mix in each; the load average is the machine's, this run "
        "included, when the block ends). Least-squares slope over the blocks: CPU "
        f"{fig(data['cpu_slope_ms_per_10k_frames'], 2)} ms per frame, p50 "
        f"{fig(data['p50_slope_ms_per_10k_frames'], 2)} ms, per ten thousand frames."
    )
    parts = [trend, table(head, rows)]
    if data.get("fresh_start_cpu_ms_per_frame") is not None:
        parts.append(
            "The start window again in a fresh process, right after the run "
            f"({fig(data['fresh_minutes_after_end'], 1)} min after the end window): CPU "
            f"{fig(data['fresh_start_cpu_ms_per_frame'], 1)} ms per frame, p50 "
            f"{fig(data['fresh_start_p50_ms'], 1)} ms, load average "
            f"{fig(data['fresh_load_avg_1min'], 2)}; the long run's end window: CPU "
            f"{fig(data['end_cpu_ms_per_frame'], 1)} ms, p50 {fig(data['end_p50_ms'], 1)} ms, "
            f"load average {fig(data['end_load_avg_1min'], 2)}; its own start window: "
            f"CPU {fig(data['start_cpu_ms_per_frame'], 1)} ms, p50 "
            f"{fig(data['start_p50_ms'], 1)} ms."
        )
    return paragraphs(*parts)


def headline_soak(watch_jit: Node, watch_compiled: Node, library: Node) -> list[Row]:
    data = watch_compiled
    return [
        Row(
            f"`rgbd-rbf watch`, {count(data['frames'])} real frames in one process",
            f"median {start_end('start_p50_ms', 'end_p50_ms')(data)} ms per frame, "
            f"{start_end('rss_after_warmup_mib', 'rss_end_mib', 0)(data)} MiB"
            + _fresh_beside_end(data),
            f"p99 {fig(data['end_p99_ms'], 1)} ms at the end",
        )
    ]


def _fresh_beside_end(data: Node) -> str:
    """The fresh process's start window beside the long run's end, when the run has one."""
    if data.get("fresh_start_p50_ms") is None:
        return ""
    return (
        f"; the start window in a fresh process right after it: "
        f"{fig(data['fresh_start_p50_ms'], 1)} ms"
    )
