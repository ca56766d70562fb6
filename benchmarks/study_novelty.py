"""How well candidate novelty scores separate a hidden class from known objects (inner folds only).

A study, not a selection: it chooses nothing. It reads only the inner folds of each
rotation's training side (`rgbd_rbf.datasets.shift_rotations`), never a test side. Per
rotation, per inner fold, each class of the fold's fit rows is left out in turn: the robust
preset is fitted on the other classes' fit rows (as ``rgbd-rbf train`` does), the fold's
validation rows of the hidden class are the *unknown* objects and its validation rows of the
other classes the *known* ones. Every candidate score is computed from that one fit (its
model space and exemplars), so the scores differ only in how they read the same model.

Figures per rotation (the folds and hidden classes pooled, each hidden class weighing the
same): ``rejected@0.95`` = share of the unknown objects above the threshold that keeps 95 %
of the known objects (the best threshold, the novelty test alone), and ``auroc`` (unknown
against known). Read-outs of the best threshold, not a deployable rule.

Candidates
----------
``nearest-exemplar``
    today's novelty: grouped distance to the nearest exemplar of any class;
``class-normalised``
    ``min_k d_k(x) / s_k``, ``s_k`` the median distance from each of class ``k``'s
    exemplars to its nearest other exemplar (a class's own spread);
``class-q90``
    the same with ``s_k`` the 90 % quantile of class ``k``'s fit rows' distance to the
    nearest exemplar other than themselves;
``kth-exemplar-<j>``
    ``min_k`` of the distance to class ``k``'s ``j``-th nearest exemplar;
``group-max``
    ``max_g`` over feature groups of the group distance to the nearest exemplar (of any
    class) in that group, divided by that group's median exemplar-to-exemplar distance;
``nearest-sample``
    distance to the nearest fit row of any class (every sample kept);
``lof``
    scikit-learn ``LocalOutlierFactor(novelty=True)`` per class on the model-space columns,
    the smallest outlier factor over the classes (an outside method);
``iforest``
    scikit-learn ``IsolationForest`` per class, the smallest anomaly score over the classes;
``kth-sample-2``
    ``min_k`` of the distance to class ``k``'s second nearest fit row (every sample kept);
``lof-pooled``, ``iforest-pooled``, ``ocsvm-pooled``
    scikit-learn's ``LocalOutlierFactor(novelty=True)``, ``IsolationForest`` and
    ``OneClassSVM(nu=0.05)`` fitted on every known class's fit rows together (model space).

Run::

    nice .venv/bin/python benchmarks/study_novelty.py [--data ../shared/data]

writes ``benchmarks/study_novelty.json`` and ``.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.distance import cdist
from sklearn.ensemble import IsolationForest
from sklearn.metrics import roc_auc_score
from sklearn.neighbors import LocalOutlierFactor
from sklearn.svm import OneClassSVM

from rgbd_rbf.classify import PRESETS
from rgbd_rbf.datasets import shift_rotations
from rgbd_rbf.evaluation import benchmark_table, fit_like_train
from rgbd_rbf.rbf.exemplars import nearest_exemplar_distances

KEEP = 0.95


def _grouped_cdist(X: np.ndarray, E: np.ndarray, group: np.ndarray) -> np.ndarray:
    """``(n, m)`` grouped distances ``sum_g ||X_g - E_g||`` between every pair of rows."""
    return np.asarray(sum(cdist(X[:, group == g], E[:, group == g]) for g in np.unique(group)))


def _self_excluded(points: np.ndarray, group: np.ndarray) -> np.ndarray:
    """Distance ``(n,)`` of each row to the nearest OTHER row (grouped distance)."""
    d = _grouped_cdist(points, points, group)
    d[d == 0.0] = np.inf  # the row itself, and its duplicates
    return np.asarray(d.min(axis=1))


def _kth(X: np.ndarray, E: np.ndarray, group: np.ndarray, j: int) -> np.ndarray:
    """Distance ``(n,)`` to the ``j``-th nearest row of ``E``."""
    d = _grouped_cdist(X, E, group)
    jj = min(j, len(E)) - 1
    return np.asarray(np.partition(d, jj, axis=1)[:, jj])


def scores(model: Any, X_fit: np.ndarray, y_fit: np.ndarray, X: np.ndarray) -> dict[str, Any]:
    """Every candidate's novelty of rows ``X`` (raw), larger = more novel."""
    state = model.state_
    group = state.column_groups
    Xm, Fm = state.model_space(X), state.model_space(X_fit)
    E = [m.exemplars for m in state.models]
    D = nearest_exemplar_distances(Xm, E, group)
    out: dict[str, Any] = {"nearest-exemplar": D.min(axis=1)}
    spread = np.array([np.median(_self_excluded(e, group)) for e in E])
    out["class-normalised"] = (D / spread).min(axis=1)
    q90 = []
    for k, c in enumerate(state.classes):
        rows = Fm[y_fit == c]
        d = nearest_exemplar_distances(rows, [E[k]], group)[:, 0]
        d = np.where(d == 0.0, np.nan, d)  # an exemplar itself: its nearest other exemplar
        q90.append(np.nanquantile(d, 0.9) if np.isfinite(d).any() else spread[k])
    out["class-q90"] = (D / np.array(q90)).min(axis=1)
    for j in (2, 3, 5):
        out[f"kth-exemplar-{j}"] = np.min([_kth(Xm, e, group, j) for e in E], axis=0)
    n_groups = int(group.max()) + 1
    per_group = []
    for g in range(n_groups):
        cols = group == g
        sub = np.zeros(int(cols.sum()), np.int64)
        pool = np.concatenate(E)[:, cols]
        dg = nearest_exemplar_distances(Xm[:, cols], [pool], sub)[:, 0]
        sg = np.median(np.concatenate([_self_excluded(e[:, cols], sub) for e in E]))
        per_group.append(dg / sg)
    out["group-max"] = np.max(per_group, axis=0)
    out["nearest-sample"] = nearest_exemplar_distances(Xm, [Fm], group)[:, 0]
    lof, forest = [], []
    for c in state.classes:
        rows = Fm[y_fit == c]
        nn = max(1, min(20, len(rows) - 1))
        lof.append(-LocalOutlierFactor(n_neighbors=nn, novelty=True).fit(rows).score_samples(Xm))
        iso = IsolationForest(n_estimators=100, random_state=0).fit(rows)
        forest.append(-iso.score_samples(Xm))
    out["lof"] = np.min(lof, axis=0)
    out["iforest"] = np.min(forest, axis=0)
    out["kth-sample-2"] = np.min([_kth(Xm, Fm[y_fit == c], group, 2) for c in state.classes],
                                 axis=0)  # fmt: skip
    out["lof-pooled"] = -LocalOutlierFactor(n_neighbors=20, novelty=True).fit(Fm).score_samples(Xm)
    out["iforest-pooled"] = -IsolationForest(random_state=0).fit(Fm).score_samples(Xm)
    out["ocsvm-pooled"] = -OneClassSVM(nu=0.05, gamma="scale").fit(Fm).score_samples(Xm)
    return out


