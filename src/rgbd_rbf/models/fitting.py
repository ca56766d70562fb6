"""Fit a preset on a feature table as ``rgbd-rbf train`` does: the one place that says how.

`fit_table` trains an `~rgbd_rbf.classify.RBFSetClassifier` of a preset on a
`~rgbd_rbf.datasets.FeatureTable`: calibrated presets get the calibration groups of
`rgbd_rbf.datasets.calibration_groups` (a whole camera elevation held out, frame blocks where an
object has one video; with ``grouping="instances"`` a scene's views of one physical object,
`rgbd_rbf.datasets.instance_calibration_groups`); independent classes train on workers when
asked (`fit_parallel`, the same model). `add_to_model` trains a table's classes into a fitted
model, the others unchanged. `rgbd_rbf.train`, the benchmarks and the tests all fit through
these two functions.
"""

from __future__ import annotations

import copy
import warnings
from typing import TYPE_CHECKING, Any

from rgbd_rbf.errors import InputError

if TYPE_CHECKING:
    from rgbd_rbf.datasets.table import FeatureSettings

__all__ = [
    "DEFAULT_GROUPING",
    "GROUPINGS",
    "add_to_model",
    "fit_table",
    "preset_parameters",
    "preset_settings",
]

GROUPINGS = ("views", "instances")
"""How scene views are grouped for calibration: each view alone, or by pseudo-instance."""

DEFAULT_GROUPING = "views"
"""The grouping ``rgbd-rbf train`` uses (see `fit_table`). ``benchmarks/select_robust17.py``
chose ``"instances"``; ``benchmarks/select_robust19.py`` (its loss with a scene term: desk
blocks held out inside the training sides) chose ``"views"`` again: by pseudo-instance, the
one global threshold loosens for every class and the desk's regions of no labelled object
get about twice the label sets. Both rules were committed before they were run."""


def preset_parameters(preset: str, **overrides: Any) -> dict[str, Any]:
    """Return the `RBFSetClassifier` parameters of a preset with ``overrides`` on top.

    Examples
    --------
    >>> preset_parameters("paper", sigma_coef=1.0)
    {'sigma_coef': 1.0}
    >>> preset_parameters("robust")["coverage"]
    0.99
    """
    from rgbd_rbf.classify import PRESETS

    if preset not in PRESETS:
        raise InputError(f"preset must be one of {', '.join(map(repr, PRESETS))}; got {preset!r}")
    # a copy: the preset holds a dict (group_scale) that a model must not share
    return copy.deepcopy({**PRESETS[preset], **overrides})


def preset_settings(preset: str, settings: FeatureSettings) -> FeatureSettings:
    """Return ``settings`` with the surface cues on exactly when ``preset`` weighs them.

    A preset with a ``"surface"`` group (``robust-surface``) reads the five surface cues after
    the twelve numbers, so its signatures are computed with them; the other presets read the
    twelve only.

    Raises
    ------
    InputError
        Settings with the surface cues for a preset without the group, or an unknown preset.

    Examples
    --------
    >>> from rgbd_rbf.datasets import DEFAULT_SETTINGS
    >>> preset_settings("robust-surface", DEFAULT_SETTINGS).surface
    True
    >>> preset_settings("robust", DEFAULT_SETTINGS) == DEFAULT_SETTINGS
    True
    """
    from dataclasses import replace

    wanted = "surface" in (preset_parameters(preset).get("groups") or {})
    if settings.surface and not wanted:
        raise InputError(
            f"the {preset} preset has no surface group: signatures with the surface cues "
            "need the robust-surface preset"
        )
    return settings if settings.surface == wanted else replace(settings, surface=wanted)


