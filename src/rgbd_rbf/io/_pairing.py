"""Depth and colour images of a recording paired by header stamp, and why none paired.

Messages arrive in bag-time order; a depth image is decided once a colour image later than its
stamp + tolerance has arrived (or the recording ends), so only a few messages are buffered,
and the counts kept for the end-of-recording report are three integers and a gap.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from typing import Any

from ..errors import InputError

__all__ = ["Pairer", "no_depth_images"]


class Pairer:
    """Pairs each depth message with the nearest colour message within ``tolerance_ns``.

    Examples
    --------
    >>> pairer = Pairer(20_000_000)
    >>> pairer.add_depth(1_000_000_000, "d1"); pairer.add_color(1_005_000_000, "c1")
    >>> list(pairer.ready(final=True)), pairer.n_paired
    ([(1000000000, 'd1', 'c1')], 1)
    """

    def __init__(self, tolerance_ns: int) -> None:
        self.tol = tolerance_ns
        self.depths: deque[tuple[int, Any]] = deque()
        self.colors: deque[tuple[int, Any]] = deque()
        self.n_depth = self.n_color = self.n_paired = 0
        self.nearest_ns: int | None = None  # closest colour stamp to an unpaired depth image
        self._dropped: int | None = None  # stamp of the last colour image let go

    def add_depth(self, stamp_ns: int, msg: Any) -> None:
        """Buffer a depth image stamped ``stamp_ns``."""
        self.n_depth += 1
        self.depths.append((stamp_ns, msg))

    def add_color(self, stamp_ns: int, msg: Any) -> None:
        """Buffer a colour image stamped ``stamp_ns``."""
        self.n_color += 1
        self.colors.append((stamp_ns, msg))

    def ready(self, final: bool) -> Iterator[tuple[int, Any, Any]]:
        """Yield ``(stamp_ns, depth, colour)`` for every depth image decided so far."""
        while self.depths:
            stamp, depth = self.depths[0]
            if not final and (not self.colors or self.colors[-1][0] <= stamp + self.tol):
                return  # a nearer colour image may still come
            self.depths.popleft()
            while self.colors and self.colors[0][0] < stamp - self.tol:
                self._dropped = self.colors.popleft()[0]  # too old for every later depth image
            near = [(abs(t - stamp), c) for t, c in self.colors if abs(t - stamp) <= self.tol]
            if near:
                self.n_paired += 1
                yield stamp, depth, min(near, key=lambda pair: pair[0])[1]
            else:
                self._note_gap(stamp)

    def _note_gap(self, stamp: int) -> None:
        stamps = [t for t, _ in self.colors] + (
            [self._dropped] if self._dropped is not None else []
        )
        if stamps:
            gap = min(abs(t - stamp) for t in stamps)
            self.nearest_ns = gap if self.nearest_ns is None else min(self.nearest_ns, gap)

    def unpaired(self, path: Any, depth_topic: str, color_topic: str) -> InputError | None:
        """Return the error of a recording whose depth images never found a colour image.

        None when one pair was made (a depth image without colour near it is skipped, as
        documented); otherwise one line naming the recording, both topics, the counts and,
        when both topics hold images, how far apart the nearest were.

        Examples
        --------
        >>> pairer = Pairer(20_000_000)
        >>> pairer.add_depth(1_000_000_000, "d"); pairer.add_color(1_500_000_000, "c")
        >>> _ = list(pairer.ready(final=True))
        >>> print(pairer.unpaired("x.bag", "/depth", "/rgb"))  # doctest: +NORMALIZE_WHITESPACE
        x.bag: no depth image on /depth had a colour image on /rgb within ±20 ms (the
        tolerance; --tolerance on the command line): 1 depth and 1 colour image(s), the
        nearest 500 ms apart; raise the tolerance, or name the colour topic recorded with
        this depth
        """
        if self.n_paired:
            return None
        if not self.n_depth:
            return no_depth_images(path, depth_topic)
        where = f"{path}: no depth image on {depth_topic} had a colour image on {color_topic}"
        if not self.n_color:
            return InputError(
                f"{where}: the recording holds {self.n_depth} depth image(s) and no colour "
                "image on that topic; name the colour topic recorded with this depth"
            )
        nearest = "" if self.nearest_ns is None else f", the nearest {_ms(self.nearest_ns)} apart"
        return InputError(
            f"{where} within ±{_ms(self.tol)} (the tolerance; --tolerance on the command line): "
            f"{self.n_depth} depth and {self.n_color} colour image(s){nearest}; raise the "
            "tolerance, or name the colour topic recorded with this depth"
        )


def no_depth_images(path: Any, depth_topic: str) -> InputError:
    """Return the error of a recording whose depth topic holds no message.

    Examples
    --------
    >>> print(no_depth_images("x.bag", "/depth"))
    x.bag: the recording holds no image on its depth topic /depth
    """
    return InputError(f"{path}: the recording holds no image on its depth topic {depth_topic}")


def _ms(ns: int) -> str:
    """``20 ms``, ``0.5 ms``, ``3600000 ms``: a stamp difference for people."""
    ms = ns / 1e6
    return f"{ms:.0f} ms" if ms >= 10 else f"{ms:.3g} ms"
