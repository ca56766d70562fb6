"""New physical objects inside a training side: pseudo-instances held out in turn.

The mOSD captures name every object-in-frame on its own (no instance id across frames), so no
fold of a training side ever holds out one physical box: the learn scenes reuse their boxes,
and the inner folds only ever show a model boxes it has seen. A box's PCA-aligned size hardly
changes with its pose, so the views of one physical box lie together in the size columns.
:func:`pseudo_instances` clusters a class's mOSD views there (k-means on the log of the three
box sides); :func:`instance_holdout_figures` hides each cluster from the training side in turn
and asks the candidate and the baselines about it: is a *new* box still a box? The rule of
``benchmarks/select_robust14.py`` adds that to the loss (:func:`with_instance_term`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.datasets.instances import INSTANCE_CLUSTERS, pseudo_instances
from rgbd_rbf.evaluation.baseline_rules import (
    BASELINE_KINDS,
    BASELINE_MARGIN,
    baseline_selection_markdown,
    run_rule,
    select_with_baselines,
)
from rgbd_rbf.evaluation.baselines import transformed_baseline
from rgbd_rbf.evaluation.protocol import LabelledTable, fit_like_train
from rgbd_rbf.evaluation.selection import earliest_best

if TYPE_CHECKING:
    from rgbd_rbf.datasets import Rotation

__all__ = [
    "INSTANCE_CLUSTERS",
    "WRONG_SINGLETON_TARGET",
    "instance_holdout_figures",
    "instance_selection_markdown",
    "mosd_rows",
    "pseudo_instances",
    "select_with_instances",
    "with_instance_term",
    "write_instance_rule",
]

WRONG_SINGLETON_TARGET = 0.10
"""The leave-one-instance-out target: wrong singletons at most this share of new objects."""

# mOSD views are named after their frame ("learn12", "test3"); UW views are "1_22", "desk_1_3"
_MOSD_VIEW = re.compile(r"(learn|test)\d+")


def mosd_rows(table: LabelledTable, rows: np.ndarray) -> np.ndarray:
    """Return the subset of ``rows`` (int indices) whose view is an mOSD frame.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> t = SimpleNamespace(views=np.array(["learn3", "1_22", "test10"]))
    >>> mosd_rows(t, np.arange(3)).tolist()
    [0, 2]
    """
    views = np.asarray(table.views).astype(str)[rows]
    keep = np.array([_MOSD_VIEW.fullmatch(v) is not None for v in views], dtype=bool)
    out: np.ndarray = np.asarray(rows)[keep]
    return out


def _holdouts(table: LabelledTable, rotation: Rotation) -> list[tuple[str, np.ndarray]]:
    """``(label, hidden rows)`` per pseudo-instance of every class with mOSD training rows."""
    y = np.asarray(table.labels).astype(str)
    mosd = mosd_rows(table, rotation.train)
    out = []
    for label in np.unique(y[mosd]):
        rows = mosd[y[mosd] == label]
        ids = pseudo_instances(table.X[rows])
        if ids.max() == 0:
            continue  # too few views to tell objects apart
        out += [(str(label), rows[ids == j]) for j in np.unique(ids)]
    return out


def instance_holdout_figures(
    candidates: Sequence[dict[str, Any]],
    table: LabelledTable,
    rotation: Rotation,
    *,
    transform: str = "log-var-weighted",
) -> dict[str, Any]:
    """Return the pooled figures of every pseudo-instance hidden from a training side in turn.

    For each class with mOSD rows on ``rotation.train`` and each of its
    :func:`pseudo_instances`: the training side without that cluster's rows fits each
    candidate (`fit_like_train`) and each baseline of `BASELINE_KINDS` (on ``transform``),
    and they are asked about the hidden rows. Only training-side rows are read.

    Returns
    -------
    dict
        ``n`` (hidden rows, pooled), ``holdouts`` (``[label, rows]`` per cluster),
        ``baseline_top1`` (the best baseline's pooled top-1, and ``baseline`` its kind), and
        ``candidates``: per candidate ``coverage`` (label in the set), ``wrong_singletons``
        (a one-label set without the label) and ``empty``.

    Examples
    --------
    Two boxes of different sizes and a ball; hiding one box, the other still names it.

    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Rotation
    >>> rng = np.random.default_rng(0)
    >>> def views(side, n):
    ...     return np.c_[np.tile(side, (n, 1)) * rng.uniform(0.97, 1.03, (n, 3)),
    ...                  rng.uniform(0.4, 0.6, (n, 9))]
    >>> X = np.r_[views([0.3, 0.2, 0.1], 8), views([0.25, 0.15, 0.08], 8),
    ...           views([0.1, 0.1, 0.1], 8)]
    >>> X[16:, 3:] += 2.0  # the ball looks other
    >>> t = SimpleNamespace(X=X, labels=np.array(["box"] * 16 + ["ball"] * 8),
    ...                     objects=np.array([f"o{i}" for i in range(24)]),
    ...                     views=np.array([f"learn{i}" for i in range(16)]
    ...                                    + [f"1_{i}" for i in range(8)]))
    >>> r = Rotation("r", np.arange(24), np.zeros(0, np.int64), (), None, 0, "learn>test")
    >>> out = instance_holdout_figures([{}], t, r, transform="none")
    >>> out["n"], out["baseline_top1"]
    (16, 1.0)
    """
    y = np.asarray(table.labels).astype(str)
    holdouts = _holdouts(table, rotation)
    hits: dict[str, list[np.ndarray]] = {kind: [] for kind in BASELINE_KINDS.values()}
    cover: list[list[np.ndarray]] = [[] for _ in candidates]
    wrong: list[list[np.ndarray]] = [[] for _ in candidates]
    empty: list[list[np.ndarray]] = [[] for _ in candidates]
    for label, hidden in holdouts:
        rest = np.setdiff1d(rotation.train, hidden)
        for kind in hits:
            model = transformed_baseline(kind, transform).fit(table.X[rest], y[rest])
            hits[kind].append(np.asarray(model.predict(table.X[hidden])).astype(str) == label)
        for i, params in enumerate(candidates):
            model = fit_like_train(params, table, rest)
            sets = np.asarray(model.predict_set(table.X[hidden]), dtype=bool)
            column = np.asarray(model.classes_).astype(str) == label
            has = np.asarray(sets[:, column].any(axis=1), dtype=bool)
            n_labels = sets.sum(axis=1)
            cover[i].append(has)
            wrong[i].append(np.asarray((n_labels == 1) & ~has))
            empty[i].append(np.asarray(n_labels == 0))
    if not holdouts:
        return {"n": 0, "holdouts": [], "baseline": None, "baseline_top1": None,
                "candidates": [{"coverage": None, "wrong_singletons": None, "empty": None}
                               for _ in candidates]}  # fmt: skip
    top1 = {kind: float(np.concatenate(h).mean()) for kind, h in hits.items()}
    best = max(top1, key=lambda kind: top1[kind])
    return {
        "n": int(sum(len(h) for _, h in holdouts)),
        "holdouts": [[label, len(h)] for label, h in holdouts],
        "baseline": best,
        "baseline_top1": top1[best],
        "baselines": top1,
        "candidates": [
            {
                "coverage": float(np.concatenate(c).mean()),
                "wrong_singletons": float(np.concatenate(w).mean()),
                "empty": float(np.concatenate(e).mean()),
            }
            for c, w, e in zip(cover, wrong, empty, strict=True)
        ],
    }


def with_instance_term(
    row: dict[str, Any], figures: Sequence[dict[str, Any]], margin: float = BASELINE_MARGIN
) -> dict[str, Any]:
    """Return a row with the new-instance term: ``loss_D``, ``score_D``.

    Per rotation ``loss_D = loss_C + max(0, top1 − margin − coverage) + max(0, wrong
    singletons − WRONG_SINGLETON_TARGET)``, on the hidden pseudo-instances (``figures``: one
    candidate's entry of :func:`instance_holdout_figures` per rotation, with that rotation's
    ``baseline_top1``); a rotation without pseudo-instances adds nothing. ``score_D`` is the
    largest ``loss_D``.

    Examples
    --------
    >>> row = {"loss_C": [0.1, 0.2]}
    >>> figures = [{"coverage": 0.80, "wrong_singletons": 0.15, "baseline_top1": 0.96},
    ...            {"coverage": None, "wrong_singletons": None, "baseline_top1": None}]
    >>> out = with_instance_term(row, figures)
    >>> [round(v, 3) for v in out["loss_D"]], round(out["score_D"], 3)
    ([0.3, 0.2], 0.3)
    """
    terms = []
    for f in figures:
        if f["coverage"] is None:
            terms.append(0.0)
            continue
        below = max(0.0, f["baseline_top1"] - margin - f["coverage"])
        terms.append(below + max(0.0, f["wrong_singletons"] - WRONG_SINGLETON_TARGET))
    loss_d = [c + t for c, t in zip(row["loss_C"], terms, strict=True)]
    return {**row, "instance_term": terms, "loss_D": loss_d, "score_D": max(loss_d)}


def select_with_instances(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    table: LabelledTable,
    rotations: Sequence[Rotation],
    *,
    transform: str = "log-var-weighted",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Score candidates with the baseline and new-instance terms and choose one.

    `select_with_baselines` gives each candidate's ``loss_C`` per rotation;
    :func:`instance_holdout_figures` on every rotation's training side, and
    :func:`with_instance_term`, its ``loss_D``. The smallest ``score_D`` wins,
    `earliest_best`'s tie. Returns `select_with_baselines`'s record with the rows' new
    terms, ``instance_figures`` (per rotation) and the choice by ``score_D``.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> x = np.r_[np.arange(6) * 0.1, 9 + np.arange(6) * 0.1][:, None]
    >>> table = SimpleNamespace(X=x, labels=np.array(["a"] * 6 + ["b"] * 6),
    ...                         objects=np.array(["a_1"] * 6 + ["b_1"] * 6),
    ...                         views=np.array([f"1_{i}" for i in range(6)] * 2))
    >>> fold = Fold("fold0", np.r_[0:5, 6:11], np.array([5, 11]))
    >>> rotation = Rotation("r", np.arange(12), np.array([], np.int64), (fold,), None, 0, "")
    >>> out = select_with_instances([("paper", {})], table, [rotation], transform="none")
    >>> out["selection"]["chosen"], out["instance_figures"]["r"]["n"]
    ('paper', 0)
    """
    record = select_with_baselines(candidates, table, rotations, transform=transform, log=log)
    params = [p for _, p in candidates]
    figures = {}
    for rotation in rotations:
        figures[rotation.name] = instance_holdout_figures(
            params, table, rotation, transform=transform
        )
        log(f"{rotation.name}: {figures[rotation.name]['n']} hidden pseudo-instance views")
    rows = []
    for i, row in enumerate(record["selection"]["candidates"]):
        per_rotation = [
            {**figures[r.name]["candidates"][i], "baseline_top1": figures[r.name]["baseline_top1"]}
            for r in rotations
        ]
        rows.append({**with_instance_term(row, per_rotation), "instance": per_rotation})
        log(f"{row['name']}: score_D {rows[-1]['score_D']:.4f}")
    chosen = rows[earliest_best([r["score_D"] for r in rows])]
    return {
        **record,
        "instance_figures": figures,
        "selection": {
            "candidates": rows,
            "chosen": chosen["name"],
            "chosen_params": chosen["params"],
        },
        "preset": chosen["params"],
    }


def instance_selection_markdown(title: str, result: dict[str, Any]) -> str:
    """Return :func:`select_with_instances`'s record as Markdown (validation figures only).

    Examples
    --------
    >>> val = {"coverage": 0.9, "mean_labels": 1.0, "worst_class": ["a", 0.8], "known_wrong": 0.0}
    >>> inst = {"coverage": 0.7, "wrong_singletons": 0.05, "empty": 0.25, "baseline_top1": 0.9}
    >>> row = {"name": "c", "score_A": 0.1, "score_B": 0.2, "validation": [val],
    ...        "accepted": [0.3], "below_baseline": [0.05], "score_C": 0.25, "score_D": 0.44,
    ...        "instance": [inst]}
    >>> text = instance_selection_markdown("# T", {"selection": {"candidates": [row],
    ...     "chosen": "c"}, "baseline_top1": {"r": 0.96}, "preset": {},
    ...     "instance_figures": {"r": {"n": 9, "baseline": "1-nn", "baseline_top1": 0.9}}})
    >>> "| c | 0.2500 | 0.4400 | 70.0 % (90.0 %) |" in text
    True
    """
    lines = [baseline_selection_markdown(title, result).rstrip("\n"), "",
             "New physical objects (pseudo-instances of the mOSD classes hidden in turn from "
             "each training side): score_D adds to score_C how far their coverage falls below "
             "the best baseline's top-1 − 0.01 and their wrong singletons above 0.10 "
             "(worst rotation decides).", "",
             "| candidate | score_C | score_D | worst-rotation new-object coverage (best "
             "baseline top-1) | most wrong singletons | most emptied |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    for row in result["selection"]["candidates"]:
        inst = [f for f in row["instance"] if f["coverage"] is not None]
        if inst:
            worst = min(inst, key=lambda f: f["coverage"])
            cover = f"{100 * worst['coverage']:.1f} % ({100 * worst['baseline_top1']:.1f} %)"
            wrong = f"{100 * max(f['wrong_singletons'] for f in inst):.1f} %"
            empty = f"{100 * max(f['empty'] for f in inst):.1f} %"
        else:
            cover = wrong = empty = "–"
        lines.append(f"| {row['name']} | {row['score_C']:.4f} | {row['score_D']:.4f} | "
                     f"{cover} | {wrong} | {empty} |")  # fmt: skip
    views = ", ".join(f"{r}: {f['n']}" for r, f in result["instance_figures"].items())
    lines += ["", f"Hidden pseudo-instance views per rotation: {views}", ""]
    return "\n".join(lines)


def write_instance_rule(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    data: str | Path,
    out: str | Path,
    *,
    command: str,
    title: str,
    transform: str = "log-var-weighted",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Run :func:`select_with_instances` on the benchmark; write ``<out>.json`` / ``.md``.

    As `write_baseline_rule`, with the new-instance term. Returns the record.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "rule"
    >>> record = write_instance_rule([("robust", {})], "../shared/data", out,
    ...                              command="rule.py", title="# A rule")  # doctest: +SKIP
    >>> record["selection"]["chosen"], out.with_suffix(".md").exists()  # doctest: +SKIP
    ('robust', True)
    """
    return run_rule(
        select_with_instances, instance_selection_markdown, candidates, data, out,
        command=command, title=title, transform=transform, log=log,
    )  # fmt: skip
