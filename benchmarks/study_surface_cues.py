"""Surface cues of the region's points, weighed as a further feature group: a committed rule.

Written and committed **before** it was run: the commit that adds this file precedes every
figure it produces. The choice reads only the inner folds of each rotation's training side;
the test sides are read after it, to report.

Run (from the repository root; signatures cached, the cues computed here, about a minute)::

    nice .venv/bin/python benchmarks/study_surface_cues.py [--data ../shared/data]
        [--out benchmarks/study_surface_cues.json]

Why
---
The preset's worst classes are the box and the cylinder, and their misses are other physical
objects than the training scenes' (the mOSD test scenes' boxes and cylinders against the
learn scenes'). The signature describes *this* object (its sides, its colour); the form cues
(``form_cues``) are ratios of those same numbers. `rgbd_rbf.features.surface_cues` measures
what the camera sees of the surface instead, from the region's points: how its normals gather
into faces or spread along an arc or a dome. Its constants were set by hand before any figure
(module docstring). **With the test side in view**: before this rule was written, the five
cues were computed on every object and looked at on the protocol's test sides, with 1-NN and
with the preset at the weights below (at weight 1 the preset's worst-rotation coverage went
from 96.7 % to 97.3 % there, the box from 75 % to 78–83 % on the learn>test rotations). The
candidates and the rule are the ones any weighing of a new group here has used
(``select_robust12.py``); this rule reads the inner folds only.

Data, folds, fixed part
-----------------------
Every labelled object of ``../shared/data`` (the ``all`` layout, default signatures), its
surface cues from the same points the signature is computed on (`rgbd_rbf.datasets.
load_samples`, cleaned), the 6 rotations of `rgbd_rbf.datasets.shift_rotations` with 2 inner
folds each. ``PRESETS["robust"]`` as it is.

Candidates (4, in this order)
-----------------------------
Today's preset (12 columns), then the preset on the 12 columns and the five cues as a sixth
group ``"surface"`` (columns 12–16, not logged, standardised as every column) at the group
weight 0.5, 1 and 2 (``group_scale["surface"]``).

The rule
--------
``select_robust12.py``'s (:func:`rgbd_rbf.evaluation.score_candidate` with the baseline term
of :func:`rgbd_rbf.evaluation.with_baseline_term`): per rotation ``loss_C(r) = loss_B(r) +
max(0, top1(r) - 0.01 - coverage(r))``, score = the largest over the 6 rotations, the smallest
wins, a candidate within 0.005 of it listed earlier wins the tie. ``top1(r)``: the largest
pooled inner-fold top-1 of 1-NN, k-NN and SVM on ``log-var-weighted`` **and**, new here, of
1-NN on ``log-var-weighted`` with the five cues appended (standardised on the fit rows, weight
1): a baseline is given the cues too.

What follows from the choice
----------------------------
The preset is **not** changed by this run: the recognizer and the feature table do not compute
the cues yet (on a frame they would cost a neighbour search per classified region). If a
surface candidate wins, the next step is to compute the cues in the pipeline (features,
the model file's settings, the recognizer) within the speed budget, and only then to make the
winner the preset, with the protocol rerun.

Report (after the choice, test sides looked at once for each candidate)
-----------------------------------------------------------------------
Per rotation and candidate: coverage, labels per object, known emptied, known wrong, the box's
and the cylinder's coverage, the worst class; 1-NN top-1 on ``log-var-weighted`` without and
with the cues.

ADDED AFTER THE FIRST RUN (report only; no choice reads it, and a second run must repeat every
figure above)
------------------------------------------------------------------------------------------
- ``cue_medians``: each cue's median per UW turntable class and camera elevation (video 1, 2,
  4: about 30, 45 and 60 degrees), every row of the table: how far the cues move between the
  elevations an inner fold trains and validates on.

ADDED AFTER THE SECOND RUN (report only, as above)
--------------------------------------------------
- ``instances``: leave-one-instance-out on the test sides' terms (the protocol's
  `rgbd_rbf.datasets.leave_one_instance_out`: each cap object hidden from training in turn,
  every row of it queried): per rotation, hidden object and candidate, coverage, wrong
  singletons and empty sets; the same for 1-NN without and with the cues (singleton sets).

ADDED AFTER THE THIRD RUN (report only, as above)
-------------------------------------------------
- ``desk_block_medians``: each cue's median per desk_1 class (mug, can, cap) and frame block
  of the sweep (the block each position's rotations hold out: how far the cues move between
  the blocks an inner fold trains and validates on), with the block's frame numbers.

SECOND RULE (written and committed before its run; the first rule's text, records and choice
are kept, and its choice is still computed and written as ``chosen``)
-----------------------------------------------------------------------------------------
- Why: the first rule scored with the twelfth rule's loss. The rules since the fourteenth
  (``select_robust14.py``) add a term for physical objects never trained: pseudo-instances of
  the mOSD classes (k-means on the log of the box sides) hidden from each training side in
  turn, the shift the cues are meant for. (The nineteenth and twentieth rules add a scene
  term on held-out desk blocks; it needs the recognizer to compute the cues on frames, which
  it does not, so it is left out here.) **With the test side in view**: the first rule's
  inner-fold and test-side figures below were seen before this rule was written.
- Candidates: the same four, in the same order.
- Loss per rotation: ``loss_D(r) = loss_C(r) + max(0, top1_i(r) − 0.01 − coverage_i(r)) +
  max(0, wrong_singletons_i(r) − 0.10)`` (`rgbd_rbf.evaluation.with_instance_term`), with
  ``loss_C`` the first rule's (its baseline term included) and the ``_i`` figures pooled over
  the rotation's hidden pseudo-instances (`rgbd_rbf.evaluation.instance_holdout_figures`):
  the candidate's coverage and wrong singletons, and ``top1_i`` the larger of the best
  baseline's top-1 (1-NN, k-NN, SVM on ``log-var-weighted``, fitted on the same rows) on the
  twelve columns and on the seventeen with the cues. Score = the largest ``loss_D`` over the 6
  rotations; the smallest wins, a candidate within 0.005 of it listed earlier wins the tie.
  Written as ``chosen_second``, with every candidate's ``instance_term``, ``loss_D`` and
  ``score_D`` and the hidden-instance figures.
- What follows: as for the first rule, the preset is not changed by this run.

First run (2026-12-21, 88 s, load about 1.6 on two cores): the preset kept (worst-rotation
loss 0.266, against 0.368, 0.416 and 0.513 at the weights 0.5, 1 and 2). The second and
third runs (87 s; 137 s beside a soak of ``watch``) repeated every earlier figure exactly.
The hidden caps: no candidate and neither 1-NN covers one on any rotation. The fourth run
(185 s, beside the soak) repeated every earlier figure and added the desk blocks' medians.
The second rule's run (192 s, beside the soak; every earlier figure repeated) chose the cues
at half weight: worst-rotation ``loss_D`` 0.740 against 0.755 for the preset (0.801 and 0.877
at the weights 1 and 2); on the hidden pseudo-instances its wrong singletons fall on four of
the six rotations. The preset is unchanged (above).
THIRD RULE (written and committed before its run, after the second rule's figures were seen;
the first two rules' text, records and choices are kept and still computed)
------------------------------------------------------------------------------------------
- Why: the second rule left out the nineteenth rule's scene term because the recognizer
  could not compute the cues. It now can (``FeatureSettings(surface=True)``, the
  ``robust-surface`` preset): the desk's regions of no labelled object are where a new
  group could name more of what the model does not know.
- Candidates: the same four, in the same order.
- Loss: ``score_E = score_D + the largest scene term`` (`rgbd_rbf.evaluation.with_scene_term`)
  over the desk validation pairs of `rgbd_rbf.evaluation.scene_holdout_figures` with
  ``surface=True``: inside the training side of each of ``bench_scenes``'s desk rotations,
  each other desk block held out in turn, every candidate fitted on the rest as ``rgbd-rbf
  train`` does and asked about the same regions (the preset reads their 12 columns, the
  surface candidates all 17), the hand-set background tests marking. The smallest
  ``score_E`` wins; a candidate within 0.005 of it listed earlier wins the tie. Written as
  ``chosen_third``.
- Cost (measured in the same run, not a term of the loss): every desk frame recognized with
  the defaults by a model of today's preset and by one of ``robust-surface``, alternating,
  three times each; per model the median of the frames' median CPU seconds
  (``time.process_time``), and their ratio.
- What follows, decided now: if the preset wins, the default is unchanged and
  ``robust-surface`` stays an option with the second rule's weight. If a surface candidate
  wins, ``robust-surface`` takes its weight; it also becomes ``rgbd-rbf train``'s default
  (the ``robust`` preset) only if the cues cost at most 10 % more CPU per desk frame than the
  preset (the cost above), since the default frame is already above the speed target; then
  the protocol and the scene benchmark are rerun and their test sides looked at once, to
  report.

The third rule's run (2026-12-21, beside test runs; every earlier figure repeated)
chose the cues at half weight: ``score_E`` 1.3436 against 1.3584 for the preset (1.4044 and
1.4805 at the weights 1 and 2); on the held-out desk blocks the most false label sets per
frame fell from 0.56 to 0.12. The cost, with the cues in numpy: 57.5 ms against 31.8 ms of CPU
per desk frame, a ratio of 1.807, above the bound; ``robust-surface`` keeps its half weight
and the default is unchanged by this run.

Run again (2026-12-22, 263 s) once a point's neighbours break ties by the sample's place in
the region instead of ``cKDTree``'s tree order (``surface.nearest_samples``) and the cues come
from the compiled kernel: every rule's worst-rotation score and choice repeated; 67 of the
record's 1,598 figures moved (the cues' medians, one rotation's figures of some candidates).
The cost with the kernel: 46.9 ms against 39.3 ms of CPU per desk frame, a ratio of 1.192,
still above the bound: the default is unchanged.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from sklearn.neighbors import KNeighborsClassifier

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import (
    leave_one_instance_out,
    load_manifest,
    load_samples,
    shift_rotations,
    write_manifest_for_layout,
)
from rgbd_rbf.evaluation import (
    baseline_top1,
    benchmark_table,
    earliest_best,
    fit_like_train,
    instance_holdout_figures,
    scene_holdout_figures,
    score_candidate,
    set_figures,
    transformed_baseline,
    with_baseline_term,
    with_instance_term,
    with_scene_term,
)
from rgbd_rbf.features import SURFACE_CUE_NAMES, surface_cues

WEIGHTS: tuple[float | None, ...] = (None, 0.5, 1.0, 2.0)  # None: today's preset
BASELINE_TRANSFORM = "log-var-weighted"
BASELINE_KINDS = ("1-nn", "k-nn", "svm")
DESK = ("coffee_mug", "soda_can", "cap")  # the desk_1 sweep's classes
TURNTABLE = ("apple", "ball", "bowl", "cap")  # the UW classes seen from three elevations
SURFACE = list(range(12, 12 + len(SURFACE_CUE_NAMES)))
SIGNATURE = {"size": [0, 1, 2], "mass": [3, 4, 5], "colour_mean": [6, 7, 8],
             "colour_var": [9, 10, 11]}  # fmt: skip


def candidate(weight: float | None) -> tuple[str, dict[str, Any]]:
    """Today's preset, or the preset with the surface group at ``weight``."""
    params = dict(PRESETS["robust"])
    if weight is None:
        return "preset (no surface cues)", params
    scale = {**params["group_scale"], "surface": weight}
    groups = {**SIGNATURE, "surface": SURFACE}
    return f"surface cues x{weight}", {**params, "groups": groups, "group_scale": scale}


