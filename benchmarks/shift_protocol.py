"""The evaluation protocol: every rotation of the honest split, every baseline, in one command.

Run from the repository root (real captures in ../shared/data; signatures cached)::

    nice .venv/bin/python benchmarks/shift_protocol.py [--data ../shared/data]
        [--preset robust] [--out benchmarks/shift_protocol]

writes ``<out>.json`` (every figure), ``<out>.md`` (its tables, by
:func:`rgbd_rbf.evaluation.protocol_markdown`) and ``<out>_rejection.png``.

Nothing is chosen here: the preset comes from ``PRESETS[--preset]`` (the robust one chosen
by ``benchmarks/select_robust.py``, then re-chosen by ``benchmarks/select_robust2.py``, its
novelty bound by ``benchmarks/select_robust3.py``, its group weights by
``benchmarks/select_robust7.py``, its form cues by ``benchmarks/select_robust12.py``, on the
training sides' inner folds), the baselines' transforms from the latest selection's JSON
(``--selection``, stage D: since the preset appends its form cues,
``benchmarks/select_baselines2.py``, whose candidates include the preset's own columns;
before, ``benchmarks/select_baselines.py`` and ``benchmarks/select_robust2.py``). The test
sides are looked at once per preset, to report
(earlier runs of this protocol, of earlier presets, saw them too; no choice reads them).

Protocol
--------
Data: every labelled object of the ``all`` layout (mOSD boxes/cylinders, UW turntable apple,
ball, bowl, banana, UW cap_1 clouds, UW desk_1 mug/can/cap, the one cereal_box view), the
default signatures (``compute_features``). Rotations: :func:`rgbd_rbf.datasets.shift_rotations`
— UW leave-one-elevation-out (test video 1, 2, 4 in turn) x mOSD learn→test and
test→learn = 6 rotations, the banana and desk_1 frame blocks rotated with the elevations.

Per rotation, on the test objects of known classes:

* ``rbf <preset>`` — :func:`rgbd_rbf.evaluation.fit_like_train` of the preset (as ``rgbd-rbf
  train``); ``rbf paper`` — ``RBFSetClassifier()`` (Table III) on the same signatures;
* ``1-NN`` / ``k-NN`` / ``SVM top-1`` — :func:`rgbd_rbf.evaluation.transformed_baseline` on
  the transform the selection chose for each (stage D), as singleton sets;
* ``SVM conformal 0.95`` — split-conformal SVM (Platt probabilities) calibrated on the
  rotation's inner folds at 95 %; ``SVM conformal @ equal labels`` — the same SVM's sets at
  the threshold whose mean label count on this test side is the largest not above the
  preset's (the comparison "coverage at equal labels": read off the test side, a frontier,
  not a default).

Figures (:func:`rgbd_rbf.evaluation.set_figures`): coverage, mean labels, singleton-correct,
empty, top-1 (``predict``; the cascade when the preset has it), per class; and the three
errors apart: ``known_emptied`` (known objects given the empty set), ``known_wrong`` (given a
non-empty set without their label), ``unknown_accepted`` (below). Summary per method: mean
over rotations, the worst rotation (lowest coverage), the worst class.

The cascade (the preset's ``predict`` when ``cascade=True``): per rotation the top-1 of the
cascade and of the exact stage alone (the nearest exemplar over every class), per class,
and the time of each on the test side (same run, same process).

Leave-one-class-out: each trained class hidden from the fit in turn; its test rows are the
unknown objects. Per rotation pooled over the hidden classes, at the preset's own
threshold: unknown objects given the empty set, known coverage, known wrong; the rejection
curve (max of ``decision_function``) and its AUROC; the same for ``rbf paper``, for the
split-conformal SVM at 95 % (its max probability; calibrated on the inner folds of the
rotation without the hidden class) and the 1-NN's nearest-sample distance, both on their
chosen transforms, and for the class-free nearest-training-sample distance on the
standardised columns. Then the same curves with the known side cut to the test side's mOSD
objects (other physical boxes and cylinders than the training scenes'): can a score tell a
class never trained from a known class seen on a new physical object? Per method the AUROC,
its default point, and the most hidden-class objects rejected while ``NEW_INSTANCE_FLOOR``
of those known objects keep their label, and while as many keep it as the preset's sets
keep (read off the test side: a frontier, not a default).

Leave-one-instance-out: the caps (UW cap_1 turntable clouds, desk_1 cap_4), each hidden from
training in turn (:func:`rgbd_rbf.datasets.leave_one_instance_out`); and the mOSD boxes and
cylinders of each test side, other physical objects than the training scenes' (the
rotation's own model). Per object group: coverage, wrong singletons (a single label that is
not the object's), empty, mean labels; for the preset and for 1-NN on its transform (fitted
on the same rows: the method that shows where a frontier is).

Objects from other captures (each rotation's preset model): mOSD stacked boxes (learn
17–24, class box), mOSD occluded scenes (learn 25–32, no class: set sizes), and objects of
categories no model knows (the cereal_box view, PCL's milk carton): empty rate.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.classify import PRESETS, RBFSetClassifier
from rgbd_rbf.datasets import (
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
    fit_like_train,
    model_figures,
    nearest_sample_distance,
    protocol_markdown,
    relative_folds,
    set_figures,
    singleton_sets,
    summarize_rotations,
    thin_curve,
    transformed_baseline,
)
from rgbd_rbf.plots import plot_rejection_curves

BASELINES = {"1-NN": "1-nn", "k-NN": "k-nn", "SVM": "svm"}
# The coverage floor of the known objects seen anew (the targets' "every class >= 0.90")
NEW_INSTANCE_FLOOR = 0.9

# ------------------------------------------------------------------------------------ data


def load_table(data: Path, tmp: Path) -> FeatureTable:
    """The benchmark's feature table (every labelled object, default signatures)."""
    manifest = tmp / "bench.csv"
    write_manifest_for_layout(data, "all", manifest)
    return compute_features(manifest, progress=False)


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


