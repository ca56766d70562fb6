"""Scene honesty inside the training sides: desk blocks held out within each desk rotation.

A classifier rule that reads only the shift protocol's inner folds cannot see what a robot at a
cluttered desk sees: regions of no labelled object (papers, the laptop, cables) that a looser
threshold names. ``benchmarks/bench_scenes.py`` measures that on each desk block with a model
trained without it; a rule must not read those blocks. Here each of its desk rotations keeps
its tested block out of everything, and each *other* block is held out in turn from a model
trained on the rest (:func:`desk_validation_pairs`): labelled objects found and false label
sets per frame on the held-out block (:func:`scene_holdout_figures`), the regions marked by
the package's hand-set background tests (`rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`, the same
for every candidate). :func:`with_scene_term` adds the scene targets' shortfall to a rule's
loss; :func:`select_with_scenes` is ``select_with_instances`` with that term.
"""

from __future__ import annotations

import functools
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.evaluation.baseline_rules import run_rule
from rgbd_rbf.evaluation.instance_rules import (
    instance_selection_markdown,
    select_with_instances,
)
from rgbd_rbf.evaluation.protocol import fit_like_train
from rgbd_rbf.evaluation.selection import earliest_best

if TYPE_CHECKING:
    from rgbd_rbf.datasets import Rotation
    from rgbd_rbf.evaluation.protocol import LabelledTable

__all__ = [
    "FALSE_PER_FRAME_TARGET",
    "FOUND_TARGET",
    "DeskPair",
    "desk_validation_pairs",
    "scene_holdout_figures",
    "scene_selection_markdown",
    "select_with_scenes",
    "with_scene_term",
    "write_scene_rule",
]

FOUND_TARGET = 0.90
"""The desk target: at least this share of labelled objects found."""

FALSE_PER_FRAME_TARGET = 0.5
"""The desk target: at most this many false label sets per frame."""


@dataclass(frozen=True)
class DeskPair:
    """One held-out desk block inside one desk rotation's training side.

    ``outer`` names the rotation (its block is out of every fit), ``frames`` the held-out
    block's frame numbers; a desk row trains only when its frame number lies more than
    ``gap`` from both blocks.

    Examples
    --------
    >>> pair = DeskPair("desk:block1", "desk:block2", (5, 7), ((0, 4), (4, 8)))
    >>> pair.name, pair.trains(9)
    ('desk:block1/desk:block2', True)
    """

    outer: str
    inner: str
    frames: tuple[int, ...]
    excluded: tuple[tuple[int, int], ...]  # (lo, hi) frame numbers out of the fit, inclusive

    @property
    def name(self) -> str:
        """``"<outer>/<inner>"``."""
        return f"{self.outer}/{self.inner}"

    def trains(self, number: int | None) -> bool:
        """Whether a row of this desk frame number (None: not a desk row) may train.

        Examples
        --------
        >>> DeskPair("a", "b", (5,), ((0, 6),)).trains(6), DeskPair("a", "b", (5,), ()).trains(6)
        (False, True)
        """
        return number is None or not any(lo <= number <= hi for lo, hi in self.excluded)


def desk_validation_pairs(numbers: Sequence[Sequence[int]], gap: int) -> list[DeskPair]:
    """Return every (tested block, held-out block) pair of the desk blocks' frame numbers.

    Parameters
    ----------
    numbers : sequence of (n_b,) int sequences
        The frame numbers of each desk block, in order (``bench_scenes``'s blocks).
    gap : int
        Frame numbers either side of a block left out of the fit, as for the tested block.

    Examples
    --------
    >>> pairs = desk_validation_pairs([[1, 3], [5, 7], [9, 11]], gap=1)
    >>> [p.name for p in pairs][:2], pairs[0].frames
    (['desk:block1/desk:block2', 'desk:block1/desk:block3'], (5, 7))
    >>> pairs[0].trains(3), pairs[0].trains(10), pairs[0].trains(None)
    (False, True, True)
    """
    out = []
    spans = [(min(b) - gap, max(b) + gap) for b in numbers]
    for b, _ in enumerate(numbers):
        for c, held in enumerate(numbers):
            if c == b:
                continue
            out.append(
                DeskPair(f"desk:block{b + 1}", f"desk:block{c + 1}", tuple(int(n) for n in held),
                         (spans[b], spans[c]))
            )  # fmt: skip
    return out


def _desk_number(view: str) -> int | None:
    return int(view.rsplit("_", 1)[1]) if view.startswith("desk_1_") else None


