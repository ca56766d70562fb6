"""Recognition on segmented regions: the shift protocol, mOSD objects segmented.

Run from the repository root (real captures in ../shared/data; signatures cached)::

    nice .venv/bin/python benchmarks/shift_protocol_segmented.py [--data ../shared/data]
        [--preset robust] [--out benchmarks/shift_protocol_segmented]

writes ``<out>.md`` (tables) and ``<out>.json`` (every figure). One command; re-run it when the
default segmentation changes (the manifest and the signature cache follow the segmentation).

This file was committed BEFORE it was first run on the real data. Nothing is tuned here: the
preset, its parameters and every baseline are the ones ``benchmarks/shift_protocol.py``
evaluates; the test sides are looked at once, to report.

What changes against ``shift_protocol.py``
------------------------------------------
The mOSD objects of the benchmark table (boxes: learn 0–16 / test 0–15, cylinders: learn 33–44 /
test 31–42) are built with ``layout_rows(..., regions="segmented")``: each frame segmented by
``rgbd_rbf.segment`` (default mode and parameters, the package's default at the commit named in
the output), each region labelled with the ground-truth object it matches at IoU ≥ 0.5 (its
class), the other regions as ``background``, and the ground-truth objects no region matches as
*missed* (:func:`rgbd_rbf.datasets.missed_objects`). The UW rows are the same in both tables.

Three conditions, each on the 6 rotations of :func:`rgbd_rbf.datasets.shift_rotations`
(computed on each condition's own table; same names):

* ``ground-truth`` — both sides from the ground-truth masks (the shift protocol's table);
* ``segmented`` — both sides from segmented regions (what a robot trained and tested on its
  own segmentation meets);
* ``gt-train, seg-test`` — trained on the ground-truth rotation's training side, tested on the
  segmented rotation's test side (annotated masks to learn from, segmentation in use).

Methods (shrunk from the shift protocol to fit the CPU budget, as the task allows): ``rbf
<preset>`` fitted as ``rgbd-rbf train`` does (``fit_like_train``), ``k-NN top-1``, ``SVM
top-1``, ``1-NN log top-1``, and split-conformal ``k-NN`` / ``SVM`` calibrated on the training
side's inner folds at the preset's coverage — exactly the shift protocol's definitions. Not
run here: the paper's classifier, leave-one-class-out, leave-one-instance-out, validation
figures (they do not depend on where mOSD regions come from more than the rows above show).

Figures per rotation, method and condition, over the test side's **objects** (ground-truth
objects of a trained class; on segmented sides a missed object counts as one object that is
not covered, has no singleton and a wrong top-1 — an error for every method):

* ``coverage`` (true class in the set), ``singleton_correct``, ``top1``, per class and overall,
  and over the mOSD objects alone (``mosd``);
* ``mean_labels`` and ``empty`` over the objects that have a region (missed ones have no set);
* ``missed``: the test side's ground-truth objects no region matches;
* background regions of the test side's mOSD frames (the rotation's mOSD test part only;
  ``background`` is never trained): ``rejected`` = share answered with the empty set,
  ``accepted`` = the rest (a top-1 method accepts every region).

The cereal-box probe and other unknown-category objects are left out of the set figures, as in
the shift protocol. Summaries: mean over rotations, worst rotation (lowest coverage), worst
class (lowest class coverage over every rotation).

Objects from other captures (touching objects): mOSD stacked boxes (learn
17–24, class box) and occluded scenes (learn 25–32, no class) scored by each rotation's preset
model of the ``ground-truth`` and ``segmented`` conditions; on segmented regions missed boxes
count as not covered, background regions as unknowns. Segmentation alone: per frame category
and side, ground-truth objects, matched, missed, background regions, mean IoU of the matches.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.datasets import (
    BACKGROUND_LABEL,
    FeatureTable,
    ManifestRow,
    RegionMatch,
    Rotation,
    compute_features,
    load_manifest,
    match_frame,
    missed_objects,
    shift_rotations,
    write_manifest,
    write_manifest_for_layout,
)
from rgbd_rbf.datasets.segmented import segmented_frame_rows
from rgbd_rbf.evaluation import (
    FoldConformalClassifier,
    fit_like_train,
    log_shape_1nn,
    make_baselines,
    relative_folds,
)
from rgbd_rbf.evaluation.segmented_report import segmented_markdown

CONDITIONS = ("ground-truth", "segmented", "gt-train, seg-test")
MOSD_CLASSES = ("box", "cylinder")
MOSD = "osd-mosd-pcl"
SEGMENTATION_CODE = ("src/rgbd_rbf/_segment_options.py", "src/rgbd_rbf/pipeline.py")
"""Besides ``segmentation/``: where ``rgbd_rbf.segment``'s defaults live."""


