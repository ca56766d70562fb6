"""The selection rules that weigh the baselines: their top-1 in the loss, their transforms.

``benchmarks/select_robust5.py`` and its heirs add to the loss of
`rgbd_rbf.evaluation.selection` how far the candidate's coverage falls below the best
baseline's inner-fold top-1 (:func:`with_baseline_term`, :func:`select_with_baselines`,
:func:`write_baseline_rule`); ``benchmarks/select_baselines.py`` and
``select_baselines2.py`` choose each baseline's transform on the same inner folds
(:func:`choose_baseline_transforms`, :func:`write_transform_rule`).
"""

from __future__ import annotations

import json
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from rgbd_rbf.evaluation.baselines import transformed_baseline
from rgbd_rbf.evaluation.protocol import LabelledTable
from rgbd_rbf.evaluation.representations import BASELINE_TRANSFORMS
from rgbd_rbf.evaluation.selection import (
    SELECTION_TIE,
    benchmark_table,
    candidates_table,
    earliest_best,
    score_candidate,
)

if TYPE_CHECKING:
    from rgbd_rbf.datasets import Rotation

__all__ = [
    "BASELINE_KINDS",
    "BASELINE_MARGIN",
    "baseline_selection_markdown",
    "baseline_top1",
    "choose_baseline_transforms",
    "run_rule",
    "select_with_baselines",
    "transform_rule_markdown",
    "with_baseline_term",
    "write_baseline_rule",
    "write_transform_rule",
]

BASELINE_MARGIN = 0.01
"""The issue's "never below the best baseline, minus 0.01" (a fraction of coverage)."""

BASELINE_KINDS = {"1-NN": "1-nn", "k-NN": "k-nn", "SVM": "svm"}
"""Baseline label → its kind in :func:`rgbd_rbf.evaluation.transformed_baseline`."""


def baseline_top1(table: LabelledTable, rotation: Rotation, kind: str, transform: str) -> float:
    """Return a baseline's top-1 on a rotation's inner folds, pooled (known classes only).

    Each inner fold fits `transformed_baseline` ``(kind, transform)`` on its fit rows and
    predicts its validation rows whose class the fit rows hold.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> table = SimpleNamespace(X=np.array([[0.0], [0.1], [0.2], [9.0], [9.1], [9.2]]),
    ...                         labels=np.array(["a"] * 3 + ["b"] * 3))
    >>> fold = Fold("fold0", np.array([0, 1, 3, 4]), np.array([2, 5]))
    >>> rotation = Rotation("r", np.arange(6), np.array([], np.int64), (fold,), None, 0, "")
    >>> baseline_top1(table, rotation, "1-nn", "none")
    1.0
    """
    y = np.asarray(table.labels).astype(str)
    hits = []
    for fold in rotation.inner:
        model = transformed_baseline(kind, transform).fit(table.X[fold.fit], y[fold.fit])
        val = fold.validation[np.isin(y[fold.validation], model.classes_)]
        hits.append(np.asarray(model.predict(table.X[val])).astype(str) == y[val])
    return float(np.concatenate(hits).mean())


def with_baseline_term(
    row: dict[str, Any], top1: Sequence[float], margin: float = BASELINE_MARGIN
) -> dict[str, Any]:
    """Return a :func:`score_candidate` row with the baseline term: ``loss_C``, ``score_C``.

    Per rotation ``loss_C = loss_B + max(0, top1 - margin - coverage)``: how far the
    candidate's pooled inner-fold coverage falls below the best baseline's inner-fold top-1
    (``top1``, one per rotation, :func:`baseline_top1`) minus ``margin``;
    ``below_baseline`` keeps that shortfall, ``score_C`` is the largest ``loss_C``.

    Examples
    --------
    >>> row = {"loss_B": [0.1, 0.2], "validation": [{"coverage": 0.90}, {"coverage": 0.99}]}
    >>> out = with_baseline_term(row, [0.96, 0.97])
    >>> [round(v, 3) for v in out["loss_C"]], round(out["score_C"], 3)
    ([0.15, 0.2], 0.2)
    """
    coverage = [v["coverage"] for v in row["validation"]]
    beaten = [max(0.0, t - margin - c) for t, c in zip(top1, coverage, strict=True)]
    loss_c = [b + x for b, x in zip(row["loss_B"], beaten, strict=True)]
    return {**row, "below_baseline": beaten, "loss_C": loss_c, "score_C": max(loss_c)}


