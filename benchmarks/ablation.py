"""Ablation of the RBF label-set classifier on views never seen in training.

Superseded for choosing defaults: this ablation and its selection look at one
split, and its first figures were made with the test side in view. The preset is now chosen
by ``benchmarks/select_preset.py`` (nested validation on every rotation) and measured by
``benchmarks/shift_protocol.py``. Kept to reproduce ``benchmarks/ablation.md``: its rows are
the *previous* robust preset (``select_preset.ROBUST_V1``) and its variations.

Recomputes (or reads from the feature cache) the signatures of every labelled object of
``../shared/data`` for the honest split (UW turntable: train videos 1 + 4, test video 2 = a
new camera elevation; banana and desk_1 by contiguous blocks; mOSD learn/test) and, for
reference, the random split, then measures, with the *same* training and test objects:

* the paper-faithful classifier (paper features, and the default cleaned features);
* each option of `RBFSetClassifier` added one at a time, and the alternatives tried;
* the ``"robust"`` preset;
* k-NN and SVM top-1, and split-conformal k-NN / SVM calibrated to the robust sets' coverage.

For every RBF configuration a *validation* figure is measured first, inside the training
split only (fit on part of the training groups, score the held-out groups): that is what the
preset was chosen on; the test figures are reported once per configuration.

Run (about a minute on 2 cores)::

    .venv/bin/python benchmarks/ablation.py --data ../shared/data --out benchmarks/ablation.md
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf import RBFSetClassifier
from rgbd_rbf.datasets import (
    PAPER_SETTINGS,
    calibration_groups,
    compute_features,
    write_manifest_for_layout,
)
from rgbd_rbf.evaluation.baselines import make_baselines
from rgbd_rbf.evaluation.conformal import SplitConformalClassifier

# the robust preset before the nested selection of benchmarks/select_preset.py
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

# the previous robust preset, the one this ablation was made for (see the docstring)
ROBUST = {**RBFSetClassifier().get_params(), **ROBUST_V1}
STEPS: list[tuple[str, dict[str, Any] | None]] = [
    ("faithful (Table III), cleaned SI features", {}),
    ("+ shape_transform='log'", {"shape_transform": "log"}),
    ("+ scaling='standard'", {"shape_transform": "log", "scaling": "standard"}),
    ("+ combine='sum-distance' (uncalibrated)",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-distance"}),
    ("+ coverage=0.95 (pooled), sum-distance",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-distance",
      "coverage": 0.95}),
    ("+ combine='sum-centre-distance'",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-centre-distance",
      "coverage": 0.95}),
    ("+ group_weights='calibrated'",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-centre-distance",
      "coverage": 0.95, "group_weights": "calibrated"}),
    ("+ relative_margin=1.25, coverage=0.95 (chosen on validation)",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-centre-distance",
      "coverage": 0.95, "group_weights": "calibrated", "relative_margin": 1.25}),
    ("+ coverage=0.97 = robust preset (nominal level chosen on validation)", None),
]  # fmt: skip
ALTERNATIVES: list[tuple[str, dict[str, Any]]] = [
    ("robust, relative_margin=None", {"relative_margin": None}),
    ("robust, relative_margin='auto'", {"relative_margin": "auto"}),
    ("robust, relative_margin=1.5", {"relative_margin": 1.5}),
    ("robust, relative_margin=1.0 (top-1 with rejection)", {"relative_margin": 1.0}),
    ("robust, group_weights=None", {"group_weights": None}),
    ("robust, combine='sum-distance'", {"combine": "sum-distance"}),
    ("robust, combine='and' (Algorithm 2) calibrated",
     {"combine": "and", "group_weights": None}),
    ("robust, combine='product' calibrated", {"combine": "product", "group_weights": None}),
    ("robust, combine='mean' calibrated", {"combine": "mean", "group_weights": None}),
    ("robust, sigma_rule='median-nn'", {"sigma_rule": "median-nn"}),
    ("robust, scaling='class' (per-axis widths)", {"scaling": "class"}),
    ("robust, calibration='class'", {"calibration": "class"}),
    ("robust, coverage=0.9", {"coverage": 0.9}),
    ("robust, coverage=0.95", {"coverage": 0.95}),
    ("robust, coverage=0.98", {"coverage": 0.98}),
    ("robust, sigma_coef=1.0", {"sigma_coef": 1.0}),
]  # fmt: skip


def load(data: Path, rule: str, tmp: Path, paper: bool = False) -> dict[str, np.ndarray]:
    """Features, labels, splits and calibration groups of one split rule."""
    manifest = tmp / f"manifest_{rule}.csv"
    write_manifest_for_layout(data, "all", manifest, split_rule=rule)
    kwargs = {"settings": PAPER_SETTINGS} if paper else {}
    t = compute_features(manifest, progress=False, **kwargs)
    groups = calibration_groups(t.objects, t.views)  # the rule `rgbd-rbf train` uses
    names = {"objects": np.asarray(t.objects, dtype=str), "views": np.asarray(t.views, dtype=str)}
    d = {"X": t.X, "y": t.y.astype(str), "split": t.splits, "groups": groups, **names}
    d["side"] = validation_sides(d)
    return d


def set_figures(sets: np.ndarray, classes: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Coverage, mean labels, singleton-correct, empty rate and the worst class's coverage."""
    col = np.searchsorted(classes, y)
    hit = sets[np.arange(len(y)), col]
    size = sets.sum(axis=1)
    per_class = {c: float(hit[y == c].mean()) for c in np.unique(y)}
    worst = min(per_class, key=per_class.get)
    return {
        "coverage": hit.mean(),
        "labels": size.mean(),
        "single": (hit & (size == 1)).mean(),
        "empty": (size == 0).mean(),
        "worst": f"{per_class[worst]:.2f} {worst}",
        "per_class": per_class,
    }


