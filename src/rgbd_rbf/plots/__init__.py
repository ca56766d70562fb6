"""Figures: the sigma sweep (Fig. 10) with matplotlib, region overlays with Pillow.

matplotlib is an optional extra (``pip install rgbd-rbf[plot]``), imported only when a
matplotlib figure is asked for.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.plots import overlay_regions
>>> overlay_regions(None, np.array([[0, 1], [1, 1]])).shape
(2, 2, 3)
"""

from __future__ import annotations

from rgbd_rbf.plots.overlay import overlay_regions, region_colours
from rgbd_rbf.plots.rejection_curves import plot_rejection_curves
from rgbd_rbf.plots.sigma_sweep import plot_sigma_sweep, require_matplotlib

__all__ = [
    "overlay_regions",
    "plot_rejection_curves",
    "plot_sigma_sweep",
    "region_colours",
    "require_matplotlib",
]