# --------------------------------------------------------------------------------- methods


def baseline_methods(
    table: FeatureTable, rotation: Rotation, transforms: dict[str, str]
) -> dict[str, dict[str, Any]]:
    """The point baselines on their chosen transforms, as singleton sets."""
    tr, te = rotation.train, rotation.test
    y = table.labels.astype(str)
    out = {}
    for label, kind in BASELINES.items():
        model = transformed_baseline(kind, transforms[label]).fit(table.X[tr], y[tr])
        predicted = np.asarray(model.predict(table.X[te])).astype(str)
        classes = np.asarray(model.classes_).astype(str)
        name = f"{label} top-1 ({transforms[label]})"
        out[name] = set_figures(singleton_sets(predicted, classes), classes, y[te], predicted)
    return out


def conformal_methods(
    table: FeatureTable, rotation: Rotation, transform: str, labels: float
) -> dict[str, dict[str, Any]]:
    """Split-conformal SVM at 95 % and at the preset's mean label count (``labels``)."""
    tr, te = rotation.train, rotation.test
    y = table.labels.astype(str)
    cp = FoldConformalClassifier(transformed_baseline("svm-proba", transform), alpha=0.05)
    cp.fit(table.X[tr], y[tr], relative_folds(rotation))
    classes = np.asarray(cp.classes_).astype(str)
    out = {"SVM conformal 0.95": set_figures(cp.predict_set(table.X[te]), classes, y[te])}
    known = np.isin(y[te], classes)
    scores = 1.0 - np.asarray(cp.estimator_.predict_proba(table.X[te]))
    best = None
    for t in np.unique(scores):  # ascending: mean labels grow with the threshold
        if (scores[known] <= t).sum(axis=1).mean() > labels:
            break
        best = t
    sets = scores <= (best if best is not None else -np.inf)
    out["SVM conformal @ equal labels"] = set_figures(sets, classes, y[te])
    return out


