"""The pieces of the robust preset's selection rule that its selection scripts share.

``benchmarks/select_robust.py`` … ``select_robust4.py`` choose the ``robust`` preset on the
inner folds of every rotation's training side; their docstrings state the rule. What they
apply — the loss of one rotation, the tie rule, the unknown objects accepted
leave-one-class-out, one candidate's scored row and the run over a candidate list, the
benchmark's table — is here once, tested; the rules that weigh the baselines too are in
`rgbd_rbf.evaluation.baseline_rules`.

Validation figures are those of :func:`rgbd_rbf.evaluation.validation_figures`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.evaluation.protocol import LabelledTable, fit_like_train, validation_figures

if TYPE_CHECKING:
    from rgbd_rbf.datasets import FeatureTable, Rotation

__all__ = [
    "ACCEPT_TARGET",
    "SELECTION_TARGETS",
    "SELECTION_TIE",
    "benchmark_table",
    "candidates_table",
    "earliest_best",
    "report_figures",
    "run_candidates",
    "score_candidate",
    "selection_loss",
    "unknown_accepted",
]

SELECTION_TARGETS = {
    "coverage": 0.97,
    "worst_class": 0.90,
    "mean_labels": 1.05,
    "known_wrong": 0.02,
}
"""The issue's targets the loss measures shortfalls from (fractions; labels per object)."""

ACCEPT_TARGET = 0.15
"""Largest share of a hidden class's objects given a label (">= 0.85 rejected")."""

SELECTION_TIE = 0.005
"""Scores within this of the best are a tie, won by the candidate listed first."""


def selection_loss(val: dict[str, Any], targets: dict[str, float] = SELECTION_TARGETS) -> float:
    """Return one rotation's loss: the sum of its shortfalls from every target.

    ``max(0, coverage target − coverage) + max(0, worst-class target − worst class coverage)
    + max(0, mean labels − labels target) + max(0, known wrong − its target)``, where
    *known wrong* is the share of known objects given a non-empty set without their label.

    Examples
    --------
    >>> val = {"coverage": 0.95, "worst_class": ["box", 0.8], "mean_labels": 1.0,
    ...        "known_wrong": 0.03}
    >>> round(selection_loss(val), 6)
    0.13
    """
    worst = val["worst_class"][1] if val["worst_class"] else 0.0
    wrong = val["known_wrong"] or 0.0
    return float(
        max(0.0, targets["coverage"] - val["coverage"])
        + max(0.0, targets["worst_class"] - worst)
        + max(0.0, val["mean_labels"] - targets["mean_labels"])
        + max(0.0, wrong - targets["known_wrong"])
    )


def earliest_best(scores: list[float], tie: float = SELECTION_TIE) -> int:
    """Return the index of the smallest score; within ``tie`` of it, the earliest one.

    Examples
    --------
    >>> earliest_best([0.30, 0.203, 0.2])
    1
    """
    best = min(scores)
    return next(i for i, s in enumerate(scores) if s <= best + tie)


def unknown_accepted(params: dict[str, Any], table: LabelledTable, rotation: Rotation) -> float:
    """Return the share of unknown objects given a label, leave-one-class-out.

    On the rotation's FIRST inner fold only: each class of the fold's fit rows is left out of
    the fit in turn (fitted as ``rgbd-rbf train`` does, `fit_like_train`), the fold's
    validation rows of that class are the unknown objects; the mean over the classes (0 when
    no class can be left out).

    Examples
    --------
    Two far-apart classes: left out, each one's objects are far from the other's networks.

    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> table = SimpleNamespace(X=np.array([[0.0], [0.1], [0.2], [9.0], [9.1], [9.2]]),
    ...                         labels=np.array(["a"] * 3 + ["b"] * 3),
    ...                         objects=np.array(["a_1"] * 3 + ["b_1"] * 3),
    ...                         views=np.array(["1_1", "1_2", "1_3"] * 2))
    >>> fold = Fold("fold0", np.array([0, 1, 3, 4]), np.array([2, 5]))
    >>> rotation = Rotation("r", np.arange(6), np.array([], np.int64), (fold,), None, 0, "")
    >>> unknown_accepted({}, table, rotation)
    0.0
    """
    fold = rotation.inner[0]
    y = table.labels.astype(str)
    rates = []
    for label in np.unique(y[fold.fit]):
        unknown = fold.validation[y[fold.validation] == label]
        rest = fold.fit[y[fold.fit] != label]
        if not len(unknown) or not len(rest):
            continue
        model = fit_like_train(params, table, rest)
        rates.append(float(np.asarray(model.predict_set(table.X[unknown])).any(axis=1).mean()))
    return float(np.mean(rates)) if rates else 0.0


def report_figures(val: dict[str, Any]) -> dict[str, Any]:
    """Return the validation figures a selection's report keeps (coverage per class too).

    Examples
    --------
    >>> val = {"n": 2, "coverage": 1.0, "mean_labels": 1.0, "singleton_correct": 1.0,
    ...        "empty": 0.0, "known_emptied": 0.0, "known_wrong": 0.0,
    ...        "worst_class": ["a", 1.0], "per_class": {"a": {"coverage": 1.0, "n": 2}}}
    >>> report_figures(val)["per_class"]
    {'a': 1.0}
    """
    keys = ("n", "coverage", "mean_labels", "singleton_correct", "empty", "known_emptied",
            "known_wrong", "worst_class")  # fmt: skip
    out = {k: val[k] for k in keys}
    out["per_class"] = {c: m["coverage"] for c, m in val["per_class"].items()}
    return out


