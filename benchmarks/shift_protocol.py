"""The evaluation protocol of issue 13: every rotation of the honest split, in one command.

Run from the repository root (real captures in ../shared/data; signatures cached)::

    nice .venv/bin/python benchmarks/shift_protocol.py [--data ../shared/data]
        [--preset robust] [--out benchmarks/shift_protocol]

writes ``<out>.md`` (tables), ``<out>.json`` (every figure) and ``<out>_rejection.png``
(leave-one-class-out trade-off curves).

This file was committed BEFORE it was first run on the real data (the commit order is the
evidence): the protocol and the selection rule below were fixed without any of its figures.

Protocol
--------
Data: every labelled object of the ``all`` layout (mOSD boxes/cylinders, UW turntable apple,
ball, bowl, banana, UW cap_1 clouds, UW desk_1 mug/can/cap, the one cereal_box view), with
the project's default signatures (``compute_features``) and, for the paper-faithful row,
``PAPER_SETTINGS``.

Rotations: :func:`rgbd_rbf.datasets.shift_rotations` — UW leave-one-elevation-out (test
video 1, 2, 4 in turn) × mOSD learn→test and test→learn = 6 rotations, the banana and desk_1
frame blocks rotated with the elevations (5 frame numbers left out beside a tested block).
Each rotation's training side has 2 inner folds (a training video held out, with a
training block of each sequence and a chunk of the training mOSD scenes).

For every rotation, on the test objects of known classes:

* ``rbf <preset>`` — ``RBFSetClassifier.from_preset(<preset>)`` fitted as ``rgbd-rbf
  train`` fits it (calibration groups of :func:`rgbd_rbf.datasets.calibration_groups`);
  ``--preset`` makes the same command evaluate another preset;
* ``rbf paper`` — ``RBFSetClassifier()`` (Table III) on the default signatures, and
  ``rbf paper, paper features`` on the paper's signatures;
* ``k-NN top-1`` / ``SVM top-1`` — :func:`rgbd_rbf.evaluation.make_baselines` (standardised
  signatures), as singleton sets;
* ``1-NN log top-1`` — :func:`rgbd_rbf.evaluation.log_shape_1nn`: one nearest neighbour on
  standardised signatures with log size and mass (the reference the issue quotes; added
  after the first run as one more baseline, it changes no selection);
* ``k-NN conformal`` / ``SVM conformal`` — :class:`FoldConformalClassifier` calibrated on
  the rotation's inner folds, at the preset's nominal coverage (0.95 when it has none).

Figures: coverage, mean labels, singleton-correct rate, empty rate, top-1 (``predict``), per
class and overall; for each method the mean over rotations, the **worst rotation** (lowest
coverage) and the **worst class** (lowest class coverage over every rotation).

Beside the test figures, the preset's *validation* figures: fitted on each inner fold's fit
rows, measured on its validation rows (known classes), pooled over the rotation's folds.

Rejection, leave-one-class-out (:func:`rgbd_rbf.datasets.leave_one_class_out`): on every
rotation, each trained class is hidden from training in turn; all its rows are unknown test
objects, the rotation's other test objects are the known ones. Per rotation (pooled over the
hidden classes): empty-set rate of the unknown, known coverage, the whole trade-off curve of
rejecting on the max analog score (:func:`rgbd_rbf.evaluation.rejection_curve`) and its
AUROC, for the preset and the paper's classifier; the class-free reference is the distance
to the nearest training sample (:func:`rgbd_rbf.evaluation.nearest_sample_distance`). The
"best rejection at known coverage ≥ 0.95" point is READ OFF THE TEST CURVE: it is a frontier
to report, not a threshold to ship.

Leave-one-instance-out (:func:`rgbd_rbf.datasets.leave_one_instance_out`): the cap is two
physical objects (UW cap_1 turntable clouds, desk_1 cap_4); each is hidden from training in
turn on every rotation, and its rows are tested (coverage of the class ``cap``).

Objects from other captures, scored by each rotation's preset model: mOSD stacked boxes
(learn 17–24, class box: coverage), mOSD occluded scenes (learn 25–32, no class given:
set sizes and empty rate only), objects of categories no model knows (the cereal_box view of
the table, PCL's milk carton cloud ``milk_color.pcd``: empty rate). Not used: the UW
depth-only extras (keyboard, mushroom): they have no colour image, and the signature needs
colour.

Selection rule (binding for every default chosen under this protocol)
---------------------------------------------------------------------
A candidate configuration is judged only on its validation figures (inner folds of each
rotation's training side, as above; never a test side). Per rotation its *shortfall* is
``max(0, 0.97 − coverage) + max(0, 0.85 − worst class coverage) + max(0, mean labels −
1.05)`` (the issue's targets), and the worst rotation decides: the candidate with the
smallest maximum shortfall over the rotations wins; candidates within 0.005 of it are
separated by the larger worst-rotation singleton-correct rate, then by the order given.
``--candidates FILE.json`` (a list of ``{"name": …, "params": {…}}``; params override the
preset) runs this rule and reports, per rotation, the candidate its own inner folds choose
and that candidate's test figures (the nested estimate), and the candidate chosen over all
rotations' inner folds (what a default would be).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.datasets import (
    PAPER_SETTINGS,
    FeatureTable,
    ManifestRow,
    Rotation,
    compute_features,
    leave_one_class_out,
    leave_one_instance_out,
    load_manifest,
    shift_rotations,
    write_manifest,
    write_manifest_for_layout,
)
from rgbd_rbf.evaluation import (
    KNOWN_FLOOR,
    FoldConformalClassifier,
    PooledRejection,
    choose_candidate,
    fit_like_train,
    log_shape_1nn,
    make_baselines,
    model_figures,
    nearest_sample_distance,
    protocol_markdown,
    relative_folds,
    set_figures,
    shortfall,
    singleton_sets,
    summarize_rotations,
    thin_curve,
    validation_figures,
)
from rgbd_rbf.plots import plot_rejection_curves

# ------------------------------------------------------------------------------------ data


def load_tables(data: Path, tmp: Path) -> tuple[FeatureTable, FeatureTable]:
    """The benchmark's feature table, default and paper signatures (same rows, same order)."""
    manifest = tmp / "bench.csv"
    write_manifest_for_layout(data, "all", manifest)
    table = compute_features(manifest, progress=False)
    paper = compute_features(manifest, settings=PAPER_SETTINGS, progress=False)
    if not np.array_equal(table.lines, paper.lines):
        sys.exit("the default and paper signatures kept different rows; cannot compare")
    return table, paper