def throughput(clf: Any, X: np.ndarray, n: int = 20000) -> float:
    """Objects per second of ``predict_set`` on ``n`` rows (test rows repeated)."""
    rows = np.resize(X, (n, X.shape[1]))
    clf.predict_set(rows[:100])
    start = time.perf_counter()
    clf.predict_set(rows)
    return n / (time.perf_counter() - start)


def validation_side(view: str, frame: int, median: float) -> str:
    """Side ("A" or "B") of one training object in the validation split (training data only).

    mOSD (one scene per frame): learn frames 0–8 and 33–38 vs 9–16 and 39–44. Every video
    (UW turntable videos, banana, the desk_1 sweep): frames up to the median training frame
    of that object's video vs the later ones, i.e. the first vs the second half of the
    turntable's turn. Both sides keep both training elevations of the UW objects, so that
    the calibration inside a side still holds out whole videos (elevations), as in the
    final fit. (Video 1 vs video 4 was tried first and is uninformative: trained on one
    elevation, apple and bowl get 0 % top-1 on the other, so no option can be ranked.)
    """
    if view.startswith("learn"):
        return "A" if frame <= 8 or 33 <= frame <= 38 else "B"
    return "A" if frame <= median else "B"


def validation_sides(d: dict[str, np.ndarray]) -> np.ndarray:
    """Validation side of every training row ("" for test rows)."""
    tr = d["split"] == "train"
    frames = np.array([_frame(v) for v in d["views"]])
    video = np.array([f"{o}:{_video(v)}" for o, v in zip(d["objects"], d["views"], strict=True)])
    median = {g: float(np.median(frames[tr & (video == g)])) for g in np.unique(video[tr])}
    sides = [
        validation_side(v, f, median[g]) if t else ""
        for v, f, g, t in zip(d["views"], frames, video, tr, strict=True)
    ]
    return np.array(sides)


def _frame(view: str) -> int:
    """Frame number of a view name: ``learn12`` → 12, ``desk_1_25`` → 25, ``4_121`` → 121."""
    if view.startswith(("learn", "test")):
        return int(view.removeprefix("learn").removeprefix("test"))
    return int(view.split("_")[-1] if view.startswith("desk_1_") else view.split("_")[1])


def _video(view: str) -> str:
    """Video of a view name (mOSD frames and the desk sweep count as one video each)."""
    if view.startswith(("learn", "test", "desk_1_")):
        return view.rstrip("0123456789")
    return view.split("_")[0]


