"""The shift protocol's rejection curves figure."""

from __future__ import annotations

from rgbd_rbf.plots import plot_rejection_curves


def test_one_panel_per_rotation_and_a_line_per_method() -> None:
    r = {"curve": {"known_coverage": [0.0, 1.0], "unknown_rejected": [1.0, 0.0]},
         "auroc": None, "known_coverage": 0.9, "unknown_empty": 0.5}  # fmt: skip
    result = {"rotations": {f"r{k}": {"loco": {"m": r, "n": r}} for k in range(3)}}
    fig = plot_rejection_curves(result, ["m", "n"])
    used = [ax for ax in fig.axes if ax.lines]
    # per method its curve and its dot, plus the two guide lines
    assert len(used) == 3 and all(len(ax.lines) == 2 * 2 + 2 for ax in used)