# ------------------------------------------------------------------------------------ data


def tables(data: Path, tmp: Path) -> dict[str, FeatureTable]:
    """The benchmark table with ground-truth and with segmented mOSD objects."""
    out = {}
    for regions in ("ground-truth", "segmented"):
        manifest = tmp / f"{regions}.csv"
        write_manifest_for_layout(data, "all", manifest, regions=regions)
        out[regions] = compute_features(manifest, progress=False)
    return out


def test_part(rotation: Rotation) -> str:
    """The mOSD part a rotation tests: ``video1:learn>test`` → ``test``."""
    return rotation.name.split(":")[1].split(">")[1]


def missed_on(missed: list[ManifestRow], part: str) -> Counter[str]:
    """Missed ground-truth objects per class in the mOSD frames of ``part``."""
    return Counter(r.label for r in missed if r.view.startswith(part))


# ------------------------------------------------------------------------------- methods


def method_sets(
    train: FeatureTable, tr: np.ndarray, folds: list, test: FeatureTable, te: np.ndarray, preset
) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """Per method: ``(sets (n, K) bool, classes (K,), top-1 labels (n,) or None)``."""
    X, y = train.X[tr], train.y.astype(str)[tr]
    Xt = test.X[te]
    model = fit_like_train(preset["params"], train, tr)
    classes = np.asarray(model.classes_).astype(str)
    out = {
        f"rbf {preset['name']}": (
            model.predict_set(Xt),
            classes,
            np.asarray(model.predict(Xt)).astype(str),
        )
    }
    target = preset["params"].get("coverage") or 0.95
    for name, (point, proba) in make_baselines().items():
        label = {"knn": "k-NN", "svm": "SVM"}[name]
        fitted = point.fit(X, y)
        predicted = np.asarray(fitted.predict(Xt)).astype(str)
        cls = np.asarray(fitted.classes_).astype(str)
        out[f"{label} top-1"] = (predicted[:, None] == cls[None, :], cls, predicted)
        cp = FoldConformalClassifier(proba, alpha=1.0 - target).fit(X, y, folds)
        out[f"{label} conformal {target:.2f}"] = (
            cp.predict_set(Xt),
            np.asarray(cp.classes_).astype(str),
            None,
        )
    nn = log_shape_1nn().fit(X, y)
    predicted = np.asarray(nn.predict(Xt)).astype(str)
    cls = np.asarray(nn.classes_).astype(str)
    out["1-NN log top-1"] = (predicted[:, None] == cls[None, :], cls, predicted)
    return out


# ------------------------------------------------------------------------------- figures


def score(
    sets: np.ndarray,
    classes: np.ndarray,
    top1: np.ndarray | None,
    y: np.ndarray,
    background: np.ndarray,
    missed: Counter[str],
) -> dict[str, Any]:
    """Object figures (missed objects count as errors) and background-region figures."""
    known = np.isin(y, classes) & ~background
    column = {c: k for k, c in enumerate(classes)}
    size = sets.sum(axis=1)
    hit = np.zeros(len(y), dtype=bool)
    hit[known] = sets[np.flatnonzero(known), [column[c] for c in y[known]]]
    right = np.zeros(len(y), dtype=bool) if top1 is None else (top1 == y) & known

    def block(mask: np.ndarray, n_missed: int) -> dict[str, Any]:
        n = int(mask.sum()) + n_missed
        if n == 0:
            return {"n": 0}
        found = mask.sum()
        return {
            "n": n,
            "found": int(found),
            "missed": n_missed,
            "coverage": float(hit[mask].sum() / n),
            "singleton_correct": float((hit & (size == 1))[mask].sum() / n),
            "top1": None if top1 is None else float(right[mask].sum() / n),
            "mean_labels": float(size[mask].mean()) if found else None,
            "empty": float((size[mask] == 0).mean()) if found else None,
        }

    per_class = {
        c: block(known & (y == c), missed.get(c, 0))
        for c in classes
        if (known & (y == c)).any() or missed.get(c, 0)
    }
    mosd = known & np.isin(y, MOSD_CLASSES)
    out = block(known, sum(missed.get(c, 0) for c in classes))
    out["mosd"] = block(mosd, sum(missed.get(c, 0) for c in MOSD_CLASSES if c in column))
    out["per_class"] = per_class
    worst = min(per_class.items(), key=lambda kv: kv[1]["coverage"])
    out["worst_class"] = [worst[0], worst[1]["coverage"]]
    n_bg = int(background.sum())
    out["background"] = {
        "n": n_bg,
        "rejected": float((size[background] == 0).mean()) if n_bg else None,
        "accepted": float((size[background] > 0).mean()) if n_bg else None,
    }
    return out


