"""Scoring recognized scene frames: labelled objects found, false label sets, per rotation."""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rgbd_rbf.evaluation.scenes._regions import Recognized
from rgbd_rbf.features import RegionGeometry

__all__ = [
    "FALSE_KINDS",
    "GEOMETRY_KINDS",
    "NOT_FOUND_KINDS",
    "Tally",
    "geometry_kind",
    "score_rotation",
    "summary",
    "tally",
]

SMALL, LOW = 0.08, 0.06  # metres: how the remaining false sets are described (report only)
FALSE_KINDS = ("background", "part", "wrong", "fragment", "support")
NOT_FOUND_KINDS = ("no region", "marked", "empty", "wrong")
GEOMETRY_KINDS = ("small", "low", "object-sized")


@dataclass
class Tally:
    """Counts of one rotation (or one group of its frames)."""

    frames: int = 0
    regions: int = 0
    marked: int = 0  # regions marked as background (not classified)
    objects: int = 0  # labelled objects that could be found (a classed object)
    found: int = 0
    lost: int = 0  # labelled objects whose region was marked
    unclassed: int = 0  # objects of classless mOSD scenes
    missed: int = 0  # labelled objects with no region (segmentation)
    found_any: int = 0  # desk: some region of the box holds the label
    false: Counter[str] = field(default_factory=Counter)
    not_found: Counter[str] = field(default_factory=Counter)  # why: marked, empty, wrong
    false_labels: Counter[str] = field(default_factory=Counter)  # the sets stated falsely
    false_geometry: Counter[str] = field(default_factory=Counter)  # of the unowned false ones

    def add(self, other: Tally) -> None:
        """Add another tally's counts to this one."""
        for name in ("frames", "regions", "marked", "objects", "found", "lost", "unclassed"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.missed += other.missed
        self.found_any += other.found_any
        for name in ("false", "not_found", "false_labels", "false_geometry"):
            getattr(self, name).update(getattr(other, name))

    def figures(self) -> dict[str, Any]:
        """Return the counts and their shares, as written to JSON."""
        false = sum(self.false.values())
        return {
            "frames": self.frames,
            "regions_per_frame": _ratio(self.regions, self.frames),
            "classified_per_frame": _ratio(self.regions - self.marked, self.frames),
            "objects": self.objects,
            "found": self.found,
            "found_share": _ratio(self.found, self.objects),
            "found_by_any_region_share": _ratio(self.found_any, self.objects),
            "not_found_kinds": {k: self.not_found[k] for k in NOT_FOUND_KINDS},
            "lost_to_marking": self.lost,
            "missed_by_segmentation": self.missed,
            "unclassed_objects": self.unclassed,
            "false_sets": false,
            "false_per_frame": _ratio(false, self.frames),
            "false_kinds": {k: self.false[k] for k in FALSE_KINDS},
            "false_labels": dict(self.false_labels.most_common()),
            "false_background_geometry": {k: self.false_geometry[k] for k in GEOMETRY_KINDS},
        }


def _ratio(a: float, b: float) -> float | None:
    return None if b == 0 else round(a / b, 4)


def tally(rec: Recognized, marked: np.ndarray) -> Tally:
    """Score one frame, the ``marked`` regions given the empty set.

    The scoring is stated in ``benchmarks/bench_scenes.py``'s docstring.
    """
    frame, n = rec.frame, len(rec.sets)
    sets = [() if m else s for s, m in zip(rec.sets, marked, strict=True)]
    out = Tally(frames=1, regions=n, marked=int(marked.sum()))
    labels = [b.label for b in frame.boxes] if frame.kind == "desk" else None
    classed = frame.kind == "desk" or bool(frame.label)
    n_objects = rec.n_truth
    if classed:
        out.objects, out.missed = n_objects, n_objects - int(rec.main.sum())
        out.not_found["no region"] = out.missed
    else:
        out.unclassed = n_objects
    held = set()  # boxes / objects some region of which holds the label
    for r in range(n):
        truth = "" if rec.owner[r] < 0 else (labels[rec.owner[r]] if labels else frame.label)
        if truth and truth in sets[r]:
            held.add(int(rec.owner[r]))
        if rec.main[r] and truth:
            out.found += truth in sets[r]
            out.lost += bool(marked[r])
            if truth not in sets[r]:
                why = "marked" if marked[r] else ("wrong" if sets[r] else "empty")
                out.not_found[why] += 1
        if not sets[r]:
            continue
        if rec.owner[r] < 0:
            kind = "background" if labels is not None else "support"
            out.false["fragment" if rec.fragment[r] else kind] += 1
            out.false_geometry[geometry_kind(rec.geometry, r)] += 1
        elif truth and truth not in sets[r]:
            out.false["wrong" if rec.main[r] else "part"] += 1
        else:
            continue
        out.false_labels["{" + ", ".join(sets[r]) + "}"] += 1
    out.found_any = len(held) if classed else 0
    return out


def geometry_kind(geometry: RegionGeometry, r: int) -> str:
    """Return what a falsely named region is like: small, low or object-sized (report only)."""
    if geometry.extent[r] < SMALL:
        return "small"  # longest side under 8 cm: a fragment, or a small object
    if geometry.top[r] < LOW:
        return "low"  # less than 6 cm above the support
    return "object-sized"


def score_rotation(name: str, recs: Sequence[Recognized], marks: Sequence[np.ndarray]) -> Any:
    """Return a rotation's figures, in all and per scene kind, the ``marks`` unclassified.

    ``marks``: one ``(R,)`` bool per recognized frame, the regions given the empty set.

    Examples
    --------
    >>> recs = []  # recognize_frames(model_path, rotation.frames, print)
    >>> score_rotation("desk:block1", recs, [])["all"]["frames"]
    0
    """
    total, groups = Tally(), dict[str, Tally]()
    for rec, marked in zip(recs, marks, strict=True):
        t = tally(rec, marked)
        total.add(t)
        groups.setdefault(rec.frame.kind, Tally()).add(t)
    return {
        "name": name,
        "all": total.figures(),
        "groups": {k: g.figures() for k, g in sorted(groups.items())},
    }


def summary(results: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Return the mean over rotations and the worst rotation of the two headline figures.

    ``results``: `score_rotation`'s figures of each rotation.

    Examples
    --------
    >>> block = lambda name, found, false: {"name": name, "all": {"found_share": found,
    ...                                     "false_per_frame": false}}
    >>> s = summary([block("desk:block1", 0.9, 1.0), block("desk:block2", 0.6, 0.5)])
    >>> s["found_share_worst_rotation"], s["false_per_frame_mean"]
    ('desk:block2', 0.75)
    """
    found = [r["all"]["found_share"] for r in results if r["all"]["found_share"] is not None]
    false = [r["all"]["false_per_frame"] for r in results]
    worst_found = min(results, key=lambda r: r["all"]["found_share"] or 0.0)
    worst_false = max(results, key=lambda r: r["all"]["false_per_frame"])
    return {
        "found_share_mean": round(float(np.mean(found)), 4) if found else None,
        "found_share_worst": worst_found["all"]["found_share"],
        "found_share_worst_rotation": worst_found["name"],
        "false_per_frame_mean": round(float(np.mean(false)), 4),
        "false_per_frame_worst": worst_false["all"]["false_per_frame"],
        "false_per_frame_worst_rotation": worst_false["name"],
    }