def scene_holdout_figures(
    candidates: Sequence[dict[str, Any]],
    data: str | Path,
    log: Callable[[str], None],
    *,
    surface: bool = False,
) -> dict[str, Any]:
    """Return each candidate's desk figures on every :func:`desk_validation_pairs` pair.

    The desk frames are recognized once (regions, signatures, geometry and roles do not depend
    on the model); per pair and candidate, the candidate is fitted as ``rgbd-rbf train`` does
    (`fit_like_train`) on every labelled object of the ``all`` layout whose desk frame trains
    (the probe classes never), and its label sets replace the regions' sets. Only the
    rotations' training sides are read: no tested block ever enters a pair.

    With ``surface``, the signatures carry the five surface cues (the frames recognized by a
    model of those settings, the table computed with them): a candidate with a ``"surface"``
    group reads all 17 columns, the others the first 12, of the same regions.

    Returns
    -------
    dict
        ``pairs`` (names), and ``candidates``: per candidate, per pair, ``found_share`` and
        ``false_per_frame`` (`rgbd_rbf.evaluation.scenes.score_rotation`'s figures).

    Examples
    --------
    >>> out = scene_holdout_figures([{}], "../shared/data", print)  # doctest: +SKIP
    >>> len(out["pairs"])  # doctest: +SKIP
    6
    """
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.datasets import FeatureSettings, compute_features, layout_rows, write_manifest
    from rgbd_rbf.evaluation.scenes import PROBE_LABELS, recognize_frames, score_rotation
    from rgbd_rbf.evaluation.scenes._frames import GAP, desk_blocks, desk_frames
    from rgbd_rbf.features import DEFAULT_BACKGROUND_RULE
    from rgbd_rbf.models import TrainedModel

    data = Path(data)
    blocks = desk_blocks(desk_frames(data))
    pairs = desk_validation_pairs([[f.number for f in b] for b in blocks], GAP)
    rows = [replace(r, split="" if r.label in PROBE_LABELS else "train")
            for r in layout_rows(data, "all")]  # fmt: skip
    with tempfile.TemporaryDirectory(prefix="scene_rule_") as tmp:
        manifest = Path(tmp) / "all.csv"
        write_manifest(rows, manifest)
        settings = FeatureSettings(surface=surface)
        table: Any = compute_features(manifest, settings=settings, progress=False).select("train")
        model_path = Path(tmp) / "model.npz"
        # any model of these settings: the regions do not depend on its rows
        TrainedModel(RBFSetClassifier().fit(table.X, table.labels), settings,
                     {"preset": "paper"}).save(model_path)  # fmt: skip
        recs = recognize_frames(model_path, [f for b in blocks for f in b], lambda _t: None)
    by_number = {rec.frame.number: rec for rec in recs}
    numbers = [_desk_number(str(v)) for v in np.asarray(table.views).astype(str)]
    figures: list[list[dict[str, Any]]] = [[] for _ in candidates]
    for pair in pairs:
        fit_rows = np.array([k for k, n in enumerate(numbers) if pair.trains(n)], dtype=np.int64)
        held = [by_number[n] for n in pair.frames]
        marks = [DEFAULT_BACKGROUND_RULE.reasons(r.geometry) != "" for r in held]
        for i, params in enumerate(candidates):
            width = 17 if "surface" in (params.get("groups") or {}) else 12
            model = fit_like_train(dict(params), replace(table, X=table.X[:, :width]), fit_rows)
            classes = np.asarray(model.classes_).astype(str)
            sets = [_label_sets(model, classes, r.signatures[:, :width]) for r in held]
            scored = score_rotation(
                pair.name, [replace(r, sets=s) for r, s in zip(held, sets, strict=True)], marks
            )["all"]
            figures[i].append({"found_share": scored["found_share"],
                               "false_per_frame": scored["false_per_frame"]})  # fmt: skip
        log(f"{pair.name}: {len(fit_rows)} training rows, {len(held)} frames")
    return {"pairs": [p.name for p in pairs], "candidates": figures}


def _label_sets(model: Any, classes: np.ndarray, X: np.ndarray) -> list[tuple[str, ...]]:
    if len(X) == 0:
        return []
    sets = np.asarray(model.predict_set(X), dtype=bool)
    return [tuple(str(c) for c in classes[row]) for row in sets]


