"""Speed of RBFSetClassifier against scikit-learn's k-NN and SVC, on the same data, same run.

Two problems, both *synthetic* Gaussian clusters (one per class, 12 features in the four
3-column signature groups, scales like the paper's Table II: sizes in mm, colours in degrees
and [0, 1]) — fine for timing, says nothing about accuracy on real captures:

* paper-sized: 10 classes with the paper's Table I training counts (561 samples);
* large: 100,000 training samples (10 classes × 10,000).

Prediction throughput is measured on 100,000 objects drawn from the same clusters. SVC's
training is quadratic or worse in the samples, so on the large problem it is trained on a
10,000-sample subsample and predicts 10,000 objects (said in the table).

Run: ``python benchmarks/bench_classifier.py [--threads 1] [--quick] [--data ../shared/data]``.

With ``--data``, also the real benchmark (every labelled object of ``--data``, the default
signatures): the ``robust`` preset trained on all of it (time, as ``rgbd-rbf train`` fits
it), its model file's size, and ``predict_set`` / ``predict`` / ``decision_function``
throughput on its rows repeated to 100,000 objects, beside 1-NN on the same rows (each
method's best of ``ROUNDS`` interleaved rounds, wall clock and CPU time); written to
``--json`` (default ``benchmarks/bench_classifier.json``) with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

ROUNDS = 5  # real benchmark: each method's best of this many interleaved rounds
RBF_METHODS = ("predict_set", "predict", "decision_function")


def _limit_threads(n: int) -> None:
    """Pin numba, BLAS and OpenMP to ``n`` threads (before numpy is imported)."""
    for var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(n)


def _best_of_rounds(methods, Xq, rounds):
    """Best wall and CPU seconds of each method over ``rounds`` rounds, methods interleaved.

    On a shared machine a single call measures the other jobs as much as the method; taking
    every method's best of several interleaved rounds compares them under the same load.
    """
    wall = dict.fromkeys(methods, float("inf"))
    cpu = dict.fromkeys(methods, float("inf"))
    for _ in range(rounds):
        for name, method in methods.items():
            start, start_cpu = time.perf_counter(), time.process_time()
            method(Xq)
            wall[name] = min(wall[name], time.perf_counter() - start)
            cpu[name] = min(cpu[name], time.process_time() - start_cpu)
    return wall, cpu


def _time(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def _bench_rbf(X, y, Xq, params=None):
    from rgbd_rbf import RBFSetClassifier

    RBFSetClassifier().fit(X[:50], y[:50] % 2)  # load the compiled kernel from numba's cache
    fit_s, clf = _time(lambda: RBFSetClassifier(**(params or {})).fit(X, y))
    set_s, _ = _time(lambda: clf.predict_set(Xq))
    pred_s, pred = _time(lambda: clf.predict(Xq))
    return fit_s, len(Xq) / set_s, len(Xq) / pred_s, pred, clf


def _bench_preset(X, y, Xq, preset):
    """A preset fitted as ``rgbd-rbf train`` fits it (`rgbd_rbf.models.fit_table`).

    The synthetic objects are one physical object per class, seen in one video of
    consecutive frames: the calibration groups are then blocks of frames, as for a real
    object turned once in front of the camera.
    """
    import numpy as np

    from rgbd_rbf.datasets import FeatureTable
    from rgbd_rbf.models import fit_table

    labels = np.array([f"class{k}" for k in y])
    views = np.array([f"1_{i}" for i in range(len(y))])
    paths = np.array([""] * len(y))
    table = FeatureTable(X, labels, labels, views, paths, paths, np.arange(len(y)))
    fit_s, clf = _time(lambda: fit_table(table, preset=preset))
    set_s, _ = _time(lambda: clf.predict_set(Xq))
    pred_s, _ = _time(lambda: clf.predict(Xq))
    return fit_s, len(Xq) / set_s, len(Xq) / pred_s


def _bench_sklearn(make, X, y, Xq):
    fit_s, clf = _time(lambda: make().fit(X, y))
    pred_s, pred = _time(lambda: clf.predict(Xq))
    return fit_s, len(Xq) / pred_s, pred


def _run_problem(name, counts, n_query, seed):
    import numpy as np
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.svm import SVC

    from rgbd_rbf.datasets import synthetic_clusters

    X, y = synthetic_clusters(counts, seed=seed)
    # the same seed and number of classes: the same class centres
    Xq, yq = synthetic_clusters([n_query // len(counts)] * len(counts), seed=seed)
    rbf_fit, rbf_set_rate, rbf_rate, rbf_pred, clf = _bench_rbf(X, y, Xq)
    for preset in ("robust",):  # the preset for new viewpoints (calibrated, relative rule)
        fit_s, set_rate, rate = _bench_preset(X, y, Xq, preset)
        print(f"\n{name}: preset {preset!r}: train {fit_s:.3f} s, predict_set "
              f"{set_rate:,.0f} objects/s, predict {rate:,.0f} objects/s")  # fmt: skip
    rows = [("RBFSetClassifier", len(X), rbf_fit, len(Xq), rbf_rate, np.mean(rbf_pred == yq))]
    knn_fit, knn_rate, knn_pred = _bench_sklearn(lambda: KNeighborsClassifier(5), X, y, Xq)
    rows.append(("KNeighborsClassifier(5)", len(X), knn_fit, len(Xq), knn_rate,
                 np.mean(knn_pred == yq)))  # fmt: skip
    n_svc = min(len(X), 10_000)
    pick = np.random.default_rng(0).permutation(len(X))[:n_svc]
    Xs, ys = X[pick], y[pick]
    svc = lambda: SVC(gamma="scale")  # noqa: E731
    Xsq = Xq[:n_svc] if n_svc < len(X) else Xq
    svc_fit, svc_rate, svc_pred = _bench_sklearn(lambda: _scaled(svc()), Xs, ys, Xsq)
    rows.append(("SVC (standardised)", n_svc, svc_fit, len(Xsq), svc_rate,
                 np.mean(svc_pred == yq[: len(Xsq)])))  # fmt: skip
    _print_table(name, rows, rbf_set_rate, clf)


def _scaled(estimator):
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler

    return make_pipeline(StandardScaler(), estimator)


def _print_table(name, rows, rbf_set_rate, clf):
    rbf_fit, rbf_rate = rows[0][2], rows[0][4]
    print(f"\n## {name}  (nodes per network: min {clf.n_nodes_.min()}, "
          f"median {int(sorted(clf.n_nodes_.ravel())[clf.n_nodes_.size // 2])}, "
          f"max {clf.n_nodes_.max()}, total {clf.n_nodes_.sum()})")  # fmt: skip
    print(f"RBFSetClassifier.predict_set: {rbf_set_rate:,.0f} objects/s")
    head = f"{'method':<26}{'n_train':>9}{'train s':>10}{'× RBF':>8}{'n_pred':>9}"
    print(head + f"{'objects/s':>13}{'RBF ×':>8}{'accuracy':>10}")
    for method, n_train, fit_s, n_pred, rate, acc in rows:
        print(f"{method:<26}{n_train:>9,}{fit_s:>10.3f}{fit_s / rbf_fit:>8.1f}{n_pred:>9,}"
              f"{rate:>13,.0f}{rbf_rate / rate:>8.1f}{acc:>10.3f}")  # fmt: skip


def _run_real(data, threads, out):
    """The robust preset on the real benchmark: train time, file size, throughput (JSON)."""
    import json
    import tempfile
    from pathlib import Path

    import numpy as np
    from sklearn.neighbors import KNeighborsClassifier

    from rgbd_rbf import save_model
    from rgbd_rbf.classify import PRESETS
    from rgbd_rbf.datasets import compute_features, write_manifest_for_layout
    from rgbd_rbf.evaluation import fit_like_train

    with tempfile.TemporaryDirectory() as tmp:
        manifest = Path(tmp) / "bench.csv"
        write_manifest_for_layout(Path(data), "all", manifest)
        table = compute_features(manifest, progress=False)
        labels, counts = np.unique(table.labels, return_counts=True)
        # a class seen once (the one cereal-box view) cannot be calibrated: left out
        rows = np.flatnonzero(np.isin(table.labels, labels[counts >= 2]))
        fit_like_train(PRESETS["robust"], table, rows[:200])  # numba's cache loaded first
        fit_s, clf = _time(lambda: fit_like_train(PRESETS["robust"], table, rows))
        size = save_model(clf, Path(tmp) / "model.npz").stat().st_size
    Xq = np.tile(table.X[rows], (100_000 // len(rows) + 1, 1))[:100_000]
    nn = KNeighborsClassifier(1).fit(table.X[rows], table.labels[rows])
    methods = {  # the RBF_METHODS, then the baseline
        "predict_set": clf.predict_set,
        "predict": clf.predict,
        "decision_function": clf.decision_function,
        "one_nn_predict": nn.predict,
    }
    clf.predict(Xq[:1000])
    load_before = list(os.getloadavg())
    wall, cpu = _best_of_rounds(methods, Xq, ROUNDS)
    figures = {
        "threads": threads, "load_average_before": load_before,
        "load_average": list(os.getloadavg()), "n_train": len(rows),
        "n_classes": len(clf.classes_), "exemplars": clf.n_exemplars_.tolist(),
        "train_seconds": fit_s, "model_bytes": size, "n_query": len(Xq), "rounds": ROUNDS,
        **{f"{name}_per_s": len(Xq) / wall[name] for name in methods},
        **{f"{name}_cpu_per_s": len(Xq) / cpu[name] for name in methods},
        **{f"{name}_over_one_nn": wall["one_nn_predict"] / wall[name] for name in RBF_METHODS},
        "preset": PRESETS["robust"],
    }  # fmt: skip
    print(
        f"\n## real benchmark ({len(rows)} objects, {len(clf.classes_)} classes), preset "
        f"robust: train {fit_s:.2f} s, model file {size / 1e6:.2f} MB, predict_set "
        f"{figures['predict_set_per_s']:,.0f} /s, predict {figures['predict_per_s']:,.0f} /s, "
        f"decision_function {figures['decision_function_per_s']:,.0f} /s, 1-NN predict "
        f"{figures['one_nn_predict_per_s']:,.0f} /s (best of {ROUNDS} rounds, load "
        f"{os.getloadavg()})"
    )
    Path(out).write_text(json.dumps(figures, indent=1) + "\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="cores to use (default 1)")
    parser.add_argument("--quick", action="store_true", help="10,000-sample large problem")
    parser.add_argument("--data", help="real captures: also time the preset on the benchmark")
    parser.add_argument("--json", default="benchmarks/bench_classifier.json")
    parser.add_argument("--real-only", action="store_true", help="only the real benchmark")
    args = parser.parse_args(argv)
    _limit_threads(args.threads)
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=args.threads):
        print(f"threads: {args.threads}; python {sys.version.split()[0]}")
        if args.data:
            _run_real(args.data, args.threads, args.json)
        if args.real_only:
            return
        print("synthetic Gaussian clusters, 12 features (speed only, not accuracy on real data)")
        from rgbd_rbf.datasets import PAPER_TRAINING_COUNTS

        _run_problem("paper-sized: 10 classes, 561 training samples", PAPER_TRAINING_COUNTS,
                     100_000, 0)  # fmt: skip
        n_large = 1_000 if args.quick else 10_000
        _run_problem(f"large: 10 classes, {10 * n_large:,} training samples", [n_large] * 10,
                     100_000, 1)  # fmt: skip


if __name__ == "__main__":
    main()
