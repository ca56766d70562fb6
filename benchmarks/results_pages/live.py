"""The live ROS 2 node: answers under a camera stream, stopping."""

from __future__ import annotations

from .core import Column, Node, Row, count, fig, paragraphs, table_of, text


def _p50_p95(node: Node) -> str:
    return f"{fig(node['p50'], 1)} / {fig(node['p95'], 1)}"


ROS_NODE_BLOCKS: list[Column] = [
    ("input frames from", lambda b: count(b["first_frame"])),
    ("answers / s", lambda b: fig(b["output_hz"], 2)),
    ("latency p50 / p95, ms", lambda b: _p50_p95(b["latency_ms"])),
    ("node's own time p50 / p95, ms", lambda b: _p50_p95(b["node_pipeline_ms"])),
    ("target: p95 latency ≤, ms", lambda b: fig(b["target_latency_p95_ms"], 1)),
    ("met", lambda b: "yes" if b["target_met"].value else "no"),
    ("node resident MiB", lambda b: fig(b["rss_mib"], 1)),
]


def render_ros_node(data: Node) -> str:
    return paragraphs(
        f"`rgbd-rbf node` pinned to one core, fed {count(data['frames_in'])} real frames (the "
        f"shipped desk frames in turn) at {fig(data['input_hz'], 0)} Hz over DDS on the "
        f"loopback: {count(data['answers'])} answered in {fig(data['seconds'], 0)} s "
        f"({fig(data['output_hz'], 2)} per second), {count(data['dropped'])} dropped, none "
        "queued. Latency is the arrival of `detections` at a subscriber minus the input's "
        "stamp; the node's own time per frame (decoding, recognition, tracking, messages) is "
        "what it reports on `/diagnostics` (over its latest answers). Target, per block of input "
        f"frames: p95 latency ≤ the node's own p95 + {fig(data['target_margin_ms'], 0)} ms — "
        f"met in {count(data['blocks_meeting_target'])} of {count(data['n_blocks'])} blocks; "
        "the median over the blocks of (latency − own time) at p50 is "
        f"{fig(data['latency_minus_own_time_p50_ms_median'], 1)} ms. Resident memory "
        f"{fig(data['rss_mib_first_last'][0], 1)} → {fig(data['rss_mib_first_last'][1], 1)} MiB "
        f"over the run; load average at the end {fig(data['load_average_at_end'][0], 1)} on "
        f"{count(data['cpus'])} cores (the machine was shared: the rate follows the load).",
        table_of(data["blocks"], ROS_NODE_BLOCKS),
    )


NODE_STOP_RUNS: list[Column] = [
    ("signal", lambda r: text(r["signal"])),
    ("signal → exit, s", lambda r: fig(r["seconds"], 3)),
    ("exit code", lambda r: count(r["exit_code"])),
]


def render_node_stop(data: Node) -> str:
    return paragraphs(
        "`rgbd-rbf node` stopped by a signal while a camera streams the shipped desk frame "
        "into it over DDS on the loopback (rate and protocol: the benchmark's docstring; a "
        "row per run): at most "
        f"{fig(data['max_seconds'], 3)} s from the signal to the process's exit (median "
        f"{fig(data['median_seconds'], 3)} s; target {fig(data['target_seconds'], 0)} s), "
        f"every run exited cleanly: {'yes' if data['all_exit_0'].value else 'no'}. Load "
        f"average {fig(data['load_average_before'][0], 1)} on {count(data['cpus'])} cores.",
        table_of(data["runs"], NODE_STOP_RUNS),
    )


def headline_ros_node(data: Node) -> list[Row]:
    return [
        Row(
            f"`rgbd-rbf node` on one core, {fig(data['input_hz'], 0)} Hz camera, "
            f"{count(data['frames_in'])} frames",
            f"{fig(data['output_hz'], 2)} answers/s, the rest dropped; latency − own time "
            f"{fig(data['latency_minus_own_time_p50_ms_median'], 1)} ms at p50",
            f"memory {fig(data['rss_mib_first_last'][0], 0)} → "
            f"{fig(data['rss_mib_first_last'][1], 0)} MiB; p95 target met in "
            f"{count(data['blocks_meeting_target'])} of {count(data['n_blocks'])} blocks",
        )
    ]
