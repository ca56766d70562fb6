"""The live node's health in bounded memory: rates, drops, latency; throttled warnings.

`NodeMonitor` counts what came in, what went out and what was dropped, keeps the latest
``window`` latencies (stamp → publish) and gives the figures of a
``diagnostic_msgs/DiagnosticArray`` once a second. `Throttle` lets one warning line per topic
and problem through every ``period`` seconds.
"""

from __future__ import annotations

from collections import deque
from time import monotonic
from typing import Any

import numpy as np

from rgbd_rbf.ros.messages import header
from rgbd_rbf.ros.typestore import detection_typestore

__all__ = ["DIAGNOSTIC_ARRAY", "NodeMonitor", "SequenceGaps", "Throttle", "diagnostic_array"]

DIAGNOSTIC_ARRAY = "diagnostic_msgs/msg/DiagnosticArray"


class Throttle:
    """At most one line per key every ``period`` seconds (the keys are the node's problems).

    Examples
    --------
    >>> clock = iter([0.0, 1.0, 6.0])
    >>> t = Throttle(5.0, clock=lambda: next(clock))
    >>> [t.allow(("depth/image", "encoding")) for _ in range(3)]
    [True, False, True]
    """

    def __init__(self, period: float = 5.0, clock: Any = monotonic) -> None:
        self.period = period
        self.clock = clock
        self.last: dict[tuple[str, str], float] = {}
        self.suppressed = 0

    def allow(self, key: tuple[str, str]) -> bool:
        """Whether a line for ``key`` may be logged now."""
        now = self.clock()
        last = self.last.get(key)
        if last is not None and now - last < self.period:
            self.suppressed += 1
            return False
        if len(self.last) > 256:  # keys are (topic, problem kind): few; a bound all the same
            self.last.clear()
        self.last[key] = now
        return True


class SequenceGaps:
    """Messages a subscription never saw: gaps in the publisher's sequence numbers.

    With queue depth 1 DDS keeps only the newest message while the node is busy; the ones it
    overwrote show as gaps in ``publication_sequence_number``. A number that does not grow
    (another publisher, a restarted driver) starts the count again.

    Examples
    --------
    >>> gaps = SequenceGaps()
    >>> [gaps.add(n) for n in (1, 2, 5, 6, 1, 3)]
    [0, 0, 2, 0, 0, 1]
    """

    def __init__(self) -> None:
        self.last: int | None = None

    def add(self, number: int | None) -> int:
        """Take a message's sequence number; return how many were missed before it."""
        if number is None:
            return 0
        missed = 0 if self.last is None or number <= self.last else number - self.last - 1
        self.last = number
        return missed


class NodeMonitor:
    """Counters and a bounded latency window; the per-second rates.

    Parameters
    ----------
    window : int, default 300
        Latest latencies kept for the percentiles (10 s at 30 Hz).

    Examples
    --------
    >>> m = NodeMonitor(window=3)
    >>> for k in range(5):
    ...     m.received()
    ...     m.published(latency=0.01 * (k + 1))
    >>> m.dropped(2)
    >>> figures = m.figures(now=m.since + 2.0)
    >>> figures["input_hz"], figures["output_hz"], figures["dropped_frames"]
    (2.5, 2.5, 2)
    >>> round(figures["latency_p50_ms"], 3), len(m.latencies)
    (40.0, 3)
    """

    def __init__(self, window: int = 300) -> None:
        self.latencies: deque[float] = deque(maxlen=window)
        self.pipeline: deque[float] = deque(maxlen=window)
        self.n_in = self.n_out = self.n_dropped = self.n_bad = 0
        self.since = monotonic()
        self._last = (self.since, 0, 0)

    def received(self, n: int = 1) -> None:
        """Count input frames: pairs that reached the node, or ones DDS dropped before."""
        self.n_in += n

    def dropped(self, n: int = 1) -> None:
        """Count frames dropped unanswered (a newer one arrived first, or no partner came)."""
        self.n_dropped += n

    def rejected(self) -> None:
        """Count a bad message, skipped."""
        self.n_bad += 1

    def published(self, latency: float, pipeline: float = np.nan) -> None:
        """Count detections sent ``latency`` s after their input's stamp, ``pipeline`` s of work.

        ``pipeline`` is the node's own time on the frame: decoding, recognition, tracking and
        the messages (what the latency cannot go below).
        """
        self.n_out += 1
        self.latencies.append(latency)
        self.pipeline.append(pipeline)

    def figures(self, now: float | None = None) -> dict[str, float]:
        """Rates since the last call, totals, and latency percentiles (ms) of the window."""
        now = monotonic() if now is None else now
        t0, in0, out0 = self._last
        span = max(now - t0, 1e-9)
        self._last = (now, self.n_in, self.n_out)
        p50, p95 = _percentiles(self.latencies)
        w50, w95 = _percentiles(self.pipeline)
        return {
            "input_hz": (self.n_in - in0) / span,
            "output_hz": (self.n_out - out0) / span,
            "frames_in": self.n_in,
            "frames_out": self.n_out,
            "dropped_frames": self.n_dropped,
            "bad_messages": self.n_bad,
            "latency_p50_ms": float(p50),
            "latency_p95_ms": float(p95),
            "pipeline_p50_ms": float(w50),
            "pipeline_p95_ms": float(w95),
        }


def _percentiles(seconds: deque[float]) -> tuple[float, float]:
    """p50 and p95 in milliseconds (NaN when empty)."""
    ms = np.asarray(seconds, dtype=np.float64) * 1e3
    ms = ms[np.isfinite(ms)]
    if not ms.size:
        return np.nan, np.nan
    p50, p95 = np.percentile(ms, [50, 95])
    return float(p50), float(p95)


def _value(v: float) -> str:
    return f"{v:.1f}" if isinstance(v, float) else str(v)


def diagnostic_array(stamp_ns: int, node_name: str, figures: dict[str, float]) -> Any:
    """Return the ``DiagnosticArray`` of one report: one status, the figures as key/value pairs.

    The level is WARN while frames are being dropped or bad messages arrive, OK otherwise.

    Examples
    --------
    >>> msg = diagnostic_array(0, "rgbd_rbf", {"dropped_frames": 0, "input_hz": 30.0})
    >>> s = msg.status[0]
    >>> s.name, s.level, [(kv.key, kv.value) for kv in s.values]
    ('rgbd_rbf: recognizer', 0, [('dropped_frames', '0'), ('input_hz', '30.0')])
    """
    t = detection_typestore().types
    status_type = t["diagnostic_msgs/msg/DiagnosticStatus"]
    values = [t["diagnostic_msgs/msg/KeyValue"](key=k, value=_value(v)) for k, v in figures.items()]
    warn = figures.get("dropped_frames", 0) or figures.get("bad_messages", 0)
    level = status_type.WARN if warn else status_type.OK
    message = "dropping frames or skipping bad messages" if warn else "ok"
    status = status_type(
        level=level,
        name=f"{node_name}: recognizer",
        message=message,
        hardware_id=node_name,
        values=values,
    )
    return t[DIAGNOSTIC_ARRAY](header=header(stamp_ns, ""), status=[status])
