"""The hand-set background tests' grid and its selection under a budget of objects lost."""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.datasets import ManifestRow, compute_features, write_manifest
from rgbd_rbf.evaluation.scenes._frames import PROBE_LABELS
from rgbd_rbf.evaluation.scenes._regions import Regions, filter_figures
from rgbd_rbf.features import BackgroundRule, RegionGeometry, box_thickness

__all__ = [
    "GRID",
    "MAX_LOST",
    "class_marked",
    "grid_rules",
    "rule_dict",
    "select_rule",
    "training_sizes",
]

MAX_LOST = 0.02
"""The budget: at most this share of objects (and of each training class's rows) marked."""
Values = tuple[float | None, ...]
GRID: dict[str, Values] = {
    "max_depth": (None, 4.0, 3.0, 2.5, 2.0, 1.5),
    "max_extent": (None, 0.8, 0.6, 0.5, 0.4),
    "min_height": (None, 0.02, 0.03, 0.04, 0.05),
    "max_base": (None, 0.3, 0.25, 0.2, 0.15, 0.1),
    "min_extent": (None, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08),
    "max_cut": (None, 0.95, 0.85, 0.7, 0.5),
    "min_thickness": (None, 0.04, 0.08, 0.12, 0.16),
    "max_attached": (None, 0.7, 0.6, 0.5, 0.4, 0.3),
}
"""The background rule's grid: each test from off to its most demanding threshold (metres;
``max_cut``, ``min_thickness`` and ``max_attached`` are shares)."""


def grid_rules() -> list[BackgroundRule]:
    """Every point of :data:`GRID`, in grid order."""
    return [
        BackgroundRule(**dict(zip(GRID, p, strict=True))) for p in itertools.product(*GRID.values())
    ]


def class_marked(rule: BackgroundRule, sizes: dict[str, np.ndarray]) -> dict[str, float]:
    """Return the share of each training class's objects that the tests measurable on it mark.

    ``sizes``: each class's ``(n, 3)`` box sides in metres (``size_1..3`` of its signatures);
    the size tests (``large``, ``small``) and ``thin`` apply.

    Examples
    --------
    >>> import numpy as np
    >>> sizes = {"mug": np.array([[0.1, 0.08, 0.08]]), "board": np.array([[0.7, 0.5, 0.02]])}
    >>> class_marked(BackgroundRule(max_extent=0.6), sizes)
    {'mug': 0.0, 'board': 1.0}
    """
    return {label: round(float(_class_marks(rule, s).mean()), 4) for label, s in sizes.items()}


def _class_marks(rule: BackgroundRule, sizes: np.ndarray) -> np.ndarray:
    n = len(sizes)
    geometry = RegionGeometry(
        np.zeros(n), sizes[:, 0], np.full(n, np.nan), np.full(n, np.nan),
        thickness=box_thickness(sizes),
    )  # fmt: skip
    sized = BackgroundRule(
        max_extent=rule.max_extent, min_extent=rule.min_extent, min_thickness=rule.min_thickness
    )
    marked: np.ndarray = sized.reasons(geometry) != ""
    return marked


def _test_masks(
    geometry: RegionGeometry, sizes: dict[str, np.ndarray], grid: Mapping[str, Values]
) -> tuple[list[list[np.ndarray]], list[list[np.ndarray]]]:
    """Each grid value's marks, per test in grid order: (on the regions, on the classes' rows).

    A rule marks a region when any of its tests holds (`BackgroundRule.reasons`), so a grid
    point's marks are the union of its values' masks.
    """
    rows = np.concatenate(list(sizes.values()))
    regions, classes = [], []
    for name, values in grid.items():
        rules = [BackgroundRule(**{name: v}) for v in values]
        regions.append([r.reasons(geometry) != "" for r in rules])
        classes.append([_class_marks(r, rows) for r in rules])
    return regions, classes