def baseline_selection_markdown(title: str, result: dict[str, Any]) -> str:
    """Return a selection with the baseline term as Markdown (validation figures only).

    ``result`` holds ``selection`` (:func:`run_candidates`'s shape, each row through
    :func:`with_baseline_term`), ``baseline_top1`` (rotation name → top-1) and ``preset``.

    Examples
    --------
    >>> val = {"coverage": 0.9, "mean_labels": 1.0, "worst_class": ["a", 0.8], "known_wrong": 0.0}
    >>> row = {"name": "c", "score_A": 0.1, "score_B": 0.2, "validation": [val],
    ...        "accepted": [0.3], "below_baseline": [0.05], "score_C": 0.25}
    >>> text = baseline_selection_markdown("# T", {"selection": {"candidates": [row],
    ...     "chosen": "c"}, "baseline_top1": {"r": 0.96}, "preset": {}})
    >>> "| c | 0.2500 | 1 of 1 |" in text
    True
    """
    part = result["selection"]
    lines = [title, "",
             "Validation figures only (inner folds of each rotation's training side). "
             "score_C = the largest rotation loss with the baseline term (see the script's "
             "docstring); the table's score columns are the earlier rules'.", "",
             *candidates_table(part), "",
             "| candidate | score_C | rotations below the best baseline − 0.01 |",
             "|---|---|---|"]  # fmt: skip
    for row in part["candidates"]:
        below = sum(b > 0 for b in row["below_baseline"])
        lines.append(f"| {row['name']} | {row['score_C']:.4f} | {below} of "
                     f"{len(row['below_baseline'])} |")  # fmt: skip
    top = ", ".join(f"{r}: {t:.3f}" for r, t in result["baseline_top1"].items())
    lines += ["", f"Best baseline top-1 per rotation (inner folds): {top}", "",
              f"Chosen preset: `{json.dumps(result['preset'])}`", ""]  # fmt: skip
    return "\n".join(lines)