def with_scene_term(row: dict[str, Any], figures: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Return a row with the scene term: ``scene_term`` per pair and ``score_E``.

    Per pair ``max(0, false sets per frame − FALSE_PER_FRAME_TARGET) + max(0, FOUND_TARGET −
    found)``; ``score_E`` = the row's ``score_D`` plus the largest pair's term (the worst
    held-out block decides).

    Examples
    --------
    >>> row = {"score_D": 0.5}
    >>> out = with_scene_term(row, [{"found_share": 0.8, "false_per_frame": 0.75},
    ...                             {"found_share": 0.95, "false_per_frame": 0.25}])
    >>> [round(t, 3) for t in out["scene_term"]], round(out["score_E"], 3)
    ([0.35, 0.0], 0.85)
    """
    terms = []
    for f in figures:
        found = f["found_share"] if f["found_share"] is not None else 0.0
        terms.append(max(0.0, f["false_per_frame"] - FALSE_PER_FRAME_TARGET)
                     + max(0.0, FOUND_TARGET - found))  # fmt: skip
    return {**row, "scene": list(figures), "scene_term": terms,
            "score_E": row["score_D"] + max(terms, default=0.0)}  # fmt: skip


def select_with_scenes(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    table: LabelledTable,
    rotations: Sequence[Rotation],
    *,
    data: str | Path,
    transform: str = "log-var-weighted",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Score candidates with the baseline, new-instance and scene terms and choose one.

    `select_with_instances` gives each candidate's ``score_D``; :func:`scene_holdout_figures`
    on the desk frames of ``data`` and :func:`with_scene_term` its ``score_E``. The smallest
    ``score_E`` wins, `earliest_best`'s tie. Returns `select_with_instances`'s record with the
    rows' scene terms, ``scene_pairs`` and the choice by ``score_E``.

    Examples
    --------
    >>> from rgbd_rbf.classify import PRESETS
    >>> record = select_with_scenes([("robust", PRESETS["robust"])], table, rotations,
    ...                             data="../shared/data")  # doctest: +SKIP
    >>> record["selection"]["chosen"]  # doctest: +SKIP
    'robust'
    """
    result = select_with_instances(candidates, table, rotations, transform=transform, log=log)
    scenes = scene_holdout_figures([params for _, params in candidates], data, log)
    rows = [with_scene_term(row, figures) for row, figures in
            zip(result["selection"]["candidates"], scenes["candidates"], strict=True)]  # fmt: skip
    for row in rows:
        log(f"{row['name']}: score_E {row['score_E']:.4f}")
    chosen = rows[earliest_best([row["score_E"] for row in rows])]
    result["selection"] = {**result["selection"], "candidates": rows, "chosen": chosen["name"],
                           "chosen_params": chosen["params"]}  # fmt: skip
    result["scene_pairs"] = scenes["pairs"]
    result["preset"] = chosen["params"]
    return result


def scene_selection_markdown(title: str, result: dict[str, Any]) -> str:
    """Return :func:`select_with_scenes`'s record as Markdown (validation figures only).

    Examples
    --------
    >>> val = {"coverage": 0.9, "mean_labels": 1.0, "worst_class": ["a", 0.8], "known_wrong": 0.0}
    >>> inst = {"coverage": 0.7, "wrong_singletons": 0.05, "empty": 0.25, "baseline_top1": 0.9}
    >>> row = {"name": "c", "score_A": 0.1, "score_B": 0.2, "validation": [val],
    ...        "accepted": [0.3], "below_baseline": [0.05], "score_C": 0.25, "score_D": 0.44,
    ...        "instance": [inst], "scene": [{"found_share": 0.8, "false_per_frame": 0.75}],
    ...        "scene_term": [0.35], "score_E": 0.79}
    >>> text = scene_selection_markdown("# T", {"selection": {"candidates": [row],
    ...     "chosen": "c"}, "baseline_top1": {"r": 0.96}, "preset": {},
    ...     "instance_figures": {"r": {"n": 9, "baseline": "1-nn", "baseline_top1": 0.9}},
    ...     "scene_pairs": ["desk:block1/desk:block2"]})
    >>> "| c | 0.4400 | 0.7900 | 80.0 % | 0.75 |" in text
    True
    """
    lines = [instance_selection_markdown(title, result).rstrip("\n"), "",
             "Desk blocks held out inside each desk rotation's training side: score_E adds to "
             "score_D the largest shortfall of a held-out block from the desk targets (found "
             "≥ 0.90, false label sets per frame ≤ 0.5), the hand-set background tests "
             "marking.", "",
             "| candidate | score_D | score_E | worst block found | most false sets per frame |",
             "|---|---|---|---|---|"]  # fmt: skip
    for row in result["selection"]["candidates"]:
        found = min((f["found_share"] or 0.0) for f in row["scene"])
        false = max(f["false_per_frame"] for f in row["scene"])
        lines.append(f"| {row['name']} | {row['score_D']:.4f} | {row['score_E']:.4f} | "
                     f"{100 * found:.1f} % | {false:.2f} |")  # fmt: skip
    lines += ["", f"Held-out pairs: {', '.join(result['scene_pairs'])}", ""]
    return "\n".join(lines)


def write_scene_rule(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    data: str | Path,
    out: str | Path,
    *,
    command: str,
    title: str,
    transform: str = "log-var-weighted",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Run :func:`select_with_scenes` on the benchmark; write ``<out>.json`` / ``.md``.

    As `write_instance_rule`, with the scene term. Returns the record.

    Examples
    --------
    >>> out = Path(tempfile.mkdtemp()) / "rule"
    >>> record = write_scene_rule([("robust", {})], "../shared/data", out,
    ...                           command="rule.py", title="# A rule")  # doctest: +SKIP
    >>> record["selection"]["chosen"], out.with_suffix(".md").exists()  # doctest: +SKIP
    ('robust', True)
    """
    select = functools.partial(select_with_scenes, data=data)
    return run_rule(
        select, scene_selection_markdown, candidates, data, out,
        command=command, title=title, transform=transform, log=log,
    )  # fmt: skip
