"""The shift protocol's leave-one-class-out trade-off curves, one panel per rotation."""

from __future__ import annotations

from typing import Any

from rgbd_rbf.plots.sigma_sweep import require_matplotlib

__all__ = ["plot_rejection_curves"]


def plot_rejection_curves(result: dict[str, Any], methods: list[str]) -> Any:
    """Draw the rejection curves of ``methods`` on every rotation of a protocol result.

    Parameters
    ----------
    result : dict
        The shift protocol's result: ``result["rotations"][name]["loco"][method]`` holds
        ``curve`` (``known_coverage``, ``unknown_rejected`` lists), ``auroc``,
        ``known_coverage`` and ``unknown_empty`` (the sets as they are, drawn as a dot).
    methods : list of str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> r = {"curve": {"known_coverage": [0.0, 1.0], "unknown_rejected": [1.0, 0.0]},
    ...      "auroc": 0.5, "known_coverage": 0.9, "unknown_empty": 0.5}
    >>> fig = plot_rejection_curves({"rotations": {"r1": {"loco": {"m": r}}}}, ["m"])
    >>> len(fig.axes)
    2
    """
    from rgbd_rbf.evaluation.protocol import KNOWN_FLOOR  # evaluation imports scikit-learn

    plt = require_matplotlib()
    names = list(result["rotations"])
    cols = (len(names) + 1) // 2
    fig, axes = plt.subplots(2, cols, figsize=(4.2 * cols, 7.8), squeeze=False)
    for ax, name in zip(axes.ravel(), names, strict=False):
        for method in methods:
            r = result["rotations"][name]["loco"][method]
            auroc = "–" if r["auroc"] is None else f"{r['auroc']:.2f}"
            curve = r["curve"]
            line = ax.plot(curve["known_coverage"], curve["unknown_rejected"],
                           label=f"{method} (AUROC {auroc})")[0]  # fmt: skip
            ax.plot([r["known_coverage"]], [r["unknown_empty"]], "o", color=line.get_color())
        ax.axvline(KNOWN_FLOOR, color="grey", lw=0.8, ls=":")
        ax.axhline(0.85, color="grey", lw=0.8, ls=":")
        ax.set(title=name, xlabel="known coverage (distance: known kept)",
               ylabel="unknown rejected", xlim=(0, 1.01), ylim=(0, 1.01))  # fmt: skip
        ax.legend(fontsize=7, loc="lower left")
    for ax in axes.ravel()[len(names) :]:
        ax.axis("off")
    fig.suptitle("Leave-one-class-out, every rotation (test sides; dot = the sets as they are)")
    fig.tight_layout()
    return fig