def validation(d: dict[str, np.ndarray], params: dict[str, Any]) -> dict[str, Any]:
    """Figures of ``params`` on the validation split, averaged over both directions.

    Fit on side A of the training split (calibration groups as usual inside it), measure on
    the known-class objects of side B, and the other way round; the test split is not used.
    """
    runs = []
    for fit_side, val_side in (("A", "B"), ("B", "A")):
        fit, val = d["side"] == fit_side, d["side"] == val_side
        clf = RBFSetClassifier(**params).fit(d["X"][fit], d["y"][fit], groups=d["groups"][fit])
        val &= np.isin(d["y"], clf.classes_)
        runs.append(set_figures(clf.predict_set(d["X"][val]), clf.classes_, d["y"][val]))
    out = {
        k: float(np.mean([r[k] for r in runs])) for k in ("coverage", "labels", "single", "empty")
    }
    out["worst"] = min(min(r["per_class"].values()) for r in runs)
    return out


def candidates() -> list[dict[str, Any]]:
    """The configurations the selection protocol chooses among (nominal coverage 0.95)."""
    base = {"shape_transform": "log", "scaling": "standard", "coverage": 0.95}
    out = []
    for combine in ("sum-centre-distance", "sum-distance"):
        for weights in (None, "calibrated"):
            for margin in (None, "auto", 3.0, 2.0, 1.5, 1.25):
                out.append({**base, "combine": combine, "group_weights": weights,
                            "relative_margin": margin})  # fmt: skip
    return out


#: The project's coverage target and the nominal levels the protocol may pick.
TARGET_COVERAGE = 0.97
NOMINAL_LEVELS = (0.95, 0.96, 0.97, 0.98, 0.99)


def select(d: dict[str, np.ndarray]) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The selection protocol: validation figures of every candidate and the chosen one.

    Rule (fixed before any test figure is computed): among the candidates whose validation
    coverage is at most 1 point below that of the same ``combine`` without margin and
    weights, take the one with the largest validation singleton-correct rate; then, for that
    configuration, the smallest nominal coverage of `NOMINAL_LEVELS` whose validation
    coverage reaches `TARGET_COVERAGE` (the level a user asks for is a choice of the
    target, not of the test split).
    """
    rows = [{"params": c, "val": validation(d, c)} for c in candidates()]
    plain = {
        r["params"]["combine"]: r["val"]["coverage"]
        for r in rows
        if r["params"]["relative_margin"] is None and r["params"]["group_weights"] is None
    }
    ok = [r for r in rows if r["val"]["coverage"] >= plain[r["params"]["combine"]] - 0.01]
    best = max(ok, key=lambda r: r["val"]["single"])
    chosen = best["params"]
    for level in NOMINAL_LEVELS:
        row = {"params": {**chosen, "coverage": level}}
        row["val"] = best["val"] if level == chosen["coverage"] else validation(d, row["params"])
        if level != chosen["coverage"]:
            rows.append(row)
        if row["val"]["coverage"] >= TARGET_COVERAGE:
            return row["params"], rows
    return chosen, rows


def selection_table(rows: list[dict[str, Any]], chosen: dict[str, Any]) -> str:
    """Markdown table of the candidates' validation figures (no test figures)."""
    lines = [
        "| combine | group_weights | relative_margin | coverage (nominal) | val. coverage | "
        "val. labels | val. singleton-correct | val. worst class | chosen |",
        "|" + "---|" * 9,
    ]
    for r in rows:
        p, v = r["params"], r["val"]
        lines.append(
            f"| {p['combine']} | {p['group_weights']} | {p['relative_margin']} | "
            f"{p['coverage']} | {100 * v['coverage']:.1f} | {v['labels']:.3f} | "
            f"{100 * v['single']:.1f} | "
            f"{v['worst']:.2f} | {'**yes**' if p == chosen else ''} |"
        )
    return "\n".join(lines) + "\n"


def rbf_row(name: str, d: dict[str, np.ndarray], params: dict[str, Any]) -> dict[str, Any]:
    """One RBF configuration: validation figures, then test figures, nodes and speed."""
    tr, te = d["split"] == "train", d["split"] == "test"
    clf = RBFSetClassifier(**params).fit(d["X"][tr], d["y"][tr], groups=d["groups"][tr])
    te &= np.isin(d["y"], clf.classes_)
    row = set_figures(clf.predict_set(d["X"][te]), clf.classes_, d["y"][te])
    row.update(name=name, val=validation(d, params), nodes=int(clf.n_nodes_.sum()))
    row["speed"] = throughput(clf, d["X"][te])
    return row


