"""Does ``coverage=c`` deliver ``c``? The robust preset at several nominal levels, every rotation.

A report on the **test sides** of `rgbd_rbf.datasets.shift_rotations` (the target:
achieved coverage within ``c ± 0.02`` on each rotation, every class at least ``c - 0.10``).
Nothing is chosen here; the preset and its default level come from
``benchmarks/select_preset.py``. Fitted as ``rgbd-rbf train`` fits (calibration groups of
`rgbd_rbf.datasets.calibration_groups`), with ``from_preset("robust", coverage=c)``.

Run::

    nice .venv/bin/python benchmarks/coverage_levels.py --data ../shared/data \
        --out benchmarks/coverage_levels.md
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from rgbd_rbf import RBFSetClassifier
from rgbd_rbf.datasets import (
    FeatureTable,
    calibration_groups,
    compute_features,
    shift_rotations,
    write_manifest_for_layout,
)

LEVELS = (0.8, 0.9, 0.95, 0.97, 0.99)


def load(data: Path, tmp: Path) -> FeatureTable:
    """Signatures of every labelled object of ``data`` (the default split's table)."""
    manifest = tmp / "manifest_all.csv"
    write_manifest_for_layout(data, "all", manifest, split_rule="default")
    return compute_features(manifest, progress=False)


def achieved(table: FeatureTable, rotation, coverage: float) -> tuple[float, float, str]:
    """Test coverage, worst class coverage and its name for one rotation and level."""
    rows = rotation.train
    groups = calibration_groups(table.objects[rows], table.views[rows])
    clf = RBFSetClassifier.from_preset("robust", coverage=coverage)
    clf.fit(table.X[rows], table.labels[rows], groups=groups)
    test = rotation.test[np.isin(table.labels[rotation.test], clf.classes_)]
    y = table.labels[test]
    hit = clf.predict_set(table.X[test])[np.arange(len(test)), np.searchsorted(clf.classes_, y)]
    per_class = {c: float(hit[y == c].mean()) for c in np.unique(y)}
    worst = min(per_class, key=per_class.__getitem__)
    return float(hit.mean()), per_class[worst], worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=Path("../shared/data"))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/coverage_levels.md"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        table = load(args.data, Path(tmp))
    rotations = shift_rotations(table)
    lines = [
        "# `coverage=c` of the robust preset on every rotation (TEST figures, report only)",
        "",
        "Cell: achieved coverage / worst class coverage (class). Target: c ± 0.02, worst class "
        "≥ c − 0.10.",
        "",
        "| c | " + " | ".join(r.name for r in rotations) + " |",
        "|" + "---|" * (len(rotations) + 1),
    ]
    for c in LEVELS:
        cells = []
        for rot in rotations:
            cov, worst, name = achieved(table, rot, c)
            cells.append(f"{100 * cov:.1f} / {100 * worst:.0f} ({name})")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