def select_rule(
    regions: Regions, sizes: dict[str, np.ndarray], grid: Mapping[str, Values] = GRID
) -> tuple[BackgroundRule, dict[str, Any], dict[str, Any]]:
    """Return the grid point a tuning side chooses: (rule, its figures, the frontier).

    The highest score (mean of the mOSD background and desk unlabelled shares marked) with
    at most :data:`MAX_LOST` of the objects lost and of every class's ``sizes`` rows marked;
    ties go to fewer objects lost, fewer tests on, the earlier grid point. The frontier: the
    best score within each budget of objects lost (0, 0.01, 0.02, 0.05, 0.1).

    Parameters
    ----------
    regions : Regions
        The tuning side's regions.
    sizes : dict of str to (n, 3) float
        Each training class's box sides, metres (`training_sizes`).
    grid : mapping of test threshold name to its values
        :data:`GRID` by default; a test left out stays off.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.features import RegionGeometry
    >>> g = RegionGeometry(*(np.array(v) for v in ([1.0, 1.0, 3.0], [0.1, 0.9, 0.2],
    ...                                            [0.1, 0.1, 0.1], [0.0, 0.0, 0.0])))
    >>> regions = Regions(g, np.array(["mosd"] * 3), np.array(["object", "background",
    ...                   "background"]), np.zeros(3, bool))
    >>> sizes = {"mug": np.array([[0.1, 0.08, 0.08]])}
    >>> rule, figures, _ = select_rule(regions, sizes, grid={"max_extent": (None, 0.5)})
    >>> rule.max_extent, figures["objects_lost"], figures["mosd_background_marked"]
    (0.5, 0.0, 0.5)
    """
    best: tuple[Any, ...] | None = None
    frontier: dict[float, float] = {}
    region_masks, class_masks = _test_masks(regions.geometry, sizes, grid)
    per_class = np.cumsum([0] + [len(s) for s in sizes.values()])
    roles = [regions.role == r for r in ("object", "background", "unlabelled")]
    obj = roles[0]

    def share(marked: np.ndarray, mask: np.ndarray) -> float:  # as filter_figures rounds it
        return round(float(marked[mask].mean()), 4) if mask.any() else 0.0

    for order, point in enumerate(itertools.product(*(range(len(v)) for v in grid.values()))):
        on = [k for k, i in enumerate(point) if i]
        hidden = _union([class_masks[k][point[k]] for k in on], int(per_class[-1]))
        marked_share = np.add.reduceat(hidden, per_class[:-1], dtype=float) / np.diff(per_class)
        if np.round(marked_share, 4).max() > MAX_LOST:
            continue  # a known class hidden by the tests its rows are measured by
        marked = _union([region_masks[k][point[k]] for k in on], obj.size)
        lost, bg, unl = (share(marked, m) for m in roles)
        score = float(np.mean([bg, unl]))
        for budget in (0.0, 0.01, 0.02, 0.05, 0.1):
            if lost <= budget:
                frontier[budget] = max(frontier.get(budget, 0.0), float(score))
        if lost > MAX_LOST:
            continue
        key = (-score, lost, len(on), order)
        if best is None or key < best[0]:
            best = (key, point)
    assert best is not None  # the all-off point loses nothing
    rule = BackgroundRule(**{name: grid[name][i] for name, i in zip(grid, best[1], strict=True)})
    fig = filter_figures(regions, rule.reasons(regions.geometry) != "")
    return rule, fig, {str(k): round(v, 4) for k, v in sorted(frontier.items())}


def _union(masks: Sequence[np.ndarray], n: int) -> np.ndarray:
    """``(n,)`` bool: where any of ``masks`` holds (none: nowhere)."""
    out = np.zeros(n, bool)
    for mask in masks:
        out |= mask
    return out


def rule_dict(rule: BackgroundRule) -> dict[str, float | None]:
    """Return the rule's thresholds by name, in the order of :data:`GRID` (None: off).

    Examples
    --------
    >>> list(rule_dict(BackgroundRule(max_depth=1.5)).items())[:2]
    [('max_depth', 1.5), ('max_extent', None)]
    """
    return {name: getattr(rule, name) for name in GRID}


def training_sizes(rows: Sequence[ManifestRow], work: Path) -> dict[str, np.ndarray]:
    """Return the box sides (``size_1..3``, metres, ``(n, 3)``) of every training row, per class.

    ``rows``: a layout's manifest rows (:data:`PROBE_LABELS` left out); ``work``: a folder for
    the manifest written on the way.

    Examples
    --------
    >>> from pathlib import Path
    >>> from rgbd_rbf.datasets import layout_rows
    >>> rows = layout_rows(Path("../shared/data"), "all")  # doctest: +SKIP
    >>> sizes = training_sizes(rows, Path("/tmp"))  # doctest: +SKIP
    >>> sizes["soda_can"].shape  # doctest: +SKIP
    (33, 3)
    """
    manifest = work / "classes.csv"
    write_manifest([r for r in rows if r.label not in PROBE_LABELS], manifest)
    table = compute_features(manifest, progress=False)
    return {str(c): table.X[table.labels == c, :3] for c in np.unique(table.labels)}