def fit_table(
    table: Any,
    *,
    preset: str = "robust",
    n_jobs: int | None = None,
    client: Any = None,
    grouping: str = DEFAULT_GROUPING,
    **overrides: Any,
) -> Any:
    """Fit the preset's `RBFSetClassifier` on a feature table, as ``rgbd-rbf train`` does.

    Parameters
    ----------
    table : FeatureTable
        The training rows (``X (n, 12)``, ``y``, ``objects``, ``views``).
    preset : {"robust", "paper"}
        `rgbd_rbf.classify.PRESETS`.
    n_jobs : int, optional
        joblib workers for classes that train independently (uncalibrated, unscaled presets);
        None or 1 trains in this process. Calibrated presets always train here, in one fit.
    client : distributed.Client, optional
        Train independent classes on this Dask cluster instead.
    grouping : {"views", "instances"}, default DEFAULT_GROUPING
        Calibration groups of the rows that only their view can group (scene frames, such as
        mOSD's, which name no object across frames): each view alone
        (`rgbd_rbf.datasets.calibration_groups`), or the views of each class grouped by
        pseudo-instance, clusters of their box sides
        (`rgbd_rbf.datasets.instance_calibration_groups`), so a held-out group is a physical
        object the fit has not seen. Turntable and sweep rows keep their groups either way.
    **overrides
        `RBFSetClassifier` parameters over the preset's (``coverage``, ``sigma_coef``, …).

    Returns
    -------
    RBFSetClassifier
        Fitted; the same model whichever ``n_jobs`` / ``client``.

    Examples
    --------
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> model = fit_table(table.select("train"), preset="paper")
    >>> len(model.classes_)
    7
    """
    from rgbd_rbf.classify import RBFSetClassifier
    from rgbd_rbf.models.parallel import coupled_options, fit_parallel

    params = preset_parameters(preset, **overrides)
    if grouping not in GROUPINGS:
        raise InputError(
            f"grouping must be one of {', '.join(map(repr, GROUPINGS))}; got {grouping!r}"
        )
    parallel = client is not None or n_jobs not in (None, 1)
    if parallel and not coupled_options(params):
        return fit_parallel(
            table.X, table.y, 1 if n_jobs is None else n_jobs, client=client, **params
        )
    groups = _groups(table, grouping)
    if params.get("calibration") == "class" and params.get("coverage") is not None:
        _warn_if_one_elevation(table.objects, table.views)
    return RBFSetClassifier(**params).fit(table.X, table.y, groups=groups)


def _groups(table: Any, grouping: str) -> Any:
    """Return the calibration groups of ``table``'s rows under ``grouping`` (`GROUPINGS`)."""
    from rgbd_rbf.datasets import calibration_groups, instance_calibration_groups

    _check_grouping(grouping)
    if grouping == "instances":
        return instance_calibration_groups(table.objects, table.views, table.y, table.X)
    return calibration_groups(table.objects, table.views)


def _check_grouping(grouping: str) -> None:
    if grouping not in GROUPINGS:
        choices = ", ".join(map(repr, GROUPINGS))
        raise InputError(f"grouping must be one of {choices}; got {grouping!r}")


def _warn_if_one_elevation(objects: Any, views: Any) -> None:
    """Warn when per-class thresholds can only be calibrated within one camera elevation.

    With one video per turntable object, `calibration_groups` falls back to frame blocks of
    that video: a class's threshold then sees no other elevation, and its coverage on one is
    lower than asked (one global threshold borrows from every class and holds better).
    """
    from rgbd_rbf.datasets import turntable_videos

    videos = turntable_videos(objects, views)
    if videos and all(len(v) == 1 for v in videos.values()):
        warnings.warn(
            "calibration='class' on turntable objects seen from one video each: every class's "
            "threshold is calibrated on frame blocks of its own camera elevation, so coverage "
            "on another elevation will be lower than asked; calibration='global' shares one "
            "threshold across the classes",
            UserWarning,
            stacklevel=3,
        )


def add_to_model(model: Any, table: Any, *, grouping: str = DEFAULT_GROUPING) -> Any:
    """Train the table's classes into a fitted `RBFSetClassifier`; the other classes stay.

    The new classes get the model's own parameters and the calibration groups of
    `fit_table`'s ``grouping`` (`RBFSetClassifier.partial_fit`).

    Returns
    -------
    RBFSetClassifier
        ``model`` itself, grown.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> train = table.select("train")
    >>> model = fit_table(train.take(np.flatnonzero(train.y != "apple")), preset="paper")
    >>> apples = train.take(np.flatnonzero(train.y == "apple"))
    >>> "apple" in add_to_model(model, apples).classes_
    True
    """
    model.partial_fit(table.X, table.y, groups=_groups(table, grouping))
    return model
