"""Write format-3 model files with the pre-refactor code (commit 42bf393), and their outputs.

Usage: ``PYTHONPATH=<that commit>/src python make_models.py OUT_DIR`` (not a test module).
"""

import sys
from pathlib import Path

import numpy as np

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.datasets import calibration_groups, compute_features, load_sample_manifest


def main() -> None:
    out = Path(sys.argv[1])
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
        m.fit(t.X, t.y, groups=groups)
        save_model(m, out / f"{name}_v3.npz", metadata={"written_by": "rgbd-rbf format 3"})
        expected[f"{name}_decision"] = m.decision_function(Xq)
        expected[f"{name}_nonconformity"] = m.nonconformity(Xq)
        expected[f"{name}_predict"] = m.predict(Xq).astype(str)
        loaded = load_model(out / f"{name}_v3.npz").partial_fit(Xadd, yadd)
        expected[f"{name}_after_partial_fit"] = loaded.decision_function(Xq)
    np.savez_compressed(out / "expected_v3.npz", **expected)


if __name__ == "__main__":
    main()