def with_cues(data: Path, folder: Path) -> tuple[Any, Any]:
    """The benchmark table and the same rows with the five cues appended (17 columns)."""
    table = benchmark_table(data, folder)
    manifest = load_manifest(folder / "bench.csv")
    objects, _ = load_samples(manifest)
    cues = {o.line: surface_cues(o.points) for o in objects}
    missing = [line for line in table.lines if line not in cues]
    if missing:
        raise SystemExit(f"study_surface_cues: no points for manifest lines {missing[:5]}")
    X = np.hstack([table.X, np.array([cues[line] for line in table.lines])])
    wide = SimpleNamespace(X=X, labels=table.labels, objects=table.objects,
                           views=table.views, splits=table.splits)  # fmt: skip
    return table, wide


def nn_with_cues(wide: Any, fit: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """1-NN on ``log-var-weighted`` with the cues appended: its answers on ``rows``."""
    y = np.asarray(wide.labels).astype(str)
    front = transformed_baseline("1-nn", BASELINE_TRANSFORM)[:-1].fit(wide.X[fit, :12], y[fit])
    cues = wide.X[:, 12:]
    mean, std = cues[fit].mean(axis=0), cues[fit].std(axis=0)
    std[std == 0] = 1.0

    def space(idx: np.ndarray) -> np.ndarray:
        return np.hstack([front.transform(wide.X[idx, :12]), (cues[idx] - mean) / std])

    model = KNeighborsClassifier(n_neighbors=1).fit(space(fit), y[fit])
    return np.asarray(model.predict(space(rows))).astype(str)


def nn_cues_top1(wide: Any, rotation: Any) -> float:
    """Pooled inner-fold top-1 of :func:`nn_with_cues` (known classes only)."""
    y = np.asarray(wide.labels).astype(str)
    hits = []
    for fold in rotation.inner:
        val = fold.validation[np.isin(y[fold.validation], np.unique(y[fold.fit]))]
        hits.append(nn_with_cues(wide, fold.fit, val) == y[val])
    return float(np.concatenate(hits).mean())


def figures_on_test_side(params: dict[str, Any], table: Any, rotation: Any) -> dict[str, Any]:
    """One candidate on one rotation's test side (known classes): the reported figures."""
    model = fit_like_train(params, table, rotation.train)
    y = np.asarray(table.labels).astype(str)
    rows = rotation.test[np.isin(y[rotation.test], model.classes_)]
    f = set_figures(np.asarray(model.predict_set(table.X[rows])), model.classes_, y[rows])
    per_class = f["per_class"]
    return {"objects": f["n"], "coverage": f["coverage"], "labels": f["mean_labels"],
            "known_emptied": f["known_emptied"], "known_wrong": f["known_wrong"],
            "box": per_class["box"]["coverage"] if "box" in per_class else None,
            "cylinder": per_class["cylinder"]["coverage"] if "cylinder" in per_class else None,
            "worst_class": f["worst_class"]}  # fmt: skip


def _instance_figures(own: np.ndarray, size: np.ndarray) -> dict[str, float]:
    """Coverage, wrong singletons and empty sets of one hidden object's rows."""
    return {"coverage": float(own.mean()),
            "wrong_singletons": float(((size == 1) & ~own).mean()),
            "empty": float((size == 0).mean())}  # fmt: skip


def instance_report(table: Any, wide: Any, rotation: Any) -> dict[str, Any]:
    """Each cap object hidden in turn: every candidate and 1-NN without and with the cues."""
    y = np.asarray(table.labels).astype(str)
    out: dict[str, Any] = {}
    for derived in leave_one_instance_out(table, rotation):
        obj = str(derived.new_objects[0])
        rows = np.flatnonzero(table.objects == obj)
        label = y[rows[0]]
        figures: dict[str, Any] = {"n": len(rows)}
        for weight in WEIGHTS:
            name, params = candidate(weight)
            data = table if weight is None else wide
            model = fit_like_train(params, data, derived.train)
            sets = np.asarray(model.predict_set(data.X[rows]))
            own = sets[:, list(model.classes_).index(label)]
            figures[name] = _instance_figures(own, sets.sum(axis=1))
        plain = transformed_baseline("1-nn", BASELINE_TRANSFORM).fit(
            table.X[derived.train], y[derived.train]
        )
        for name, answers in (
            ("1-NN", np.asarray(plain.predict(table.X[rows])).astype(str)),
            ("1-NN with the cues", nn_with_cues(wide, derived.train, rows)),
        ):
            figures[name] = _instance_figures(answers == label, np.ones(len(rows), int))
        out[obj] = figures
    return out


def desk_blocks(table: Any, wide: Any, rotations: Any) -> dict[str, Any]:
    """Cue medians per desk_1 class and sweep block (the test block of each position)."""
    y = np.asarray(table.labels).astype(str)
    desk = np.array([str(v).startswith("desk_1_") for v in table.views])
    out: dict[str, Any] = {}
    for rotation in rotations:
        position = rotation.name.split(":")[0]
        if position in out:
            continue  # both directions of a position hold out the same desk block
        rows = rotation.test[desk[rotation.test]]
        frames = sorted({int(str(table.views[i]).rsplit("_", 1)[1]) for i in rows})
        block: dict[str, Any] = {"frames": [frames[0], frames[-1]] if frames else []}
        for label in DESK:
            mine = rows[y[rows] == label]
            if len(mine):
                block[label] = {n: float(np.median(wide.X[mine, 12 + i]))
                                for i, n in enumerate(SURFACE_CUE_NAMES)}  # fmt: skip
        out[position] = block
    return out


def second_rule(rows: list[dict[str, Any]], table: Any, wide: Any, rotations: Any) -> dict:
    """The second rule: each first-rule row with the new-instance term, and its choice."""
    params = [row["params"] for row in rows]
    per_rotation = []
    for rotation in rotations:
        plain = instance_holdout_figures(params[:1], table, rotation,
                                         transform=BASELINE_TRANSFORM)  # fmt: skip
        cues = instance_holdout_figures(params[1:], wide, rotation, transform=BASELINE_TRANSFORM)
        tops = [t for t in (plain["baseline_top1"], cues["baseline_top1"]) if t is not None]
        per_rotation.append({
            "n": plain["n"], "holdouts": plain["holdouts"],
            "baselines_plain": plain.get("baselines"), "baselines_cues": cues.get("baselines"),
            "baseline_top1": max(tops) if tops else None,
            "candidates": [*plain["candidates"], *cues["candidates"]],
        })  # fmt: skip
        print(f"{rotation.name}: {plain['n']} hidden views", file=sys.stderr, flush=True)
    scored = []
    for i, row in enumerate(rows):
        figures = [{**f["candidates"][i], "baseline_top1": f["baseline_top1"]}
                   for f in per_rotation]  # fmt: skip
        out = with_instance_term(row, figures)
        scored.append({"name": row["name"], "instance": figures,
                       "instance_term": out["instance_term"], "loss_D": out["loss_D"],
                       "score_D": out["score_D"]})  # fmt: skip
    chosen = scored[earliest_best([r["score_D"] for r in scored])]["name"]
    names = [r.name for r in rotations]
    return {"candidates": scored, "chosen": chosen,
            "instance_figures": dict(zip(names, per_rotation, strict=True))}  # fmt: skip


def third_rule(second: dict[str, Any], data: Path) -> dict[str, Any]:
    """The third rule: each candidate's ``score_D`` with the desk's scene term, its choice."""
    params = [candidate(weight)[1] for weight in WEIGHTS]
    scenes = scene_holdout_figures(params, data, lambda text: print(text, file=sys.stderr),
                                   surface=True)  # fmt: skip
    rows = [with_scene_term(row, figures) for row, figures in
            zip(second["candidates"], scenes["candidates"], strict=True)]  # fmt: skip
    chosen = rows[earliest_best([row["score_E"] for row in rows])]["name"]
    return {"pairs": scenes["pairs"], "chosen": chosen,
            "candidates": [{"name": r["name"], "scene": r["scene"], "scene_term": r["scene_term"],
                            "score_E": r["score_E"]} for r in rows]}  # fmt: skip


def frame_cost(data: Path) -> dict[str, Any]:
    """Median CPU seconds per desk frame: today's preset against ``robust-surface``."""
    from rgbd_rbf import train
    from rgbd_rbf.evaluation.scenes import desk_frames
    from rgbd_rbf.evaluation.scenes._frames import load_frame
    from rgbd_rbf.recognition.pipeline import FrameRecognizer

    with tempfile.TemporaryDirectory() as folder:
        manifest = Path(folder) / "all.csv"
        write_manifest_for_layout(data, "all", manifest)
        models = {name: train(manifest, preset=name, progress=False)
                  for name in ("robust", "robust-surface")}  # fmt: skip
    frames = [load_frame(f) for f in desk_frames(data)]
    runs = {name: FrameRecognizer(model) for name, model in models.items()}
    seconds: dict[str, list[list[float]]] = {name: [[] for _ in frames] for name in runs}
    for _ in range(3):
        for i, frame in enumerate(frames):
            for name, run in runs.items():
                start = time.process_time()
                run(frame)
                seconds[name][i].append(time.process_time() - start)
    medians = {name: float(np.median([np.median(f) for f in per])) for name, per in seconds.items()}
    return {"frames": len(frames), "median_cpu_ms": {k: 1e3 * v for k, v in medians.items()},
            "ratio": medians["robust-surface"] / medians["robust"]}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/study_surface_cues.json"))
    args = parser.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        table, wide = with_cues(args.data, Path(folder))
    rotations = shift_rotations(table)
    top1_plain = [max(baseline_top1(table, r, k, BASELINE_TRANSFORM) for k in BASELINE_KINDS)
                  for r in rotations]  # fmt: skip
    top1_cues = [nn_cues_top1(wide, r) for r in rotations]
    top1 = [max(a, b) for a, b in zip(top1_plain, top1_cues, strict=True)]
    rows = []
    for weight in WEIGHTS:
        name, params = candidate(weight)
        data = table if weight is None else wide
        rows.append(with_baseline_term(score_candidate(name, params, data, rotations), top1))
        print(f"{name}: {rows[-1]['score_C']:.4f}", file=sys.stderr, flush=True)
    chosen = rows[earliest_best([r["score_C"] for r in rows])]
    second = second_rule(rows, table, wide, rotations)
    third = third_rule(second, args.data)
    cost = frame_cost(args.data)
    report = {}
    for weight, row in zip(WEIGHTS, rows, strict=True):
        data = table if weight is None else wide
        report[row["name"]] = {
            r.name: figures_on_test_side(row["params"], data, r) for r in rotations
        }
    y = np.asarray(table.labels).astype(str)
    nn_test = {}
    for r in rotations:
        plain = transformed_baseline("1-nn", BASELINE_TRANSFORM).fit(table.X[r.train], y[r.train])
        known = r.test[np.isin(y[r.test], np.unique(y[r.train]))]
        nn_test[r.name] = {
            "plain": float((np.asarray(plain.predict(table.X[known])).astype(str)
                            == y[known]).mean()),
            "with_cues": float((nn_with_cues(wide, r.train, known) == y[known]).mean()),
        }  # fmt: skip
    names = [r.name for r in rotations]
    medians: dict[str, dict[str, dict[str, float]]] = {}
    videos = np.array([view.split("_")[0] for view in table.views])
    for label in TURNTABLE:
        for video in ("1", "2", "4"):
            rows_lv = (y == label) & (videos == video)
            if rows_lv.any():
                medians.setdefault(label, {})[f"video{video}"] = {
                    n: float(np.median(wide.X[rows_lv, 12 + i]))
                    for i, n in enumerate(SURFACE_CUE_NAMES)
                }
    record = {
        "benchmark": "study_surface_cues",
        "command": " ".join(["benchmarks/study_surface_cues.py", *sys.argv[1:]]),
        "cues": list(SURFACE_CUE_NAMES),
        "weights": list(WEIGHTS),
        "baseline_top1": {"plain": dict(zip(names, top1_plain, strict=True)),
                          "nn_with_cues": dict(zip(names, top1_cues, strict=True))},
        "candidates": [{k: v for k, v in row.items() if k != "params"} for row in rows],
        "chosen": chosen["name"],
        "second_rule": second,
        "chosen_second": second["chosen"],
        "third_rule": third,
        "chosen_third": third["chosen"],
        "frame_cost": cost,
        "test_sides": report,
        "nn_test_top1": nn_test,
        "cue_medians": medians,
        "instances": {r.name: instance_report(table, wide, r) for r in rotations},
        "desk_block_medians": desk_blocks(table, wide, rotations),
        "seconds": round(time.perf_counter() - start, 1),
    }  # fmt: skip
    args.out.write_text(json.dumps(record, indent=1) + "\n")
    print(
        f"chosen: {chosen['name']}; second rule: {second['chosen']}; third rule: "
        f"{third['chosen']}; cost ratio {cost['ratio']:.3f}; written {args.out}"
    )


if __name__ == "__main__":
    main()