def other_captures(data: Path, tmp: Path) -> FeatureTable:
    """Objects from other captures: mOSD stacked boxes and occluded scenes, the milk carton."""
    from rgbd_rbf.io import read_pcd

    rows = []
    for index, label in [
        *((i, "box") for i in range(17, 25)),
        *((i, "occluded") for i in range(25, 33)),
    ]:
        path = data / "osd-mosd-pcl" / "learn" / f"learn{index}.pcd"
        groups = np.unique(np.asarray(read_pcd(path).fields["label"]).astype(np.int64) // 10)
        rows += [
            ManifestRow(
                path,
                label,
                object=f"{path.name}#{k}",
                view=path.stem,
                region=f"{10 * k}-{10 * k + 9}",
            )
            for k in groups
            if k >= 2
        ]
    milk = data / "pcl-test-kinect" / "milk_color.pcd"
    rows.append(ManifestRow(milk, "milk_carton", object="milk", view="model"))
    manifest = tmp / "other.csv"
    write_manifest(rows, manifest)
    return compute_features(load_manifest(manifest), progress=False)


# --------------------------------------------------------------------------------- fitting


# --------------------------------------------------------------------------------- figures


def evaluate_rotation(
    rotation: Rotation,
    table: FeatureTable,
    paper: FeatureTable,
    params: dict[str, Any],
    preset: str,
) -> tuple[dict[str, Any], Any]:
    """Every method on one rotation; returns the figures and the fitted preset model."""
    tr, te = rotation.train, rotation.test
    X, y = table.X, table.y.astype(str)
    model = fit_like_train(params, table, tr)
    out = {f"rbf {preset}": model_figures(model, X[te], y[te])}
    out["rbf paper"] = model_figures(RBFSetClassifier().fit(X[tr], y[tr]), X[te], y[te])
    faithful = RBFSetClassifier().fit(paper.X[tr], y[tr])
    out["rbf paper, paper features"] = model_figures(faithful, paper.X[te], y[te])
    target = params.get("coverage") or 0.95
    folds = relative_folds(rotation)
    for name, (point, proba) in make_baselines().items():
        label = {"knn": "k-NN", "svm": "SVM"}[name]
        fitted = point.fit(X[tr], y[tr])
        predicted = np.asarray(fitted.predict(X[te])).astype(str)
        classes = np.asarray(fitted.classes_).astype(str)
        out[f"{label} top-1"] = set_figures(
            singleton_sets(predicted, classes), classes, y[te], predicted
        )
        cp = FoldConformalClassifier(proba, alpha=1.0 - target).fit(X[tr], y[tr], folds)
        cp_classes = np.asarray(cp.classes_).astype(str)
        out[f"{label} conformal {target:.2f}"] = set_figures(
            cp.predict_set(X[te]), cp_classes, y[te], None
        )
    # the reference: plain 1-NN on standardised signatures with log size and mass
    nn = log_shape_1nn().fit(X[tr], y[tr])
    predicted = np.asarray(nn.predict(X[te])).astype(str)
    classes = np.asarray(nn.classes_).astype(str)
    out["1-NN log top-1"] = set_figures(
        singleton_sets(predicted, classes), classes, y[te], predicted
    )
    return out, model


# ------------------------------------------------------------------------------- rejection


def loco_rotation(
    rotation: Rotation, table: FeatureTable, params: dict[str, Any], preset: str
) -> dict[str, Any]:
    """Leave-one-class-out on one rotation: per hidden class, pooled curves and AUROC."""
    y = table.y.astype(str)
    known_labels = set(y[rotation.train])
    pooled = {
        f"rbf {preset}": PooledRejection(),
        "rbf paper": PooledRejection(),
        "nearest-sample distance": PooledRejection(),
    }
    per_class: dict[str, dict[str, float]] = {}
    for derived in leave_one_class_out(table, rotation):
        hidden = derived.unknown_labels[0]
        te = derived.test[np.isin(y[derived.test], list(known_labels))]  # no probe rows
        unknown = y[te] == hidden
        models = {
            f"rbf {preset}": fit_like_train(params, table, derived.train),
            "rbf paper": RBFSetClassifier().fit(table.X[derived.train], y[derived.train]),
        }
        per_class[hidden] = {}
        for name, model in models.items():
            sets = model.predict_set(table.X[te])
            classes = np.asarray(model.classes_).astype(str)
            hit = ~unknown & (sets & (classes[None, :] == y[te][:, None])).any(axis=1)
            empty = ~sets.any(axis=1)
            pooled[name].add(
                np.asarray(model.decision_function(table.X[te])).max(axis=1), unknown, hit, empty
            )
            per_class[hidden][name] = float(empty[unknown].mean())
        distance = nearest_sample_distance(table.X[derived.train], table.X[te])
        pooled["nearest-sample distance"].add(-distance, unknown, ~unknown, np.zeros(len(te), bool))
    out: dict[str, Any] = {"per_class_unknown_empty": per_class}
    for name, p in pooled.items():
        c = p.curve()
        out[name] = {
            "unknown_empty": float(c.unknown_rejected[0]),
            "known_coverage": float(c.known_coverage[0]),
            "auroc": c.auroc,
            f"best_at_known_{KNOWN_FLOOR}": c.best_rejection(KNOWN_FLOOR),
            "curve": {
                "known_coverage": thin_curve(c.known_coverage),
                "unknown_rejected": thin_curve(c.unknown_rejected),
            },
        }
    return out


def loio_rotation(
    rotation: Rotation, table: FeatureTable, params: dict[str, Any]
) -> list[dict[str, Any]]:
    """Leave-one-instance-out on one rotation: the hidden object's coverage of its class."""
    out = []
    y = table.y.astype(str)
    for derived in leave_one_instance_out(table, rotation):
        obj = derived.new_objects[0]
        rows = np.flatnonzero(table.objects == obj)
        model = fit_like_train(params, table, derived.train)
        f = set_figures(
            model.predict_set(table.X[rows]), np.asarray(model.classes_).astype(str), y[rows], None
        )
        out.append(
            {
                "object": obj,
                "label": str(y[rows][0]),
                "n": f["n"],
                "coverage": f["coverage"],
                "mean_labels": f["mean_labels"],
                "empty": f["empty"],
                "singleton_correct": f["singleton_correct"],
            }
        )
    return out


def other_rotation(
    model: Any, other: FeatureTable, table: FeatureTable, rotation: Rotation
) -> dict[str, Any]:
    """The rotation's preset model on objects from other captures."""
    y = other.y.astype(str)
    sets = model.predict_set(other.X)
    sizes = sets.sum(axis=1)
    classes = np.asarray(model.classes_).astype(str)
    out: dict[str, Any] = {}
    stacked = y == "box"
    out["stacked boxes (box)"] = set_figures(sets[stacked], classes, y[stacked], None)
    occluded = y == "occluded"
    out["occluded (no class given)"] = {
        "n": int(occluded.sum()),
        "empty": float((sizes[occluded] == 0).mean()),
        "mean_labels": float(sizes[occluded].mean()),
    }
    probes = rotation.test[~np.isin(table.y[rotation.test], classes)]
    unknown_sets = np.r_[
        sets[~np.isin(y, [*classes, "occluded"])], model.predict_set(table.X[probes])
    ]
    names = [*y[~np.isin(y, [*classes, "occluded"])], *table.y[probes].astype(str)]
    out["unknown categories"] = {
        "n": len(names),
        "objects": names,
        "empty": float((unknown_sets.sum(axis=1) == 0).mean()) if names else None,
    }
    return out


# ------------------------------------------------------------------------------------ main


def run(args: argparse.Namespace, log: Callable[[str], None]) -> dict[str, Any]:
    """The whole protocol; returns the result (also the JSON written)."""
    start = time.perf_counter()
    params = RBFSetClassifier.from_preset(args.preset).get_params()
    with tempfile.TemporaryDirectory() as tmp:
        table, paper = load_tables(args.data, Path(tmp))
        other = other_captures(args.data, Path(tmp))
    rotations = shift_rotations(table)
    result: dict[str, Any] = {
        "preset": args.preset,
        "params": {k: v for k, v in params.items()},
        "command": " ".join(["benchmarks/shift_protocol.py", *sys.argv[1:]]),
        "rotations": {},
    }
    for rotation in rotations:
        log(f"{rotation.name}: methods")
        methods, model = evaluate_rotation(rotation, table, paper, params, args.preset)
        entry = {
            "n_train": len(rotation.train),
            "n_test": len(rotation.test),
            "methods": methods,
            "validation": validation_figures(params, table, rotation),
        }
        log(f"{rotation.name}: leave-one-class-out")
        entry["loco"] = loco_rotation(rotation, table, params, args.preset)
        entry["loio"] = loio_rotation(rotation, table, params)
        entry["other"] = other_rotation(model, other, table, rotation)
        result["rotations"][rotation.name] = entry
    result["summary"] = summarize_rotations(
        {n: r["methods"] for n, r in result["rotations"].items()}
    )
    if args.candidates:
        result["selection"] = select(
            json.loads(args.candidates.read_text()), params, table, rotations, log
        )
    result["seconds"] = time.perf_counter() - start
    return result


def select(
    candidates: list[dict[str, Any]],
    base: dict[str, Any],
    table: FeatureTable,
    rotations: list[Rotation],
    log: Callable[[str], None],
) -> dict[str, Any]:
    """Run the selection rule: the overall choice, and per rotation the nested choice + test."""
    vals = {}
    for c in candidates:
        log(f"candidate {c['name']}: validation")
        vals[c["name"]] = [validation_figures({**base, **c["params"]}, table, r) for r in rotations]
    out: dict[str, Any] = {
        "validation_shortfall": {n: [shortfall(v) for v in vs] for n, vs in vals.items()},
        "chosen_over_all_rotations": choose_candidate([c["name"] for c in candidates], vals),
        "nested": {},
    }
    by_name = {c["name"]: c for c in candidates}
    for k, r in enumerate(rotations):
        name = choose_candidate(
            [c["name"] for c in candidates], {n: [vs[k]] for n, vs in vals.items()}
        )
        model = fit_like_train({**base, **by_name[name]["params"]}, table, r.train)
        test = model_figures(model, table.X[r.test], table.y.astype(str)[r.test])
        out["nested"][r.name] = {
            "chosen": name,
            "test": {
                k2: test[k2]
                for k2 in (
                    "coverage",
                    "mean_labels",
                    "singleton_correct",
                    "empty",
                    "top1",
                    "worst_class",
                )
            },
        }
    return out


def _json(value: Any) -> Any:
    """JSON form of numpy scalars (and, for parameters, anything else as text)."""
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument(
        "--preset",
        default="robust",
        help="the preset evaluated as rbf <preset> (default robust, the train default)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("benchmarks/shift_protocol"),
        help="writes OUT.md, OUT.json, OUT_rejection.png",
    )
    parser.add_argument(
        "--candidates", type=Path, help="JSON list of {name, params}: run the selection rule"
    )
    args = parser.parse_args()
    result = run(args, lambda text: print(text, file=sys.stderr, flush=True))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1, default=_json) + "\n")
    Path(f"{args.out}.md").write_text(protocol_markdown(result))
    methods = [f"rbf {args.preset}", "rbf paper", "nearest-sample distance"]
    plot_rejection_curves(result, methods).savefig(f"{args.out}_rejection.png", dpi=110)
    print(f"wrote {args.out}.md, {args.out}.json, {args.out}_rejection.png")


if __name__ == "__main__":
    main()
