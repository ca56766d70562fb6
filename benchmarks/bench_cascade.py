"""What the paper's cascade costs: label sets first, then the exact stage among their labels.

The paper's Conclusion proposes the RBF label set as a pre-classifier for a more exact
stage. Here the exact stage is the nearest exemplar (a kept training sample); three ways
to answer one label per object, on every rotation of
:func:`rgbd_rbf.datasets.shift_rotations` (test sides, the robust preset fitted on the
training side as ``rgbd-rbf train`` does; nothing is chosen here):

* ``sets``: ``predict_set`` alone (the pre-classifier);
* ``cascade``: ``predict`` with ``cascade=True`` — the sets, then the nearest exemplar
  among each set's labels (any class for an empty set);
* ``exact stage``: the nearest exemplar over every class, without the sets.

Per rotation: top-1 of the cascade and of the exact stage, overall and per class (the
worst class), and the time per object of each, measured in the same process one after the
other (ratios are the figures; the machine is shared: its load is recorded).

Run::

    nice .venv/bin/python benchmarks/bench_cascade.py [--data ../shared/data]
        [--out benchmarks/bench_cascade.json]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.classify import PRESETS, RBFSetClassifier
from rgbd_rbf.datasets import compute_features, shift_rotations, write_manifest_for_layout
from rgbd_rbf.evaluation import fit_like_train

REPEATS = 5  # the test side predicted this many times per timing (a few ms otherwise)


def _timed(fn: Any) -> tuple[float, Any]:
    start = time.perf_counter()
    for _ in range(REPEATS - 1):
        fn()
    out = fn()
    return (time.perf_counter() - start) / REPEATS, out


def rotation_figures(model: Any, X: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Top-1 and time per object of the sets, the cascade and the exact stage alone."""
    cascade = RBFSetClassifier.from_state(model.state_, **{**model.get_params(), "cascade": True})
    classes = np.asarray(model.classes_).astype(str)
    known = np.isin(y, classes)
    X, y = X[known], y[known]
    state = model.state_
    t_sets, _ = _timed(lambda: model.predict_set(X))
    t_cascade, answer = _timed(lambda: cascade.predict(X))
    t_exact, near = _timed(lambda: state.exemplar_distances(state.model_space(X)))
    exact = classes[np.argmin(near, axis=1)]
    answer = np.asarray(answer).astype(str)

    def per_class(a: np.ndarray) -> dict[str, float]:
        return {c: float(np.mean(a[y == c] == c)) for c in classes if (y == c).any()}

    n = max(len(y), 1)
    return {
        "n": len(y),
        "cascade_top1": float(np.mean(answer == y)),
        "exact_top1": float(np.mean(exact == y)),
        "cascade_per_class": per_class(answer),
        "exact_per_class": per_class(exact),
        "us_per_object": {
            "sets": 1e6 * t_sets / n,
            "cascade": 1e6 * t_cascade / n,
            "exact_stage": 1e6 * t_exact / n,
        },
        "load_average": list(os.getloadavg()),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/bench_cascade.json"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        manifest = Path(tmp) / "bench.csv"
        write_manifest_for_layout(args.data, "all", manifest)
        table = compute_features(manifest, progress=False)
    y = table.labels.astype(str)
    result: dict[str, Any] = {"preset": PRESETS["robust"], "rotations": {}}
    for rotation in shift_rotations(table):
        model = fit_like_train(PRESETS["robust"], table, rotation.train)
        te = rotation.test
        result["rotations"][rotation.name] = rotation_figures(model, table.X[te], y[te])
        r = result["rotations"][rotation.name]
        print(f"{rotation.name}: cascade {r['cascade_top1']:.3f}, exact {r['exact_top1']:.3f}, "
              f"µs/object {r['us_per_object']}", flush=True)  # fmt: skip
    args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
