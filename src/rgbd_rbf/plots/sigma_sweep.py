"""Fig. 10: false negatives and multi-labelled objects, and mean labels, against sigma."""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, Any

from rgbd_rbf.errors import MissingExtraError

if TYPE_CHECKING:
    from rgbd_rbf.evaluation.sweep import SweepResult

__all__ = ["plot_sigma_sweep", "require_matplotlib"]


def require_matplotlib() -> ModuleType:
    """Import ``matplotlib.pyplot`` with the non-interactive Agg backend.

    Raises
    ------
    MissingExtraError
        If matplotlib is not installed; the message names the ``plot`` extra.

    Examples
    --------
    >>> require_matplotlib().__name__
    'matplotlib.pyplot'
    """
    try:
        import matplotlib
    except ModuleNotFoundError as err:
        raise MissingExtraError("plots (matplotlib)", "plot") from err
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_sigma_sweep(result: SweepResult, *, paper_coefs: tuple[float, ...] = (2.1,)) -> Any:
    """Draw the two panels of Fig. 10 from a sigma sweep.

    Parameters
    ----------
    result : SweepResult
        From :func:`rgbd_rbf.evaluation.sigma_sweep`.
    paper_coefs : tuple of float
        Coefficients marked with a dotted vertical line (the paper's 2.1).

    Returns
    -------
    matplotlib.figure.Figure
        Top: false-negative and multi-label rates (% of objects); bottom: mean labels per
        object; sigma coefficient on a log axis. Save it with ``fig.savefig(path)``.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.evaluation import SweepResult, set_metrics
    >>> rep = set_metrics(np.array([[True, True]]), ["a"], ["a", "b"])
    >>> fig = plot_sigma_sweep(SweepResult(np.array([1.0, 2.0]), [rep, rep]))
    >>> len(fig.axes)
    2
    """
    plt = require_matplotlib()
    fig, (ax_err, ax_lab) = plt.subplots(2, 1, figsize=(6.4, 6.4), sharex=True)
    c = result.coefficients
    ax_err.plot(c, 100 * result.false_negative_rate, "o-", label="false negative")
    ax_err.plot(c, 100 * result.multi_label_rate, "s-", label="false positive (multi-labelled)")
    ax_err.set_ylabel("objects (%)")
    ax_err.legend()
    ax_lab.plot(c, result.mean_labels, "o-", color="C2")
    ax_lab.set_ylabel("mean labels per object")
    ax_lab.set_xlabel("coefficient of sigma")
    ax_lab.set_xscale("log")
    ticks = [t for t in (0.2, 0.5, 1, 2, 5, 8) if c.min() / 1.5 <= t <= c.max() * 1.5]
    ax_lab.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax_lab.xaxis.set_minor_formatter(plt.NullFormatter())
    for ax in (ax_err, ax_lab):
        ax.grid(True, which="both", alpha=0.3)
        for coef in paper_coefs:
            ax.axvline(coef, color="grey", linestyle=":")
    fig.suptitle("Performance against the sigma coefficient (cf. the paper's Fig. 10)")
    fig.tight_layout()
    return fig