def baseline_rows(d: dict[str, np.ndarray], coverages: list[float]) -> list[dict[str, Any]]:
    """k-NN / SVM top-1 and split-conformal sets at each of ``coverages``, same split."""
    tr, te = d["split"] == "train", d["split"] == "test"
    te &= np.isin(d["y"], np.unique(d["y"][tr]))
    rows = []
    for name, (model, proba) in make_baselines().items():
        fitted = model.fit(d["X"][tr], d["y"][tr])
        top1 = fitted.predict(d["X"][te]) == d["y"][te]
        one = np.zeros((te.sum(), len(fitted.classes_)), bool)
        one[np.arange(te.sum()), np.searchsorted(fitted.classes_, fitted.predict(d["X"][te]))] = 1
        row = set_figures(one, fitted.classes_, d["y"][te])
        row.update(name=f"{name} top-1 ({100 * top1.mean():.1f} %)", nodes=None,
                   speed=throughput(_Sets(fitted), d["X"][te]))  # fmt: skip
        rows.append(row)
        for coverage in coverages:
            alpha = float(np.clip(1 - coverage, 0.01, 0.95))
            cp = SplitConformalClassifier(proba, alpha=alpha).fit(
                d["X"][tr], d["y"][tr], d["groups"][tr]
            )
            row = set_figures(cp.predict_set(d["X"][te]), cp.classes_, d["y"][te])
            row.update(name=f"{name} split-conformal, target {100 * (1 - alpha):.1f} %",
                       nodes=None, speed=throughput(cp, d["X"][te]))  # fmt: skip
            rows.append(row)
    return rows


class _Sets:
    """Adapter: ``predict_set`` of a point classifier (for the throughput figure)."""

    def __init__(self, model: Any) -> None:
        self.model = model

    def predict_set(self, X: np.ndarray) -> np.ndarray:
        return self.model.predict(X)


def table(rows: list[dict[str, Any]]) -> str:
    """Markdown table of the rows."""
    head = (
        "| configuration | val. coverage | val. labels | coverage | mean labels | "
        "singleton-correct | empty | worst class coverage | nodes | predict (obj/s) |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        v = r.get("val")
        vc = f"{100 * v['coverage']:.1f}" if v else "-"
        vl = f"{v['labels']:.2f}" if v else "-"
        nodes = "-" if r["nodes"] is None else str(r["nodes"])
        lines.append(
            f"| {r['name']} | {vc} | {vl} | {100 * r['coverage']:.1f} | {r['labels']:.3f} | "
            f"{100 * r['single']:.1f} | {100 * r['empty']:.1f} | {r['worst']} | {nodes} | "
            f"{r['speed']:,.0f} |"
        )
    return "\n".join(lines) + "\n"


def run(data: Path, rule: str, tmp: Path, protocol: bool) -> str:
    """The whole ablation on one split rule, as Markdown (with the selection protocol)."""
    d, dp = load(data, rule, tmp), load(data, rule, tmp, paper=True)
    text = f"### split rule `{rule}`\n\n"
    if protocol:
        chosen, candidates_rows = select(d)
        same = all(ROBUST[k] == v for k, v in chosen.items())
        text += (
            "Selection protocol (validation inside the training split only, see "
            "`validation_side`):\n\n" + selection_table(candidates_rows, chosen) + "\n"
            f"Chosen: `{chosen}`; the `robust` preset "
            f"{'is this configuration' if same else 'DIFFERS from it'}.\n\n"
        )
    rows = [rbf_row("faithful (Table III), paper features (raw, mm, degrees)", dp, {})]
    for name, params in STEPS:
        rows.append(rbf_row(name, d, ROBUST if params is None else params))
    robust = rows[-1]
    for name, change in ALTERNATIVES:
        rows.append(rbf_row(name, d, {**ROBUST, **change}))
    rows += baseline_rows(d, [robust["coverage"], 0.95, 0.9])
    known = np.isin(d["y"], np.unique(d["y"][d["split"] == "train"]))
    n_test = int(((d["split"] == "test") & known).sum())
    per_class = ", ".join(f"{c} {v:.2f}" for c, v in robust["per_class"].items())
    return (
        f"{text}Test figures ({n_test} test objects of known classes):\n\n{table(rows)}\n"
        f"Robust preset, coverage per class on the test side: {per_class}.\n"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/ablation.md"))
    parser.add_argument("--rules", nargs="+", default=["default", "random"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        text = "\n".join(
            run(args.data, rule, Path(tmp), protocol=rule == "default") for rule in args.rules
        )
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
