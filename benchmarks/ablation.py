"""Ablation of the RBF label-set classifier on views never seen in training (issue 6).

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
from rgbd_rbf.datasets import PAPER_SETTINGS, compute_features, write_manifest_for_layout
from rgbd_rbf.evaluation.baselines import make_baselines
from rgbd_rbf.evaluation.conformal import SplitConformalClassifier, calibration_split

ROBUST = RBFSetClassifier.from_preset("robust").get_params()
STEPS: list[tuple[str, dict[str, Any] | None]] = [
    ("faithful (Table III), cleaned SI features", {}),
    ("+ shape_transform='log'", {"shape_transform": "log"}),
    ("+ scaling='standard'", {"shape_transform": "log", "scaling": "standard"}),
    ("+ combine='sum-distance' (uncalibrated)",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-distance"}),
    ("+ coverage=0.95 (pooled), sum-distance",
     {"shape_transform": "log", "scaling": "standard", "combine": "sum-distance",
      "coverage": 0.95}),
    ("+ combine='sum-centre-distance' = robust preset", None),
]  # fmt: skip
ALTERNATIVES: list[tuple[str, dict[str, Any]]] = [
    ("robust, combine='and' (Algorithm 2) calibrated", {"combine": "and"}),
    ("robust, combine='product' calibrated", {"combine": "product"}),
    ("robust, combine='mean' calibrated", {"combine": "mean"}),
    ("robust, sigma_rule='median-nn'", {"sigma_rule": "median-nn"}),
    ("robust, scaling='class' (per-axis widths)", {"scaling": "class"}),
    ("robust, group_weights='calibrated'", {"group_weights": "calibrated"}),
    ("robust, calibration='class'", {"calibration": "class"}),
    ("robust, coverage=0.9", {"coverage": 0.9}),
    ("robust, sigma_coef=1.0", {"sigma_coef": 1.0}),
]


def calibration_group(obj: str, view: str) -> str:
    """Calibration group of one object: video, block of frames, or mOSD frame.

    Neighbouring turntable frames are near-duplicates, so whole videos (UW turntable),
    20-frame blocks (banana, one video), 16-frame blocks (desk_1 sweep) or frames (mOSD,
    one scene per frame) go to one side of any split.
    """
    if view.startswith("desk_1_"):
        return f"{obj}:{int(view.split('_')[-1]) // 16}"
    if view.startswith(("learn", "test")):
        return view
    video, frame = view.split("_")[:2]
    if obj.startswith("banana"):
        return f"{obj}:{int(frame) // 20}"
    return f"{obj}:{video}"


def load(data: Path, rule: str, tmp: Path, paper: bool = False) -> dict[str, np.ndarray]:
    """Features, labels, splits and calibration groups of one split rule."""
    manifest = tmp / f"manifest_{rule}.csv"
    write_manifest_for_layout(data, "all", manifest, split_rule=rule)
    kwargs = {"settings": PAPER_SETTINGS} if paper else {}
    t = compute_features(manifest, progress=False, **kwargs)
    groups = np.array([calibration_group(o, v) for o, v in zip(t.objects, t.views, strict=True)])
    return {"X": t.X, "y": t.y.astype(str), "split": t.splits, "groups": groups}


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


def validation(d: dict[str, np.ndarray], params: dict[str, Any]) -> dict[str, Any]:
    """Figures on held-out training groups (a quarter of each class's groups)."""
    tr = np.flatnonzero(d["split"] == "train")
    fit, val = calibration_split(d["y"][tr], d["groups"][tr], fraction=0.25, random_state=0)
    fit, val = tr[fit], tr[val]
    clf = RBFSetClassifier(**params).fit(d["X"][fit], d["y"][fit], groups=d["groups"][fit])
    known = np.isin(d["y"][val], clf.classes_)
    return set_figures(clf.predict_set(d["X"][val][known]), clf.classes_, d["y"][val][known])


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


def run(data: Path, rule: str, tmp: Path) -> str:
    """The whole ablation on one split rule, as Markdown."""
    d, dp = load(data, rule, tmp), load(data, rule, tmp, paper=True)
    rows = [rbf_row("faithful (Table III), paper features (raw, mm, degrees)", dp, {})]
    for name, params in STEPS:
        rows.append(rbf_row(name, d, ROBUST if params is None else params))
    robust = rows[-1]
    for name, change in ALTERNATIVES:
        rows.append(rbf_row(name, d, {**ROBUST, **change}))
    rows += baseline_rows(d, [robust["coverage"], 0.95, 0.9])
    n_test = int(
        ((d["split"] == "test") & np.isin(d["y"], np.unique(d["y"][d["split"] == "train"]))).sum()
    )
    per_class = ", ".join(f"{c} {v:.2f}" for c, v in robust["per_class"].items())
    return (
        f"### split rule `{rule}` ({n_test} test objects of known classes)\n\n{table(rows)}\n"
        f"Robust preset, coverage per class on the test side: {per_class}.\n"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/ablation.md"))
    parser.add_argument("--rules", nargs="+", default=["default", "random"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        text = "\n".join(run(args.data, rule, Path(tmp)) for rule in args.rules)
    args.out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