def rotation_figures(
    name: str,
    train: FeatureTable,
    train_rot: Rotation,
    test: FeatureTable,
    test_rot: Rotation,
    missed: list[ManifestRow],
    preset: dict[str, Any],
) -> dict[str, Any]:
    """Every method of one condition on one rotation."""
    part = test_part(test_rot)
    te = test_rot.test
    y = test.y.astype(str)[te]
    views = test.views.astype(str)[te]
    background = (y == BACKGROUND_LABEL) & np.char.startswith(views, part)
    keep = (y != BACKGROUND_LABEL) | background  # background of the other part: not tested
    te, y, background = te[keep], y[keep], background[keep]
    sets = method_sets(train, train_rot.train, relative_folds(train_rot), test, te, preset)
    lost = missed_on(missed, part)
    return {
        "n_train": len(train_rot.train),
        "n_test_rows": len(te),
        "methods": {m: score(s, c, t, y, background, lost) for m, (s, c, t) in sets.items()},
    }


def summary(per_rotation: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """Per method: mean over rotations, worst rotation (coverage), worst class."""
    methods = next(iter(per_rotation.values()))["methods"]
    out = {}
    for m in methods:
        rows = {r: v["methods"][m] for r, v in per_rotation.items()}
        worst_rot = min(rows, key=lambda r: rows[r]["coverage"])
        classes = [
            (c, r, f["coverage"]) for r, row in rows.items() for c, f in row["per_class"].items()
        ]

        def mean(key: str, part: str | None = None, rows: dict = rows) -> float | None:
            values = [(row[part] if part else row).get(key) for row in rows.values()]
            values = [v for v in values if v is not None]
            return float(np.mean(values)) if values else None

        out[m] = {
            "coverage": mean("coverage"),
            "mean_labels": mean("mean_labels"),
            "singleton_correct": mean("singleton_correct"),
            "top1": mean("top1"),
            "mosd_coverage": mean("coverage", "mosd"),
            "mosd_top1": mean("top1", "mosd"),
            "missed": int(sum(row["mosd"].get("missed", 0) for row in rows.values())),
            "background_n": int(sum(row["background"]["n"] for row in rows.values())),
            "background_rejected": mean("rejected", "background"),
            "worst_rotation": [worst_rot, rows[worst_rot]["coverage"]],
            "worst_class": list(min(classes, key=lambda t: t[2])),
        }
    return out


# ------------------------------------------------------------------------ other captures


def other_tables(data: Path, tmp: Path) -> tuple[dict[str, FeatureTable], dict[str, int]]:
    """Stacked-box and occluded learn scenes, ground-truth masks and segmented regions.

    Returns the two tables and the ground-truth boxes of the stacked scenes that no region
    matches (``{"box": n}``).
    """
    gt_rows: list[ManifestRow] = []
    seg_rows: list[ManifestRow] = []
    missed: Counter[str] = Counter()
    for index in range(17, 33):
        path = data / MOSD / "learn" / f"learn{index}.pcd"
        label = "box" if index < 25 else "occluded"
        gt_rows += [
            ManifestRow(path, label, object=f"{path.name}#{k}", view=path.stem,
                        region=f"{10 * k}-{10 * k + 9}")
            for k in match_frame(path).objects  # the ground-truth objects (label // 10 >= 2)
        ]  # fmt: skip
        seg_rows += segmented_frame_rows(path, label, "")
        if label == "box":
            missed["box"] += len(match_frame(path).missed)
    out = {}
    for name, rows in (("ground-truth", gt_rows), ("segmented", seg_rows)):
        manifest = tmp / f"other-{name}.csv"
        write_manifest(rows, manifest)
        out[name] = compute_features(load_manifest(manifest), progress=False)
    return out, dict(missed)


def other_figures(model: Any, table: FeatureTable, missed: dict[str, int]) -> dict[str, Any]:
    """A rotation's preset model on the stacked and occluded scenes."""
    y = table.y.astype(str)
    sets = model.predict_set(table.X)
    classes = np.asarray(model.classes_).astype(str)
    size = sets.sum(axis=1)
    box = y == "box"
    covered = int(sets[box, list(classes).index("box")].sum())
    n_box = int(box.sum()) + missed.get("box", 0)
    background = y == BACKGROUND_LABEL
    occluded = y == "occluded"
    return {
        "stacked boxes": {
            "n": n_box,
            "found": int(box.sum()),
            "coverage": covered / n_box,
            "mean_labels": float(size[box].mean()),
        },
        "occluded objects (no class)": {
            "n": int(occluded.sum()),
            "empty": float((size[occluded] == 0).mean()),
        },
        "background regions": {
            "n": int(background.sum()),
            "rejected": float((size[background] == 0).mean()) if background.any() else None,
        },
    }


# ---------------------------------------------------------------------------- segmentation


def segmentation_counts(data: Path) -> dict[str, dict[str, Any]]:
    """Per category and side: objects, matched, missed, background regions, mean IoU."""
    import csv

    rows = {}
    for index in sorted((data / MOSD).glob("frames_index*.csv")):
        with index.open() as handle:
            rows.update({row["file"]: row for row in csv.DictReader(handle)})
    out: dict[str, dict[str, Any]] = {}
    for file, row in sorted(rows.items()):
        match: RegionMatch = match_frame(data / MOSD / file)
        c = out.setdefault(
            f"{row['osd_category']} ({row['split']})",
            {"frames": 0, "objects": 0, "matched": 0, "missed": 0, "background": 0, "_ious": []},
        )
        c["frames"] += 1
        c["objects"] += int(match.objects.size)
        c["missed"] += int(match.missed.size)
        c["matched"] += int(np.sum(match.matched > 0))
        c["background"] += match.n_background
        c["_ious"].extend(match.iou[match.matched > 0].tolist())
    for c in out.values():
        ious = c.pop("_ious")
        c["mean_match_iou"] = float(np.mean(ious)) if ious else None
    return out


# ------------------------------------------------------------------------------------ main


def run(args: argparse.Namespace, log) -> dict[str, Any]:
    start = time.perf_counter()
    from rgbd_rbf.classify import RBFSetClassifier

    preset = {"name": args.preset, "params": RBFSetClassifier.from_preset(args.preset).get_params()}
    with tempfile.TemporaryDirectory() as tmp:
        log("signatures (ground-truth and segmented tables)")
        table = tables(args.data, Path(tmp))
        others, other_missed = other_tables(args.data, Path(tmp))
    missed = missed_objects(args.data)
    rotations = {k: {r.name: r for r in shift_rotations(t)} for k, t in table.items()}
    names = list(rotations["ground-truth"])
    if names != list(rotations["segmented"]):
        sys.exit("the two tables give different rotations; cannot compare")
    result: dict[str, Any] = {
        "preset": args.preset,
        "commit": _commit(),
        "segmentation_commit": _commit("src/rgbd_rbf/segmentation", *SEGMENTATION_CODE),
        "command": " ".join(["benchmarks/shift_protocol_segmented.py", *sys.argv[1:]]),
        "segmentation": segmentation_counts(args.data),
        "missed_objects": [r.object for r in missed],
        "conditions": {},
        "other_captures": {},
    }
    plan = {
        "ground-truth": ("ground-truth", "ground-truth", []),
        "segmented": ("segmented", "segmented", missed),
        "gt-train, seg-test": ("ground-truth", "segmented", missed),
    }
    for condition, (train_key, test_key, lost) in plan.items():
        per_rotation = {}
        for name in names:
            log(f"{condition}: {name}")
            per_rotation[name] = rotation_figures(
                name,
                table[train_key],
                rotations[train_key][name],
                table[test_key],
                rotations[test_key][name],
                lost,
                preset,
            )
        result["conditions"][condition] = {
            "rotations": per_rotation,
            "summary": summary(per_rotation),
        }
    for key in ("ground-truth", "segmented"):
        per = {}
        for name in names:
            model = fit_like_train(preset["params"], table[key], rotations[key][name].train)
            per[name] = other_figures(
                model, others[key], other_missed if key == "segmented" else {}
            )
        result["other_captures"][key] = per
    result["seconds"] = time.perf_counter() - start
    return result


def _commit(*paths: str) -> str:
    """The checkout's commit, or (``paths``) the last commit that changed them."""
    command = ["git", "log", "-1", "--format=%h", *(["--", *paths] if paths else [])]
    try:
        return subprocess.run(command, capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--preset", default="robust")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/shift_protocol_segmented"))
    args = parser.parse_args()
    result = run(args, lambda text: print(text, file=sys.stderr, flush=True))
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1) + "\n")
    Path(f"{args.out}.md").write_text(segmented_markdown(result))
    print(f"wrote {args.out}.md, {args.out}.json")


if __name__ == "__main__":
    main()
