"""Write model files of one format with that format's code, and their outputs.

Usage: ``PYTHONPATH=<that commit>/src python make_models.py OUT_DIR [TAG [NAME ...]]`` (not
a test module): TAG (default ``v3``) names the files ``<name>_<TAG>.npz`` and
``expected_<TAG>.npz``; NAMEs (default all) choose among ``paper``, ``robust``,
``class_auto``.
"""

import sys
from pathlib import Path

import numpy as np

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.datasets import calibration_groups, compute_features, load_sample_manifest


def main() -> None:
    out = Path(sys.argv[1])
    tag = sys.argv[2] if len(sys.argv) > 2 else "v3"
    names = sys.argv[3:]
    out.mkdir(parents=True, exist_ok=True)
    t = compute_features(load_sample_manifest(), cache=False, progress=False)
    groups = calibration_groups(t.objects, t.views)
    rng = np.random.default_rng(7)
    Xq = np.concatenate([t.X, t.X * rng.uniform(0.8, 1.25, size=t.X.shape)])
    new = t.y == "ball"
    Xadd = np.concatenate([t.X[new] * 1.5, t.X[t.y == "apple"]])
    yadd = np.array(["zz_new"] * new.sum() + ["apple"] * (t.y == "apple").sum())
    models = {
        "paper": RBFSetClassifier(),
        "robust": RBFSetClassifier.from_preset("robust"),
        "class_auto": RBFSetClassifier(
            scaling="class",
            combine="sum-distance",
            coverage=0.9,
            calibration="class",
            relative_margin="auto",
            group_weights="calibrated",
            shuffle=True,
            random_state=4,
            outlier_label="none",
        ),
    }
    expected = {"X": Xq, "X_add": Xadd, "y_add": yadd}
    for name, m in models.items():
        if names and name not in names:
            continue
        m.fit(t.X, t.y, groups=groups)
        save_model(m, out / f"{name}_{tag}.npz", metadata={"written_by": f"rgbd-rbf {tag}"})
        expected[f"{name}_decision"] = m.decision_function(Xq)
        expected[f"{name}_nonconformity"] = m.nonconformity(Xq)
        expected[f"{name}_predict"] = m.predict(Xq).astype(str)
        loaded = load_model(out / f"{name}_{tag}.npz").partial_fit(Xadd, yadd)
        expected[f"{name}_after_partial_fit"] = loaded.decision_function(Xq)
    np.savez_compressed(out / f"expected_{tag}.npz", **expected)


if __name__ == "__main__":
    main()