def score_candidate(
    name: str, params: dict[str, Any], table: LabelledTable, rotations: Sequence[Rotation]
) -> dict[str, Any]:
    """Return one candidate's row: validation figures and losses on every rotation.

    ``loss_A`` per rotation is :func:`selection_loss`; ``loss_B`` adds how far the unknown
    objects accepted (:func:`unknown_accepted`) exceed :data:`ACCEPT_TARGET`; ``score_A`` and
    ``score_B`` are their largest (the worst rotation decides).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> table = SimpleNamespace(X=np.array([[0.0], [0.1], [0.2], [9.0], [9.1], [9.2]]),
    ...                         labels=np.array(["a"] * 3 + ["b"] * 3),
    ...                         objects=np.array(["a_1"] * 3 + ["b_1"] * 3),
    ...                         views=np.array(["1_1", "1_2", "1_3"] * 2))
    >>> fold = Fold("fold0", np.array([0, 1, 3, 4]), np.array([2, 5]))
    >>> rotation = Rotation("r", np.arange(6), np.array([], np.int64), (fold,), None, 0, "")
    >>> row = score_candidate("paper", {}, table, [rotation])
    >>> row["accepted"], row["score_B"] == max(row["loss_B"]), len(row["validation"])
    ([0.0], True, 1)
    """
    vals = [validation_figures(params, table, r) for r in rotations]
    loss_a = [selection_loss(v) for v in vals]
    accepted = [unknown_accepted(params, table, r) for r in rotations]
    loss_b = [a + max(0.0, u - ACCEPT_TARGET) for a, u in zip(loss_a, accepted, strict=True)]
    return {"name": name, "params": params, "loss_A": loss_a, "score_A": max(loss_a),
            "accepted": accepted, "loss_B": loss_b, "score_B": max(loss_b),
            "validation": [report_figures(v) for v in vals]}  # fmt: skip


def run_candidates(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    table: LabelledTable,
    rotations: Sequence[Rotation],
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Score every candidate (:func:`score_candidate`); the chosen one by :func:`earliest_best`.

    Returns ``{"candidates": rows, "chosen": name, "chosen_params": params}``; ``log`` gets
    one line per candidate (its ``score_B`` and seconds).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> table = SimpleNamespace(X=np.array([[0.0], [0.1], [0.2], [9.0], [9.1], [9.2]]),
    ...                         labels=np.array(["a"] * 3 + ["b"] * 3),
    ...                         objects=np.array(["a_1"] * 3 + ["b_1"] * 3),
    ...                         views=np.array(["1_1", "1_2", "1_3"] * 2))
    >>> fold = Fold("fold0", np.array([0, 1, 3, 4]), np.array([2, 5]))
    >>> rotation = Rotation("r", np.arange(6), np.array([], np.int64), (fold,), None, 0, "")
    >>> run_candidates([("paper", {}), ("wide", {"sigma_coef": 3.0})], table, [rotation])["chosen"]
    'paper'
    """
    rows = []
    for name, params in candidates:
        start = time.perf_counter()
        rows.append(score_candidate(name, params, table, rotations))
        log(f"{name}: {rows[-1]['score_B']:.4f} ({time.perf_counter() - start:.0f} s)")
    chosen = rows[earliest_best([r["score_B"] for r in rows])]
    return {"candidates": rows, "chosen": chosen["name"], "chosen_params": chosen["params"]}


def candidates_table(selection: dict[str, Any]) -> list[str]:
    """Return :func:`run_candidates`'s result as the lines of a Markdown table.

    Per candidate: ``score_A``, ``score_B``, and over the rotations the worst coverage, the
    most labels per object, the worst class's coverage, the most wrong non-empty sets, the
    most unknown objects accepted; the chosen one marked.

    Examples
    --------
    >>> val = {"coverage": 0.9, "mean_labels": 1.0, "worst_class": ["a", 0.8], "known_wrong": 0.0}
    >>> row = {"name": "c", "score_A": 0.1, "score_B": 0.2, "validation": [val], "accepted": [0.3]}
    >>> candidates_table({"candidates": [row], "chosen": "c"})[-1]
    '| c | 0.1000 | 0.2000 | 0.900 | 1.000 | 0.80 | 0.000 | 0.300 | **yes** |'
    """
    lines = ["| candidate | score_A | score (loss_B) | worst-rotation coverage | "
             "max labels | min worst class | max wrong non-empty | max unknown accepted | "
             "chosen |", "|" + "---|" * 9]  # fmt: skip
    for row in selection["candidates"]:
        v = row["validation"]
        cells = [row["name"], f"{row['score_A']:.4f}", f"{row['score_B']:.4f}",
                 f"{min(x['coverage'] for x in v):.3f}",
                 f"{max(x['mean_labels'] for x in v):.3f}",
                 f"{min(x['worst_class'][1] for x in v):.2f}",
                 f"{max(x['known_wrong'] for x in v):.3f}",
                 f"{max(row['accepted']):.3f}",
                 "**yes**" if row["name"] == selection["chosen"] else ""]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def benchmark_table(data: str | Path, folder: str | Path) -> FeatureTable:
    """Return the benchmark's feature table: every labelled object of ``data``, default signatures.

    The manifest of the ``all`` layout is written into ``folder`` (a scratch folder); the
    signatures come from the feature cache.

    Examples
    --------
    >>> import tempfile
    >>> table = benchmark_table("../shared/data", tempfile.mkdtemp())  # doctest: +SKIP
    >>> len(table.X)  # doctest: +SKIP
    2173
    """
    from rgbd_rbf.datasets import compute_features, write_manifest_for_layout

    manifest = Path(folder) / "bench.csv"
    write_manifest_for_layout(data, "all", manifest)
    return compute_features(manifest, progress=False)
