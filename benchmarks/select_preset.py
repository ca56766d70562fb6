"""Choose the default preset and the fusion fallback by nested validation.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces, and no test side of any rotation is read here.

Data and folds
--------------
The signatures of every labelled object of ``../shared/data`` (``--layout all``, the
project's own `compute_features`), cut into the rotations of
`rgbd_rbf.datasets.rotations.shift_rotations` (3 UW elevations x 2 mOSD directions = 6
rotations, blocks rotated with them). Only each rotation's **training side** is used: its
inner folds (`Rotation.inner`, 2 per rotation, each fitting on one training elevation /
block / mOSD chunk and validating on the other). That is 12 (rotation, inner fold) pairs.
Calibration groups of a fit are `rgbd_rbf.datasets.calibration_groups` of its rows, as
``rgbd-rbf train`` uses.

Candidates (`candidates`)
-------------------------
0. ``robust-v1``: the preset as it was before this run (calibrated group weights,
   class-scaled pooled threshold, coverage 0.97, margin 1.25).
1. ``global``: log shape columns, global standardisation, ``sum-centre-distance``, equal
   group weights (``group_weights=None``), ``calibration="global"`` (one distance threshold
   for every class), ``coverage`` in (0.97, 0.99, 0.995, 0.999), ``relative_margin`` in
   (1.1, 1.25, 1.5, 2.0, "auto").
2. ``pooled``: the same with ``calibration="pooled"`` (class-scaled), coverage in
   (0.97, 0.99), margin in (1.25, 1.5).
3. ``novelty`` (added in a second round, see below): the ``global`` candidates of margin
   1.1 and ``coverage`` in (0.97, 0.99) with ``novelty="nearest-node"`` (a class-free
   novelty test: summed distance to the nearest node of any class, its own split-conformal
   threshold) at ``novelty_coverage`` in (0.9, 0.95, 0.97, 0.99).
Listed simplest first (within a family: lower coverage, then smaller margin; the
``novelty`` family after the others, so a tie keeps the candidate without the test).

Second round, said plainly: family 3 was added to the candidate space after the first
round's choice (``global q=0.97 m=1.1``) had been made by this rule and after that
preset's **test** figures (``benchmarks/shift_protocol.md``: 29-75 % of left-out-class
objects rejected) had been seen; that is why a separate novelty test was tried at all. The
loss, the folds and the rule are unchanged and the rule picks among the whole space
(families 0-3). Families 0-2's figures are those of the first round (same code for them,
``--reuse benchmarks/select_preset_round1.json``); the first round's chosen candidate is
recomputed and must reproduce its figures exactly, else the run stops.

Rule
----
For each candidate and each of the 12 pairs: fit on the fold's fit rows, predict the sets
of its validation rows of known classes, and compute

* ``miss`` = mean over the classes of (1 - the class's coverage): class-balanced, so that a
  small class counts as much as the ball's 500 views,
* ``extra`` = mean labels - coverage (wrong labels per object),
* ``accept`` = the share of unknown objects given a label, mean over leave-one-class-out:
  each class of the fit rows in turn is left out of the fit and its validation rows are the
  unknown objects.

The pair's loss is ``miss + 0.5 extra + 0.5 accept``: every wrong label (an extra label of
a known object, any label of an unknown one) costs half a missed true label (the paper's
view, §VI-D: an extra label is remediable later, a missing one is not). A rotation's loss
is the mean over its inner folds (its validation estimate); a candidate's score is its
**largest** rotation loss (the worst rotation decides). The chosen preset is the candidate
of smallest score; a candidate within 0.005 of the smallest that is listed earlier
(simpler) wins the tie.

Fusion fallback: with the chosen preset, on each pair, the validation views of every
object are drawn into groups of 3 (`draw_view_groups`, seed 0) and fused by
`fuse_sets_intersection` with each fallback of `FALLBACKS`; loss
``miss + 0.5 extra + 0.5 accept`` per pair, where ``accept`` is measured as for the preset
(each class left out of the fit in turn, its validation views drawn into groups of 3, the
share of fused groups given a label); rotation loss = mean over its folds, score = largest
rotation loss, smallest score wins; within 0.005 of the smallest, ``majority`` (the
current default: no change without evidence), then the order of `FALLBACKS`.

(Revision, said plainly: the first run of this file scored the fallbacks without the
``accept`` term and chose ``best-score``, which answers a label for every group — a group
of views that all reject an unknown object included — so it can never reject. The term was
added after that run, which had shown inner-fold figures only, and the fallback stage rerun
on its own with ``--fallback-only`` for the preset already chosen; both outcomes are in
``benchmarks/select_preset_round1.md``.)

The inner folds fit on one elevation only (a harder shift than the outer rotations, which
fit on two), so the inner figures are lower than the test figures will be; they rank the
candidates, they are not the results (those come from ``benchmarks/shift_protocol.py``).

The first round's report (families 0-2 only, and the fallback's first run) is kept as
``benchmarks/select_preset_round1.md`` / ``.json``.

Run (a few minutes on 2 cores)::

    nice .venv/bin/python benchmarks/select_preset.py --data ../shared/data \
        --out benchmarks/select_preset.md [--reuse benchmarks/select_preset_round1.json]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf import RBFSetClassifier
from rgbd_rbf.datasets import calibration_groups, compute_features, write_manifest_for_layout
from rgbd_rbf.datasets.rotations import shift_rotations
from rgbd_rbf.evaluation.fusion import draw_view_groups, fuse_view_groups
from rgbd_rbf.fusion import FALLBACKS

#: The preset as it was before this selection (for comparison inside the same rule).
ROBUST_V1: dict[str, Any] = {
    "shape_transform": "log",
    "scaling": "standard",
    "sigma_rule": "max-nn",
    "combine": "sum-centre-distance",
    "coverage": 0.97,
    "calibration": "pooled",
    "group_weights": "calibrated",
    "relative_margin": 1.25,
}
BASE: dict[str, Any] = {
    "shape_transform": "log",
    "scaling": "standard",
    "combine": "sum-centre-distance",
    "group_weights": None,
}
EXTRA_WEIGHT = 0.5
ACCEPT_WEIGHT = 0.5
TIE = 0.005
FUSED_VIEWS = 3
NOVELTY_COVERAGES = (0.9, 0.95, 0.97, 0.99)  # second round (see the module docstring)


def candidates() -> list[tuple[str, dict[str, Any]]]:
    """The candidate space, simplest first within each family (see the module docstring)."""
    out = [("robust-v1", dict(ROBUST_V1))]
    for coverage in (0.97, 0.99, 0.995, 0.999):
        for margin in (1.1, 1.25, 1.5, 2.0, "auto"):
            params = {**BASE, "calibration": "global", "coverage": coverage,
                      "relative_margin": margin}  # fmt: skip
            out.append((f"global q={coverage} m={margin}", params))
    for coverage in (0.97, 0.99):
        for margin in (1.25, 1.5):
            params = {**BASE, "calibration": "pooled", "coverage": coverage,
                      "relative_margin": margin}  # fmt: skip
            out.append((f"pooled q={coverage} m={margin}", params))
    for coverage in (0.97, 0.99):
        for novelty in NOVELTY_COVERAGES:
            params = {**BASE, "calibration": "global", "coverage": coverage,
                      "relative_margin": 1.1, "novelty": "nearest-node",
                      "novelty_coverage": novelty}  # fmt: skip
            out.append((f"novelty q={coverage} m=1.1 n={novelty}", params))
    return out


@dataclass
class Table:
    """The columns the rotations and the fits read."""

    X: np.ndarray
    labels: np.ndarray
    objects: np.ndarray
    views: np.ndarray
    splits: np.ndarray


def load(data: Path, tmp: Path) -> Table:
    """Signatures of every labelled object of ``data`` (the default split's table)."""
    manifest = tmp / "manifest_all.csv"
    write_manifest_for_layout(data, "all", manifest, split_rule="default")
    t = compute_features(manifest, progress=False)
    return Table(t.X, *(np.asarray(c).astype(str) for c in (t.labels, t.objects, t.views,
                                                            t.splits)))  # fmt: skip


def fit(table: Table, rows: np.ndarray, params: dict[str, Any]) -> RBFSetClassifier:
    """Fit ``params`` on ``rows`` with the calibration groups ``rgbd-rbf train`` uses."""
    groups = calibration_groups(table.objects[rows], table.views[rows])
    return RBFSetClassifier(**params).fit(table.X[rows], table.labels[rows], groups=groups)


def set_rates(sets: np.ndarray, classes: np.ndarray, y: np.ndarray) -> dict[str, float]:
    """Coverage, mean labels, singleton-correct, the worst class's and class-balanced coverage."""
    hit = sets[np.arange(len(y)), np.searchsorted(classes, y)]
    size = sets.sum(axis=1)
    per_class = [float(hit[y == c].mean()) for c in np.unique(y)]
    return {"coverage": float(hit.mean()), "labels": float(size.mean()),
            "single": float((hit & (size == 1)).mean()), "worst_class": min(per_class),
            "balanced": float(np.mean(per_class))}  # fmt: skip


def known_rows(table: Table, rows: np.ndarray, classes: np.ndarray) -> np.ndarray:
    return rows[np.isin(table.labels[rows], classes)]


def accept_rate(table: Table, fit_rows: np.ndarray, val: np.ndarray, params: dict) -> float:
    """Mean over the fit's classes, left out in turn, of the unknown objects accepted."""
    rates = []
    for label in np.unique(table.labels[fit_rows]):
        unknown = val[table.labels[val] == label]
        rest = fit_rows[table.labels[fit_rows] != label]
        if not len(unknown) or len(np.unique(table.labels[rest])) < 1:
            continue
        clf = fit(table, rest, params)
        rates.append(float(clf.predict_set(table.X[unknown]).any(axis=1).mean()))
    return float(np.mean(rates)) if rates else 0.0


def pair_figures(table: Table, fold: Any, params: dict[str, Any]) -> dict[str, float]:
    """Set rates, rejection and loss of one candidate on one inner fold."""
    clf = fit(table, fold.fit, params)
    val = known_rows(table, fold.validation, clf.classes_)
    out = set_rates(clf.predict_set(table.X[val]), clf.classes_, table.labels[val])
    out["accept"] = accept_rate(table, fold.fit, fold.validation, params)
    out["loss"] = (
        1.0
        - out["balanced"]
        + EXTRA_WEIGHT * (out["labels"] - out["coverage"])
        + ACCEPT_WEIGHT * out["accept"]
    )
    return out


def rotation_losses(names: list[str], losses: list[float]) -> dict[str, float]:
    """Mean loss of each rotation over its inner folds (``names[i]``: rotation of pair i)."""
    return {n: float(np.mean([x for m, x in zip(names, losses, strict=True) if m == n]))
            for n in dict.fromkeys(names)}  # fmt: skip


def choose(scores: list[float]) -> int:
    """Index of the smallest score, ties within `TIE` to the one listed first."""
    best = min(scores)
    return next(i for i, s in enumerate(scores) if s <= best + TIE)


def fused_sets(clf: RBFSetClassifier, table: Table, rows: np.ndarray, fallback: str) -> tuple:
    """Fused sets of groups of `FUSED_VIEWS` views of each object of ``rows``, and labels."""
    groups, _ = draw_view_groups(table.objects[rows], FUSED_VIEWS, random_state=0)
    sets = clf.predict_set(table.X[rows])
    scores = clf.decision_function(table.X[rows])
    fused = fuse_view_groups(groups, sets=sets, scores=scores, fallback=fallback)
    return fused, table.labels[rows][groups[:, 0]]


def fused_accept(table: Table, fold: Any, params: dict[str, Any]) -> dict[str, float]:
    """Per fallback: share of fused groups of unknown objects given a label (class-out)."""
    rates: dict[str, list[float]] = {fb: [] for fb in FALLBACKS}
    for label in np.unique(table.labels[fold.fit]):
        unknown = fold.validation[table.labels[fold.validation] == label]
        if len(unknown) < FUSED_VIEWS:
            continue
        clf = fit(table, fold.fit[table.labels[fold.fit] != label], params)
        for fb in FALLBACKS:
            fused, _ = fused_sets(clf, table, unknown, fb)
            if len(fused):
                rates[fb].append(float(fused.any(axis=1).mean()))
    return {fb: float(np.mean(r)) if r else 0.0 for fb, r in rates.items()}


def fallback_figures(table: Table, fold: Any, params: dict[str, Any]) -> dict[str, float]:
    """Loss of every fusion fallback on one inner fold (groups of `FUSED_VIEWS` views)."""
    clf = fit(table, fold.fit, params)
    val = known_rows(table, fold.validation, clf.classes_)
    accept = fused_accept(table, fold, params)
    out = {}
    for fallback in FALLBACKS:
        fused, y = fused_sets(clf, table, val, fallback)
        r = set_rates(fused, clf.classes_, y)
        out[fallback] = (
            1.0
            - r["balanced"]
            + EXTRA_WEIGHT * (r["labels"] - r["coverage"])
            + ACCEPT_WEIGHT * accept[fallback]
        )
    return out


def fallback_stage(table: Table, params: dict[str, Any]) -> dict[str, Any]:
    """The fallback part of the rule, for the preset ``params``."""
    pairs = [(rot.name, fold) for rot in shift_rotations(table) for fold in rot.inner]
    names = [rot for rot, _ in pairs]
    fused = [fallback_figures(table, fold, params) for _, fold in pairs]
    order = ["majority", *(fb for fb in FALLBACKS if fb != "majority")]
    fb_scores = [max(rotation_losses(names, [f[fb] for f in fused]).values()) for fb in order]
    return {
        "fallback_scores": dict(zip(order, fb_scores, strict=True)),
        "fallback": order[choose(fb_scores)],
        "fallback_pairs": fused,
    }


def reused_figures(reuse: dict[str, Any] | None, name: str, params: dict) -> list | None:
    """An earlier run's pair figures of the same candidate (same name and parameters)."""
    if reuse is None:
        return None
    row = next((r for r in reuse["candidates"] if r["name"] == name), None)
    if row is None or row["params"] != params:
        return None
    if name == reuse["chosen"]:
        return None  # recomputed: the check that the earlier figures are reproduced
    figures: list = row["pairs"]
    return figures


def run(table: Table, reuse: dict[str, Any] | None = None) -> dict[str, Any]:
    """The whole selection: every candidate on every pair, the choices, the figures.

    With ``reuse`` (an earlier run's JSON), a candidate of the same name and parameters
    takes its pair figures from it, except the earlier chosen one, which is recomputed
    and must match them exactly.
    """
    pairs = [(rot.name, fold) for rot in shift_rotations(table) for fold in rot.inner]
    names = [rot for rot, _ in pairs]
    rows = []
    for name, params in candidates():
        start = time.perf_counter()
        figs = reused_figures(reuse, name, params)
        if figs is None:
            figs = [pair_figures(table, fold, params) for _, fold in pairs]
        if reuse is not None and name == reuse["chosen"]:
            earlier = next(r["pairs"] for r in reuse["candidates"] if r["name"] == name)
            if json.loads(json.dumps(figs)) != earlier:
                raise SystemExit(f"{name}: the earlier run's figures are not reproduced")
        rows.append(
            {
                "name": name,
                "params": params,
                "pairs": figs,
                "rotation_loss": rotation_losses(names, [f["loss"] for f in figs]),
            }
        )
        rows[-1]["score"] = max(rows[-1]["rotation_loss"].values())  # fmt: skip
        print(f"{name}: score {rows[-1]['score']:.4f} ({time.perf_counter() - start:.0f} s)")
    chosen = rows[choose([r["score"] for r in rows])]
    return {
        "pairs": [f"{rot} / {fold.name}" for rot, fold in pairs],
        "candidates": rows,
        "chosen": chosen["name"],
        "chosen_params": chosen["params"],
        **fallback_stage(table, chosen["params"]),
    }


def markdown(result: dict[str, Any]) -> str:
    """The selection as a Markdown report (validation figures only, no test side)."""
    lines = [
        "# Preset selection by nested validation (benchmarks/select_preset.py)",
        "",
        f"Pairs (rotation / inner fold): {len(result['pairs'])}. Score = largest rotation "
        "loss; the other figures are the worst over the pairs (inner folds only; no test "
        "side was read).",
        "",
        "| candidate | score (worst rotation loss) | min coverage | max labels "
        "| min singleton-correct | min worst class | max unknown accepted | chosen |",
        "|" + "---|" * 8,
    ]
    for r in result["candidates"]:
        p = r["pairs"]
        lines.append(
            f"| {r['name']} | {r['score']:.4f} | {min(f['coverage'] for f in p):.3f} | "
            f"{max(f['labels'] for f in p):.3f} | {min(f['single'] for f in p):.3f} | "
            f"{min(f['worst_class'] for f in p):.2f} | {max(f['accept'] for f in p):.3f} | "
            f"{'**yes**' if r['name'] == result['chosen'] else ''} |"
        )
    lines += ["", f"Chosen: `{result['chosen']}` = `{result['chosen_params']}`.", "",
              "Fusion fallback (groups of 3 views, worst rotation loss):", ""]  # fmt: skip
    lines += [f"- `{fb}`: {s:.4f}" for fb, s in result["fallback_scores"].items()]
    lines += ["", f"Chosen fallback: `{result['fallback']}`.", ""]
    if result.get("first_fallback"):
        lines += ["First run, without the unknown-acceptance term (see the docstring):", ""]
        lines += [f"- `{fb}`: {s:.4f}" for fb, s in result["first_fallback_scores"].items()]
        lines += ["", f"It chose `{result['first_fallback']}`.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/select_preset.md"))
    parser.add_argument(
        "--reuse",
        type=Path,
        help="an earlier run's JSON: its candidates' figures are reused (its choice rerun)",
    )
    parser.add_argument(
        "--fallback-only",
        action="store_true",
        help="rerun the fallback stage for the preset of an earlier run's <out>.json",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        table = load(args.data, Path(tmp))
    if args.fallback_only:
        result = json.loads(args.out.with_suffix(".json").read_text())
        result["first_fallback_scores"] = result.get("fallback_scores")
        result["first_fallback"] = result.get("fallback")
        result.update(fallback_stage(table, result["chosen_params"]))
    else:
        result = run(table, json.loads(args.reuse.read_text()) if args.reuse else None)
    args.out.write_text(markdown(result))
    args.out.with_suffix(".json").write_text(json.dumps(result, indent=1, default=str))
    print(markdown(result))


if __name__ == "__main__":
    main()