def cascade_figures(model: Any, X: np.ndarray, y: np.ndarray) -> dict[str, Any] | None:
    """Top-1 and time of the cascade and of the exact stage alone (nearest exemplar)."""
    if not model.get_params()["cascade"]:
        return None
    classes = np.asarray(model.classes_).astype(str)
    known = np.isin(y, classes)
    start = time.perf_counter()
    cascade = np.asarray(model.predict(X)).astype(str)
    t_cascade = time.perf_counter() - start
    start = time.perf_counter()
    state = model.state_
    exact = classes[np.argmin(state.exemplar_distances(state.model_space(X)), axis=1)]
    t_exact = time.perf_counter() - start
    start = time.perf_counter()
    model.predict_set(X)
    t_sets = time.perf_counter() - start

    def per_class(answer: np.ndarray) -> dict[str, float]:
        return {c: float(np.mean(answer[y == c] == c)) for c in classes if (y == c).any()}

    return {
        "n": int(known.sum()),
        "cascade_top1": float(np.mean(cascade[known] == y[known])),
        "exact_top1": float(np.mean(exact[known] == y[known])),
        "cascade_per_class": per_class(cascade),
        "exact_per_class": per_class(exact),
        "seconds": {"sets": t_sets, "cascade": t_cascade, "exact_stage": t_exact},
    }


def evaluate_rotation(
    rotation: Rotation,
    table: FeatureTable,
    params: dict[str, Any],
    preset: str,
    transforms: dict[str, str],
) -> tuple[dict[str, Any], Any]:
    """Every method on one rotation; returns the figures and the fitted preset model."""
    tr, te = rotation.train, rotation.test
    X, y = table.X, table.labels.astype(str)
    model = fit_like_train(params, table, tr)
    ours = model_figures(model, X[te], y[te])
    out = {f"rbf {preset}": ours}
    out["rbf paper"] = model_figures(RBFSetClassifier().fit(X[tr], y[tr]), X[te], y[te])
    out.update(baseline_methods(table, rotation, transforms))
    out.update(conformal_methods(table, rotation, transforms["SVM"], ours["mean_labels"]))
    return out, model


# ------------------------------------------------------------------------------- rejection


def loco_rotation(
    rotation: Rotation,
    table: FeatureTable,
    params: dict[str, Any],
    preset: str,
    transforms: dict[str, str],
) -> dict[str, Any]:
    """Leave-one-class-out on one rotation: the sets as they are, curves, AUROC.

    Beside the preset and the paper's classifier: the split-conformal SVM's sets at 95 %
    (calibrated on the derived rotation's inner folds, its max probability the curve's
    score) and the 1-NN's nearest-sample distance, both on their chosen transforms; and the
    class-free nearest-sample distance on the standardised columns.
    """
    y = table.labels.astype(str)
    known_labels = set(y[rotation.train])
    conformal = f"SVM conformal 0.95 ({transforms['SVM']})"
    nn_distance = f"1-NN distance ({transforms['1-NN']})"
    names = [f"rbf {preset}", "rbf paper", "nearest-sample distance", conformal, nn_distance]
    pooled = {name: PooledRejection() for name in names}
    # the same curves with the known side cut to the test side's mOSD objects: other
    # physical boxes and cylinders than the training scenes' ("known, seen anew")
    pooled_new = {name: PooledRejection() for name in names}
    at_threshold: dict[str, list[np.ndarray]] = {"unknown_empty": [], "hit": [], "wrong": []}
    per_class: dict[str, dict[str, float]] = {}
    for derived in leave_one_class_out(table, rotation):
        hidden = derived.unknown_labels[0]
        te = derived.test[np.isin(y[derived.test], list(known_labels))]  # no probe rows
        unknown = y[te] == hidden
        mosd = np.array([str(v).startswith(("learn", "test")) for v in table.views[te]])
        keep = unknown | mosd

        def add(name: str, *arrays: np.ndarray, keep: np.ndarray = keep) -> None:
            pooled[name].add(*arrays)
            pooled_new[name].add(*(a[keep] for a in arrays))

        models = {
            names[0]: fit_like_train(params, table, derived.train),
            names[1]: RBFSetClassifier().fit(table.X[derived.train], y[derived.train]),
        }
        per_class[hidden] = {}
        for name, model in models.items():
            sets = np.asarray(model.predict_set(table.X[te]))
            classes = np.asarray(model.classes_).astype(str)
            hit = ~unknown & (sets & (classes[None, :] == y[te][:, None])).any(axis=1)
            empty = ~sets.any(axis=1)
            score = np.asarray(model.decision_function(table.X[te])).max(axis=1)
            add(name, score, unknown, hit, empty)
            per_class[hidden][name] = float(empty[unknown].mean())
            if name == names[0]:
                at_threshold["unknown_empty"].append(empty[unknown])
                at_threshold["hit"].append(hit[~unknown])
                at_threshold["wrong"].append(~empty[~unknown] & ~hit[~unknown])
        distance = nearest_sample_distance(table.X[derived.train], table.X[te])
        add(names[2], -distance, unknown, ~unknown, np.zeros(len(te), bool))
        add(conformal, *conformal_rejection(table, derived, te, unknown, transforms["SVM"]))
        nn = transformed_baseline("1-nn", transforms["1-NN"]).fit(
            table.X[derived.train], y[derived.train]
        )
        nn_distance_te = nn[-1].kneighbors(nn[:-1].transform(table.X[te]))[0][:, 0]
        nn_hit = ~unknown & (np.asarray(nn.predict(table.X[te])).astype(str) == y[te])
        add(nn_distance, -nn_distance_te, unknown, nn_hit, np.zeros(len(te), bool))
    out: dict[str, Any] = {"per_class_unknown_empty": per_class}
    out["default_threshold"] = {k: float(np.concatenate(v).mean()) for k, v in at_threshold.items()}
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
    curves = {name: p.curve() for name, p in pooled_new.items()}
    ours = float(curves[names[0]].known_coverage[0])  # the preset's, as its sets are
    out["new_instances"] = {"preset_coverage": ours}
    for name, c in curves.items():
        out["new_instances"][name] = {
            "n_known": int(sum(int((~u).sum()) for u in pooled_new[name].unknown)),
            "unknown_empty": float(c.unknown_rejected[0]),
            "known_coverage": float(c.known_coverage[0]),
            "auroc": c.auroc,
            f"best_at_known_{NEW_INSTANCE_FLOOR}": c.best_rejection(NEW_INSTANCE_FLOOR),
            "best_at_preset_coverage": c.best_rejection(ours),
        }
    return out