def rotation_figures(table: Any, rotation: Any, params: dict[str, Any]) -> dict[str, Any]:
    """Per candidate: mean over hidden classes of rejected@0.95 and AUROC, this rotation."""
    y = table.labels.astype(str)
    found: dict[str, dict[str, list[float]]] = {}
    for fold in rotation.inner:
        for label in np.unique(y[fold.fit]):
            rest = fold.fit[y[fold.fit] != label]
            unknown = fold.validation[y[fold.validation] == label]
            known = fold.validation[y[fold.validation] != label]
            known = known[np.isin(y[known], np.unique(y[rest]))]
            if not len(unknown) or not len(known):
                continue
            model = fit_like_train(params, table, rest)
            rows = np.concatenate([known, unknown])
            s = scores(model, table.X[rest], y[rest], table.X[rows])
            is_unknown = np.r_[np.zeros(len(known), bool), np.ones(len(unknown), bool)]
            for name, v in s.items():
                thr = np.quantile(v[~is_unknown], KEEP, method="higher")
                f = found.setdefault(name, {"rejected": [], "auroc": [], "hidden": []})
                f["rejected"].append(float((v[is_unknown] > thr).mean()))
                f["auroc"].append(float(roc_auc_score(is_unknown, v)))
                f["hidden"].append(f"{fold.name}/{label}")
    return {name: {"rejected@0.95": float(np.mean(f["rejected"])),
                   "auroc": float(np.mean(f["auroc"])),
                   "worst_hidden": [f["hidden"][int(np.argmin(f["rejected"]))],
                                    float(np.min(f["rejected"]))]}
            for name, f in found.items()}  # fmt: skip


def markdown(result: dict[str, Any]) -> str:
    rots = result["rotations"]
    names = list(next(iter(rots.values())))
    lines = ["# Novelty scores on the inner folds (benchmarks/study_novelty.py)", "",
             "Leave-one-class-out inside the inner folds of each rotation's training side (no "
             "test side read). Per rotation: share of the hidden class rejected at the "
             "threshold keeping 95 % of the known objects (novelty test alone, best threshold) "
             "/ AUROC; mean over hidden classes.", "",
             "| score | " + " | ".join(rots) + " | worst | mean |",
             "|" + "---|" * (len(rots) + 3)]  # fmt: skip
    for n in names:
        rej = [rots[r][n]["rejected@0.95"] for r in rots]
        auc = [rots[r][n]["auroc"] for r in rots]
        cells = [f"{a:.3f} / {b:.3f}" for a, b in zip(rej, auc, strict=True)]
        lines.append(f"| {n} | " + " | ".join(cells) + f" | {min(rej):.3f} | {np.mean(rej):.3f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/study_novelty"))
    args = parser.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        table = benchmark_table(args.data, tmp)
    params = dict(PRESETS["robust"])
    result: dict[str, Any] = {"params": params, "keep": KEEP, "rotations": {}}
    for rotation in shift_rotations(table):
        result["rotations"][rotation.name] = rotation_figures(table, rotation, params)
        print(rotation.name, f"{time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    result["seconds"] = time.perf_counter() - start
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1) + "\n")
    Path(f"{args.out}.md").write_text(markdown(result))
    print(markdown(result))


if __name__ == "__main__":
    main()
