"""Throttled warnings and the node's figures (bounded), without ROS."""

from __future__ import annotations

import numpy as np

from rgbd_rbf.ros._monitor import NodeMonitor, Throttle, diagnostic_array
from rgbd_rbf.ros.typestore import detection_typestore


def test_throttle_is_per_topic_and_problem():
    now = [0.0]
    t = Throttle(5.0, clock=lambda: now[0])
    assert t.allow(("/depth/image", "encoding"))
    assert t.allow(("/color/image", "encoding"))  # another topic
    assert not t.allow(("/depth/image", "encoding"))
    now[0] = 5.1
    assert t.allow(("/depth/image", "encoding"))
    assert t.suppressed == 1


def test_latency_window_is_bounded():
    m = NodeMonitor(window=10)
    for k in range(100_000):
        m.received()
        m.published(latency=0.001 * (k % 7))
    assert len(m.latencies) == 10
    figures = m.figures()
    assert figures["frames_in"] == figures["frames_out"] == 100_000
    assert np.isfinite(figures["latency_p95_ms"])


def test_figures_without_output_have_no_latency():
    figures = NodeMonitor().figures()
    assert figures["output_hz"] == 0 and np.isnan(figures["latency_p50_ms"])


def test_diagnostics_warn_while_dropping_and_serialize():
    store = detection_typestore()
    ok = diagnostic_array(1, "rgbd_rbf", {"dropped_frames": 0, "bad_messages": 0})
    warn = diagnostic_array(1, "rgbd_rbf", {"dropped_frames": 3, "bad_messages": 0})
    status = store.types["diagnostic_msgs/msg/DiagnosticStatus"]
    assert (ok.status[0].level, warn.status[0].level) == (status.OK, status.WARN)
    raw = store.serialize_cdr(warn, warn.__msgtype__)
    back = store.deserialize_cdr(raw, warn.__msgtype__)
    assert {kv.key: kv.value for kv in back.status[0].values}["dropped_frames"] == "3"