def conformal_rejection(
    table: FeatureTable, derived: Rotation, te: np.ndarray, unknown: np.ndarray, transform: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The conformal SVM's rejection arrays on one hidden class: score, unknown, hit, empty."""
    y = table.labels.astype(str)
    cp = FoldConformalClassifier(transformed_baseline("svm-proba", transform), alpha=0.05)
    cp.fit(table.X[derived.train], y[derived.train], relative_folds(derived))
    classes = np.asarray(cp.classes_).astype(str)
    sets = np.asarray(cp.predict_set(table.X[te]))
    hit = ~unknown & (sets & (classes[None, :] == y[te][:, None])).any(axis=1)
    score = np.asarray(cp.estimator_.predict_proba(table.X[te])).max(axis=1)
    return score, unknown, hit, ~sets.any(axis=1)


def instance_figures(sets: np.ndarray, classes: np.ndarray, label: str) -> dict[str, Any]:
    """Coverage, wrong singletons, empty and mean labels of one object group's sets."""
    size = sets.sum(axis=1)
    own = sets[:, int(np.searchsorted(classes, label))] if label in classes else np.zeros(
        len(sets), bool)  # fmt: skip
    return {
        "n": len(sets),
        "coverage": float(own.mean()),
        "wrong_singletons": float(((size == 1) & ~own).mean()),
        "empty": float((size == 0).mean()),
        "mean_labels": float(size.mean()),
    }


def loio_rotation(
    rotation: Rotation,
    table: FeatureTable,
    params: dict[str, Any],
    model: Any,
    transform: str,
) -> list[dict[str, Any]]:
    """The caps hidden in turn (refitted), and the test side's mOSD objects (same model).

    Each group's figures for the preset and for 1-NN on its chosen ``transform`` (a top-1
    answer is a singleton set), fitted on the same rows.
    """
    y = table.labels.astype(str)
    out = []

    def both(fit_rows: np.ndarray, rows: np.ndarray, preset: Any, name: str) -> None:
        label = str(y[rows][0])
        classes = np.asarray(preset.classes_).astype(str)
        sets = np.asarray(preset.predict_set(table.X[rows]))
        out.append({"object": name, "label": label, "method": "rbf",
                    **instance_figures(sets, classes, label)})  # fmt: skip
        nn = transformed_baseline("1-nn", transform).fit(table.X[fit_rows], y[fit_rows])
        nn_classes = np.asarray(nn.classes_).astype(str)
        nn_sets = singleton_sets(np.asarray(nn.predict(table.X[rows])).astype(str), nn_classes)
        out.append({"object": name, "label": label, "method": f"1-NN ({transform})",
                    **instance_figures(nn_sets, nn_classes, label)})  # fmt: skip

    for derived in leave_one_instance_out(table, rotation):
        obj = derived.new_objects[0]
        rows = np.flatnonzero(table.objects == obj)
        both(derived.train, rows, fit_like_train(params, table, derived.train), obj)
    mosd = np.array([str(v).startswith(("learn", "test")) for v in table.views[rotation.test]])
    for label, name in (("box", "mOSD boxes of the test scenes"),
                        ("cylinder", "mOSD cylinders of the test scenes")):  # fmt: skip
        rows = rotation.test[mosd & (y[rotation.test] == label)]
        if len(rows):
            both(rotation.train, rows, model, name)
    return out


def other_rotation(
    model: Any, other: FeatureTable, table: FeatureTable, rotation: Rotation
) -> dict[str, Any]:
    """The rotation's preset model on objects from other captures."""
    y = other.labels.astype(str)
    sets = np.asarray(model.predict_set(other.X))
    sizes = sets.sum(axis=1)
    classes = np.asarray(model.classes_).astype(str)
    out: dict[str, Any] = {}
    stacked = y == "box"
    out["stacked boxes (box)"] = set_figures(sets[stacked], classes, y[stacked])
    occluded = y == "occluded"
    out["occluded (no class given)"] = {
        "n": int(occluded.sum()),
        "empty": float((sizes[occluded] == 0).mean()),
        "mean_labels": float(sizes[occluded].mean()),
    }
    probes = rotation.test[~np.isin(table.labels[rotation.test], classes)]
    strange = ~np.isin(y, [*classes, "occluded"])
    unknown_sets = np.r_[sets[strange], np.asarray(model.predict_set(table.X[probes]))]
    names = [*y[strange], *table.labels[probes].astype(str)]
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
    transforms = {label: "log" for label in BASELINES}
    if args.selection.exists():
        chosen = json.loads(args.selection.read_text())["stage_D"]
        transforms = {label: chosen[label]["transform"] for label in BASELINES}
    with tempfile.TemporaryDirectory() as tmp:
        table = load_table(args.data, Path(tmp))
        other = other_captures(args.data, Path(tmp))
    rotations = shift_rotations(table)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip()  # fmt: skip
    result: dict[str, Any] = {
        "preset": args.preset,
        "params": dict(PRESETS[args.preset]),
        "baseline_transforms": transforms,
        "command": " ".join(["benchmarks/shift_protocol.py", *sys.argv[1:]]),
        "commit": commit,
        "rotations": {},
    }
    for rotation in rotations:
        log(f"{rotation.name}: methods")
        methods, model = evaluate_rotation(rotation, table, params, args.preset, transforms)
        te = rotation.test
        entry = {
            "n_train": len(rotation.train),
            "n_test": len(te),
            "methods": methods,
            "cascade": cascade_figures(model, table.X[te], table.labels.astype(str)[te]),
        }
        log(f"{rotation.name}: leave-one-class-out")
        entry["loco"] = loco_rotation(rotation, table, params, args.preset, transforms)
        entry["loio"] = loio_rotation(rotation, table, params, model, transforms["1-NN"])
        entry["other"] = other_rotation(model, other, table, rotation)
        result["rotations"][rotation.name] = entry
    result["summary"] = summarize_rotations(
        {n: r["methods"] for n, r in result["rotations"].items()}
    )
    result["seconds"] = time.perf_counter() - start
    return result


def _json(value: Any) -> Any:
    """JSON form of numpy scalars."""
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return str(value)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--preset", default="robust", help="the preset evaluated (default robust)")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/shift_protocol"),
                        help="writes OUT.md, OUT.json, OUT_rejection.png")  # fmt: skip
    parser.add_argument(
        "--selection",
        type=Path,
        default=Path("benchmarks/select_baselines2.json"),
        help="the selection whose stage D names the baselines' transforms",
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
