"""Multi-view fusion, rejection of unknown classes and adding a class, on the real benchmark.

Run from the repository root (the real captures in ../shared/data):

    nice .venv/bin/python benchmarks/fusion_rejection.py [--data ../shared/data]

Studies, all on the honest split (mOSD learn/test, UW turntable by video, single
videos and the desk_1 sweep by contiguous frame blocks), classifier RBFSetClassifier with the
given sigma coefficient (default 2.1, the paper's Table III 2nd configuration):

1. fusion: coverage, mean labels, singleton-correct rate against the number of fused views
   K = 1, 2, 3, 5, 10, for several rules, on the UW turntable test views and on the desk_1
   sweep's test frames (groups of K views of one object, seeded, non-overlapping);
   association on desk_1 (no camera poses exist there, see below);
2. rejection: leave-one-class-out, empty-set rate of the unknown class vs the known classes,
   ROC of the max analog score;
3. add-a-class: train without a class, ``partial_fit`` it, compare the other outputs.

Prints the tables (Markdown), writes the record to ``benchmarks/fusion_rejection.json`` (the
figures of every table; no per-object scores) and the plots (PNG) to docs/figures/. Nothing
here is tuned on the test split: the acceptance threshold stays 0.5; the ROC operating point
that reaches 80 % rejection is *read off the test scores* and reported as such.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from rgbd_rbf.classify import PRESETS, RBFSetClassifier
from rgbd_rbf.datasets import calibration_groups
from rgbd_rbf.datasets.cache import (
    DEFAULT_SETTINGS,
    PAPER_SETTINGS,
    FeatureCache,
    FeatureTable,
    compute_features,
    default_cache_dir,
)
from rgbd_rbf.datasets.layouts import write_manifest_for_layout
from rgbd_rbf.datasets.manifest import load_manifest
from rgbd_rbf.datasets.samples import load_object
from rgbd_rbf.evaluation.fusion import association_report, fusion_curve, fusion_table
from rgbd_rbf.evaluation.rejection import (
    add_class_check,
    leave_one_class_out,
    rejection_at_threshold,
    rejection_table,
)
from rgbd_rbf.fusion import associate

REPO = Path(__file__).resolve().parents[1]


class GroupedRBF(RBFSetClassifier):
    """`RBFSetClassifier` that looks up each training row's calibration group itself.

    The evaluation functions call ``fit(X, y)`` / ``partial_fit(X, y)`` on clones; a
    calibrated preset needs whole-video calibration groups, which are found here from the
    rows' bytes (``GROUPS`` is filled by `main`).
    """

    GROUPS: ClassVar[dict[bytes, str]] = {}

    def _groups(self, X: Any) -> list[str]:
        return [self.GROUPS.get(np.asarray(r, float).tobytes(), "") for r in np.asarray(X)]

    def fit(self, X: Any, y: Any, groups: Any = None) -> GroupedRBF:
        return super().fit(X, y, self._groups(X) if groups is None else groups)

    def partial_fit(self, X: Any, y: Any, classes: Any = None, groups: Any = None) -> GroupedRBF:
        return super().partial_fit(X, y, classes, self._groups(X) if groups is None else groups)


LAYOUTS = ("uw-objects", "uw-pcd", "mosd", "uw-scenes-v1")
RULES = ("intersection", "product", "mean", "min")
KS = (1, 2, 3, 5, 10)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=REPO.parent / "shared" / "data")
    parser.add_argument("--out", type=Path, default=REPO / "benchmarks" / "fusion_rejection.json")
    parser.add_argument("--figures", type=Path, default=REPO / "docs" / "figures")
    parser.add_argument(
        "--sigma-coef",
        type=float,
        default=None,
        help="sigma coefficient (default: the preset's, 2.1)",
    )
    parser.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        default="paper",
        help="RBFSetClassifier preset (calibrated ones get calibration groups)",
    )
    parser.add_argument("--features", choices=("default", "paper"), default="default")
    parser.add_argument("--cache", type=Path, default=None, help="signature cache folder")
    parser.add_argument("--fallback", default="majority", help="intersection fallback")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--split-rule", choices=("default", "extrapolate", "random"), default="default",
        help="default = the honest split; random only for comparison (it flatters)",
    )  # fmt: skip
    return parser.parse_args(argv)


def load_benchmark(args: argparse.Namespace, workdir: Path) -> tuple[FeatureTable, dict]:
    """Features of every layout (honest split) and, per row, its source layout."""
    settings = PAPER_SETTINGS if args.features == "paper" else DEFAULT_SETTINGS
    cache = FeatureCache(args.cache or default_cache_dir())
    tables, sources, manifests = [], [], {}
    for layout in LAYOUTS:
        path = workdir / f"{layout}.csv"
        write_manifest_for_layout(args.data, layout, path, split_rule=args.split_rule)
        table = compute_features(path, settings=settings, cache=cache, progress=True)
        skipped = len(table.report.problems)
        print(f"{layout}: {len(table)} objects ({skipped} rows skipped)", file=sys.stderr)
        tables.append(table)
        sources.append(np.full(len(table), layout))
        manifests[layout] = path
    joined = FeatureTable(
        *(np.concatenate([getattr(t, name) for t in tables]) for name in _COLUMNS),
        settings=settings,
    )
    return joined, {"source": np.concatenate(sources), "manifests": manifests}


_COLUMNS = ("X", "labels", "objects", "views", "splits", "paths", "lines")


def fusion_study(model, test: FeatureTable, source: np.ndarray, args) -> dict:
    """Fusion curves on the turntable test views and on the desk_1 test frames."""
    sets, scores = model.predict_set(test.X), model.decision_function(test.X)
    parts = {
        "uw-turntable": np.isin(source, ("uw-objects", "uw-pcd")),
        "desk_1": source == "uw-scenes-v1",
    }
    out = {}
    for name, mask in parts.items():
        rows = fusion_curve(
            sets[mask], scores[mask], test.labels[mask], test.objects[mask], model.classes_,
            ks=KS, rules=RULES, fallback=args.fallback, random_state=args.seed,
        )  # fmt: skip
        print(f"\n### Fusion, {name} test views ({mask.sum()} views)\n")
        print(fusion_table(rows))
        out[name] = rows
    return out


def desk_association(manifest: Path, settings, gate: float = 0.1) -> dict:
    """Association on the desk_1 sweep, which has no camera poses.

    The sweep is hand-held and UW Scenes v1 ships no poses, so a shared frame does not exist.
    Shown: (a) the camera frame used as if it were shared (no pose: how far that gets), and
    (b) the ground-truth ``object`` column, which the fusion study uses.
    """
    rows = load_manifest(manifest).rows
    centroids, objects, views = [], [], []
    for row in rows:
        try:
            points, _ = load_object(row, clean=settings.clean, base=manifest.parent)
        except (ValueError, OSError):
            continue  # the row the feature table skipped too (empty object)
        centroids.append(points.mean(axis=0))
        objects.append(row.object)
        views.append(row.view)
    centroids = np.array(centroids)
    groups = associate(centroids, gate=gate, view_ids=np.array(views))
    report = association_report(groups, objects)
    report_gt = association_report(objects, objects)
    print(f"\n### Association on desk_1 ({len(objects)} observations, gate {gate} m)\n")
    print("| frame used | groups | objects | purity | homogeneity | completeness | ARI |")
    print("|---|---|---|---|---|---|---|")
    for name, r in (("camera frame, no pose", report), ("ground truth (object)", report_gt)):
        print(
            f"| {name} | {r['n_groups']} | {r['n_objects']} | {r['purity']:.3f} | "
            f"{r['homogeneity']:.3f} | {r['completeness']:.3f} | {r['adjusted_rand']:.3f} |"
        )
    return {"camera_frame_no_pose": report, "gate_m": gate}


def rejection_study(model_params: dict, train: FeatureTable, test: FeatureTable) -> dict:
    """Leave-one-class-out over the training classes (test classes unknown to all: apart)."""
    known = np.isin(test.labels, train.labels)
    study = leave_one_class_out(
        GroupedRBF(**model_params), train.X, train.labels, test.X[known], test.labels[known]
    )
    print("\n### Rejection, leave-one-class-out (threshold 0.5 = empty label set)\n")
    print(rejection_table(study))
    fpr, tpr, thresholds = study.roc()
    point = _operating_point(study, thresholds, target=0.8) | {"target": 0.8}
    print(
        f"\nPooled ROC AUC {study.auc():.3f}. To reject >= 80 % of unknown objects the max-score"
        f" threshold must be {point['threshold']:.3g} (read off the test scores): known coverage"
        f" {100 * point['known_coverage']:.1f} %,"
        f" known rejected {100 * point['known_rejected']:.1f} %."
    )
    return {
        "folds": study.folds,
        "pooled": study.summary,
        "at_80pct_rejection": point,
        "roc": {"fpr": fpr.tolist(), "tpr": tpr.tolist()},
    }


def _operating_point(study, thresholds: np.ndarray, target: float) -> dict:
    """Smallest max-score threshold that rejects at least ``target`` of the unknown objects."""
    for t in np.unique(np.concatenate([thresholds[np.isfinite(thresholds)], [0.5]])):
        point = rejection_at_threshold(
            study.max_score, study.is_unknown, study.true_score, np.nextafter(t, np.inf)
        )
        if point["unknown_rejected"] >= target:
            return point
    return rejection_at_threshold(study.max_score, study.is_unknown, study.true_score, np.inf)


def add_class_study(model_params: dict, train: FeatureTable, test: FeatureTable) -> list[dict]:
    """Each class in turn trained last with partial_fit."""
    known = np.isin(test.labels, train.labels)
    rows = []
    print("\n### Add a class with partial_fit (the other classes' outputs before vs after)\n")
    print(
        "| added | networks identical | sets identical | scores bit-identical | max |Δscore| | "
        "new-class coverage % | other objects gaining it |"
    )
    print("|---|---|---|---|---|---|---|")
    for label in np.unique(train.labels):
        r = add_class_check(
            GroupedRBF(**model_params), train.X, train.labels,
            test.X[known], test.labels[known], label,
        )  # fmt: skip
        cov = "–" if r["new_class_coverage"] is None else f"{100 * r['new_class_coverage']:.1f}"
        print(
            f"| {label} | {r['networks_identical']} | {r['sets_identical']} | "
            f"{r['scores_identical']} | {r['max_abs_score_change']:.1e} | {cov} | "
            f"{r['gained_new_label']} / {r['n_other']} |"
        )
        rows.append(r)
    return rows


def plot(results: dict, out: Path) -> dict[str, str]:
    """The fusion curves and the ROC as PNG files in ``out``; their paths relative to docs/."""
    from rgbd_rbf.plots import require_matplotlib

    plt = require_matplotlib()
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    for name, rows in results["fusion"].items():
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
        for rule in RULES:
            sel = [r for r in rows if r["rule"] == rule and r["n_groups"]]
            ks = [r["k"] for r in sel]
            for ax, key in zip(axes, ("coverage", "singleton_correct_rate", "mean_labels"),
                               strict=True):  # fmt: skip
                ax.plot(ks, [r[key] for r in sel], marker="o", label=rule)
                ax.set_xlabel("fused views K")
                ax.set_title(key.replace("_", " "))
        axes[1].axhline(0.9, color="grey", linestyle=":", label="target 90 %")
        axes[0].legend(fontsize=8)
        fig.suptitle(f"Fusion of K views, {name} test split")
        fig.tight_layout()
        written[f"fusion_{name}"] = _save(fig, out / f"fusion_{name}.png")
        plt.close(fig)
    roc = results["rejection"]["roc"]
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot(roc["fpr"], roc["tpr"], label=f"AUC {results['rejection']['pooled']['auc']:.3f}")
    ax.plot([0, 1], [0, 1], color="grey", linestyle=":")
    ax.set_xlabel("known objects rejected")
    ax.set_ylabel("unknown objects rejected")
    ax.set_title("Rejection by max analog score (LOCO)")
    ax.legend()
    fig.tight_layout()
    written["rejection_roc"] = _save(fig, out / "rejection_roc.png")
    plt.close(fig)
    return written


def _save(fig: Any, path: Path) -> str:
    """Save ``fig`` to ``path``; return the path as docs/results.md links it."""
    fig.savefig(path, dpi=120)
    return Path(os.path.relpath(path.resolve(), REPO / "docs")).as_posix()


def finite(value: Any) -> Any:
    """``value`` with every NaN replaced by None (JSON has no NaN).

    Examples
    --------
    >>> finite({"a": [1.0, float("nan")], "b": (2, np.float64("nan"))})
    {'a': [1.0, None], 'b': [2, None]}
    """
    if isinstance(value, dict):
        return {str(key): finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite(item) for item in value]
    if isinstance(value, np.generic):
        value = value.item()
    return None if isinstance(value, float) and np.isnan(value) else value


def record(results: dict, args: argparse.Namespace, seconds: float) -> dict:
    """The committed record: the run's figures without the per-object ROC points.

    Examples
    --------
    >>> args = argparse.Namespace(data=Path("d"), out=Path("o"), figures=Path("f"), cache=None,
    ...                           preset="paper", seed=0)
    >>> results = {"rejection": {"pooled": {"auc": 0.9}, "roc": {"fpr": [0.0], "tpr": [1.0]}}}
    >>> doc = record(results, args, 1.5)
    >>> sorted(doc["rejection"]), doc["parameters"]
    (['pooled'], {'preset': 'paper', 'seed': 0})
    """
    paths = ("data", "out", "figures", "cache")  # where this machine keeps files: not results
    kept = {key: value for key, value in vars(args).items() if key not in paths}
    rejection = {key: value for key, value in results["rejection"].items() if key != "roc"}
    return finite(
        {
            "date": time.strftime("%Y-%m-%d", time.gmtime()),
            "command": " ".join(["benchmarks/fusion_rejection.py", *sys.argv[1:]]),
            "commit": subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO,
                                     capture_output=True, text=True, check=False).stdout.strip(),
            "seconds": seconds,
            "load_average": list(os.getloadavg()),
            "parameters": kept,
            **results,
            "rejection": rejection,
        }
    )  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table, extra = load_benchmark(args, Path(tmp))
        train_mask, test_mask = table.splits == "train", table.splits == "test"
        train, test = table.take(np.flatnonzero(train_mask)), table.take(np.flatnonzero(test_mask))
        params = dict(PRESETS[args.preset])
        if args.sigma_coef is not None:
            params["sigma_coef"] = args.sigma_coef
        GroupedRBF.GROUPS.update(  # the calibration groups `rgbd-rbf train` uses
            (np.asarray(x, float).tobytes(), str(g))
            for x, g in zip(train.X, calibration_groups(train.objects, train.views), strict=True)
        )
        model = GroupedRBF(**params).fit(train.X, train.labels)
        print(f"\nclasses {model.classes_.tolist()}; train {len(train)}, test {len(test)};"
              f" features {args.features}, preset {args.preset} {params},"
              f" split rule {args.split_rule}")  # fmt: skip
        results = {
            "classifier": model.get_params() | {"classes": model.classes_.tolist()},
            "n_train": len(train),
            "n_test": len(test),
            "fusion": fusion_study(model, test, extra["source"][test_mask], args),
            "association_desk_1": desk_association(
                extra["manifests"]["uw-scenes-v1"], table.settings
            ),
            "rejection": rejection_study(params, train, test),
            "add_class": add_class_study(params, train, test),
        }
    results["figures"] = plot(results, args.figures)
    seconds = time.perf_counter() - start
    args.out.write_text(json.dumps(record(results, args, seconds), indent=1) + "\n")
    print(f"\nwrote {args.out} and {args.figures} in {seconds:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