def select_with_baselines(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    table: LabelledTable,
    rotations: Sequence[Rotation],
    *,
    transform: str = "log-var",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Score candidates with the baseline term and choose one (the fifth rule and its heirs).

    Each candidate's row is :func:`score_candidate` through :func:`with_baseline_term`,
    ``top1`` per rotation the largest :func:`baseline_top1` of the :data:`BASELINE_KINDS` on
    ``transform``; the smallest ``score_C`` wins, :func:`earliest_best`'s tie. Returns
    ``{"tie", "baseline_top1", "selection", "preset"}`` (``selection`` as
    :func:`run_candidates`'s, ``preset`` the chosen parameters).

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
    >>> out = select_with_baselines([("paper", {})], table, [rotation], transform="none")
    >>> out["selection"]["chosen"], out["baseline_top1"]
    ('paper', {'r': 1.0})
    """
    top1 = [
        max(baseline_top1(table, r, kind, transform) for kind in BASELINE_KINDS.values())
        for r in rotations
    ]
    rows = []
    for name, params in candidates:
        start = time.perf_counter()
        rows.append(with_baseline_term(score_candidate(name, params, table, rotations), top1))
        log(f"{name}: {rows[-1]['score_C']:.4f} ({time.perf_counter() - start:.0f} s)")
    chosen = rows[earliest_best([r["score_C"] for r in rows])]
    return {
        "tie": SELECTION_TIE,
        "baseline_top1": {r.name: t for r, t in zip(rotations, top1, strict=True)},
        "selection": {
            "candidates": rows,
            "chosen": chosen["name"],
            "chosen_params": chosen["params"],
        },
        "preset": chosen["params"],
    }


def write_baseline_rule(
    candidates: Sequence[tuple[str, dict[str, Any]]],
    data: str | Path,
    out: str | Path,
    *,
    command: str,
    title: str,
    transform: str = "log-var",
    log: Callable[[str], None] = lambda _text: None,
) -> dict[str, Any]:
    """Run a rule with the baseline term on the benchmark and write ``<out>.json`` / ``.md``.

    The benchmark table of ``data`` (:func:`benchmark_table`), its rotations
    (`rgbd_rbf.datasets.shift_rotations`), :func:`select_with_baselines`; the record holds
    ``command`` and the run's ``seconds``, the Markdown is :func:`baseline_selection_markdown`
    under ``title``. Returns the record.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "rule"
    >>> record = write_baseline_rule([("robust", {})], "../shared/data", out,
    ...                              command="rule.py", title="# A rule")  # doctest: +SKIP
    >>> record["selection"]["chosen"], out.with_suffix(".md").exists()  # doctest: +SKIP
    ('robust', True)
    """
    return run_rule(
        select_with_baselines, baseline_selection_markdown, candidates, data, out,
        command=command, title=title, transform=transform, log=log,
    )  # fmt: skip


def run_rule(
    select: Callable[..., dict[str, Any]],
    markdown: Callable[[str, dict[str, Any]], str],
    candidates: Sequence[tuple[str, dict[str, Any]]],
    data: str | Path,
    out: str | Path,
    *,
    command: str,
    title: str,
    transform: str,
    log: Callable[[str], None],
) -> dict[str, Any]:
    """Run a selection rule on the benchmark and write its ``<out>.json`` / ``.md``.

    The benchmark table of ``data`` (:func:`benchmark_table`), its rotations
    (`rgbd_rbf.datasets.shift_rotations`), then ``select(candidates, table, rotations,
    transform=, log=)``; the record adds ``command`` and the run's ``seconds``, the Markdown
    is ``markdown(title, record)``. Returns the record.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "rule"
    >>> record = run_rule(select_with_baselines, baseline_selection_markdown,
    ...                   [("robust", {})], "../shared/data", out, command="rule.py",
    ...                   title="# A rule", transform="log-var",
    ...                   log=print)  # doctest: +SKIP
    >>> record["selection"]["chosen"], out.with_suffix(".md").exists()  # doctest: +SKIP
    ('robust', True)
    """
    from rgbd_rbf.datasets import shift_rotations

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        # a FeatureTable's columns are read-only properties; the protocols name attributes
        table: Any = benchmark_table(data, tmp)
    chosen = select(candidates, table, shift_rotations(table), transform=transform, log=log)
    result: dict[str, Any] = {"command": command, **chosen}
    result["seconds"] = time.perf_counter() - start
    Path(f"{out}.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    Path(f"{out}.md").write_text(markdown(title, result))
    return result


def choose_baseline_transforms(
    table: LabelledTable,
    rotations: list[Rotation],
    tie: float = SELECTION_TIE,
    transforms: Sequence[str] = BASELINE_TRANSFORMS,
) -> dict[str, Any]:
    """Return, per baseline kind, the transform of largest worst-rotation validation top-1.

    Every transform of ``transforms`` (default: all of `BASELINE_TRANSFORMS`) is fitted on
    each inner fold's fit rows and scored on its validation rows of known classes (the folds
    of a rotation pooled); ties within ``tie`` go to the transform listed first.

    Returns
    -------
    dict
        ``{label: {"worst_rotation_top1": {transform: top-1}, "transform": chosen}}`` for each
        label of `BASELINE_KINDS`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from rgbd_rbf.datasets.rotations import Fold, Rotation
    >>> X = np.array([[1.0, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]]).repeat(16, axis=0)
    >>> X[8:, :3] = 3.0
    >>> X[:, 3] += np.arange(16) / 100
    >>> table = SimpleNamespace(X=X, labels=np.array(["a"] * 8 + ["b"] * 8))
    >>> fold = Fold("fold0", np.r_[0:6, 8:14], np.r_[6:8, 14:16])
    >>> rotation = Rotation("r", np.arange(16), np.array([], np.int64), (fold,), None, 0, "")
    >>> chosen = choose_baseline_transforms(table, [rotation])
    >>> chosen["1-NN"]["transform"], chosen["1-NN"]["worst_rotation_top1"]["none"]
    ('none', 1.0)
    """
    out: dict[str, Any] = {}
    for label, kind in BASELINE_KINDS.items():
        worst = []
        for transform in transforms:
            worst.append(min(baseline_top1(table, r, kind, transform) for r in rotations))
        best = max(worst)
        index = next(i for i, w in enumerate(worst) if w >= best - tie)
        out[label] = {"worst_rotation_top1": dict(zip(transforms, worst, strict=True)),
                      "transform": transforms[index]}  # fmt: skip
    return out


def transform_rule_markdown(title: str, result: dict[str, Any]) -> str:
    """Return a baselines' transform rule's choice as Markdown (validation figures only).

    Examples
    --------
    >>> result = {"transforms": ["none", "log"], "stage_D": {"1-NN": {
    ...     "worst_rotation_top1": {"none": 0.5, "log": 0.9}, "transform": "log"}}}
    >>> transform_rule_markdown("# A rule", result).splitlines()[-1]
    '| 1-NN | 0.500 | **0.900** |'
    """
    transforms = result["transforms"]
    lines = [title, "",
             "Worst-rotation inner-fold top-1 of each baseline on each transform (no test side "
             "read); the chosen one in bold.", "",
             "| baseline | " + " | ".join(transforms) + " |",
             "|---|" + "---|" * len(transforms)]  # fmt: skip
    for label, row in result["stage_D"].items():
        cells = [f"**{v:.3f}**" if t == row["transform"] else f"{v:.3f}"
                 for t, v in row["worst_rotation_top1"].items()]  # fmt: skip
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_transform_rule(
    data: str | Path,
    out: str | Path,
    *,
    transforms: Sequence[str],
    command: str,
    title: str,
) -> dict[str, Any]:
    """Run a baselines' transform rule on the benchmark; write ``<out>.json`` and ``.md``.

    The benchmark table of ``data`` (:func:`benchmark_table`), its rotations
    (`rgbd_rbf.datasets.shift_rotations`), :func:`choose_baseline_transforms` over
    ``transforms``; the record holds ``command``, the candidates, ``stage_D`` (what the shift
    protocol's ``--selection`` reads) and the run's ``seconds``. Returns the record.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "rule"
    >>> record = write_transform_rule("../shared/data", out, transforms=["log"],
    ...                               command="rule.py", title="# A rule")  # doctest: +SKIP
    >>> record["stage_D"]["1-NN"]["transform"]  # doctest: +SKIP
    'log'
    """
    from rgbd_rbf.datasets import shift_rotations

    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table: Any = benchmark_table(data, tmp)
    result: dict[str, Any] = {
        "command": command,
        "transforms": list(transforms),
        "stage_D": choose_baseline_transforms(
            table, shift_rotations(table), transforms=tuple(transforms)
        ),
    }
    result["seconds"] = time.perf_counter() - start
    Path(f"{out}.json").write_text(json.dumps(result, indent=1) + "\n")
    Path(f"{out}.md").write_text(transform_rule_markdown(title, result))
    return result
