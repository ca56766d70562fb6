"""``rgbd_rbf.train``: a manifest in, a `TrainedModel` out — the job of ``rgbd-rbf train``.

The signatures of the manifest's split are computed (from the cache where possible) with the
settings the model will carry, the preset is fitted on them (`fitting.fit_table`), or, with
``add``, the manifest's classes are trained into a saved model with that model's own
settings and parameters (`fitting.add_to_model`). The result knows its signature settings,
so whatever applies it later computes the same signature.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from rgbd_rbf.errors import InputError, TooFewSamplesError

if TYPE_CHECKING:
    from rgbd_rbf.datasets import FeatureSettings, Manifest
    from rgbd_rbf.models.trained import TrainedModel

__all__ = ["train"]


def train(
    manifest: Manifest | str | os.PathLike[str],
    *,
    split: str | None = "train",
    preset: str | None = "robust",
    add: TrainedModel | str | os.PathLike[str] | None = None,
    coverage: float | str | None = None,
    sigma_coef: float | None = None,
    settings: FeatureSettings | None = None,
    n_jobs: int | None = None,
    client: Any = None,
    cache: Any = True,
    progress: bool = False,
    strict: bool = False,
) -> TrainedModel:
    """Train the RBF networks on a manifest's split; return the model with its settings.

    Parameters
    ----------
    manifest : Manifest or path-like
        The labelled objects (a manifest CSV, see `rgbd_rbf.datasets.load_manifest`).
    split : str or None, default "train"
        The rows trained on (`rgbd_rbf.datasets.select_split`); an empty split is an error.
    preset : {"robust", "paper", "robust-surface"} or None, default "robust"
        `rgbd_rbf.classify.PRESETS` (``"robust-surface"`` computes the five surface cues too:
        signatures of 17 columns). With ``add``, the saved model's parameters are kept: None
        (or the saved model's own preset) is accepted, another preset is refused.
    add : TrainedModel or path-like, optional
        A trained model (or its file) to add the manifest's classes to; its other classes
        stay unchanged, and the new ones get its signature settings and parameters.
    coverage : float, "none" or None
        The preset's calibrated coverage overridden (``"none"``: uncalibrated, the paper
        preset only); None keeps the preset's.
    sigma_coef : float, optional
        The preset's sigma coefficient overridden.
    settings : FeatureSettings, optional
        The signature: `rgbd_rbf.datasets.DEFAULT_SETTINGS` (None) or
        `~rgbd_rbf.datasets.PAPER_SETTINGS`; its ``surface`` is set by the preset. With
        ``add``, it must be the saved model's own.
    n_jobs : int, optional
        Worker processes for the signatures and, for independent classes, the fit.
    client : distributed.Client or str, optional
        A Dask client, or the address to open one (``"local"``, ``"tcp://HOST:PORT"``).
    cache, progress, strict
        As `rgbd_rbf.datasets.compute_features`.

    Returns
    -------
    TrainedModel
        With ``metadata`` ``{"preset": ..., "manifest": ...}`` (with ``add``: the saved
        model's, the manifest replaced), saved with `TrainedModel.save`.

    Raises
    ------
    InputError
        An empty split, an unknown preset, ``coverage="none"`` with a calibrated preset, or
        ``add`` with another preset, another signature, or parameter overrides.

    Examples
    --------
    >>> from rgbd_rbf import train
    >>> from rgbd_rbf.datasets import sample_path
    >>> model = train(sample_path() / "manifest.csv", preset="paper", cache=False)
    >>> model.metadata["preset"], model.settings.units, len(model.classes_)
    ('paper', 'si', 7)
    """
    from rgbd_rbf.datasets.cache import split_features
    from rgbd_rbf.models.fitting import add_to_model
    from rgbd_rbf.models.trained import TrainedModel, TrainingRun

    base = _base_model(add, preset, coverage, sigma_coef, settings)
    kept = tuple(str(k) for k in base.classes_) if base is not None else ()  # before it grows
    preset = None if base is not None else preset or "robust"
    overrides = _overrides(preset, coverage, sigma_coef) if preset is not None else {}
    settings = _settings(base, settings, preset)
    options = {"cache": cache, "progress": progress, "strict": strict, "n_jobs": n_jobs}
    with _dask(client, n_jobs) as dask:
        table = split_features(manifest, split, settings=settings, client=dask, **options)
        with _naming(manifest):
            if base is not None:
                estimator = add_to_model(base.estimator, table)
            else:
                estimator = _fit(table, preset or "robust", n_jobs, dask, overrides)
    metadata = dict(base.metadata) if base is not None else {"preset": preset}
    metadata["manifest"] = _manifest_name(manifest)
    run = TrainingRun(table.X.shape[0], preset, kept, tuple(table.report.problems))
    return TrainedModel(estimator, settings, metadata, run=run)


def _fit(table: Any, preset: str, n_jobs: Any, dask: Any, overrides: dict[str, Any]) -> Any:
    from rgbd_rbf.models.fitting import fit_table

    return fit_table(table, preset=preset, n_jobs=n_jobs, client=dask, **overrides)


@contextlib.contextmanager
def _naming(manifest: Any) -> Iterator[None]:
    """Name the manifest in what its rows cannot give (two samples of a class, ...)."""
    try:
        yield
    except TooFewSamplesError as err:
        raise err.renamed(_too_few_samples(_manifest_name(manifest), err)) from err
    except InputError as err:
        raise InputError(f"{_manifest_name(manifest)}: {err}") from err


def _too_few_samples(manifest: str, err: TooFewSamplesError) -> str:
    """Word the classifier's message in this call's terms (its parameters are not train's)."""
    if err.need == "width":
        return (
            f"{manifest}: class {err.label!r} has one distinct sample and no class trained "
            "with it has two, so eq. (5) cannot set its width: add samples of it (or fit "
            "RBFSetClassifier(sigma_single=<width>) on the signatures)"
        )
    return (
        f"{manifest}: coverage calibration needs at least 2 samples of each class; class "
        f"{err.label!r} has {err.count}: add samples of it, or train with preset='paper' "
        "(uncalibrated; with add=, train anew)"
    )


def _settings(
    base: TrainedModel | None, settings: FeatureSettings | None, preset: str | None
) -> FeatureSettings:
    """Return the signature settings trained on: the saved model's, or the given ones."""
    from rgbd_rbf.datasets import DEFAULT_SETTINGS
    from rgbd_rbf.models.fitting import preset_settings

    if base is not None:
        return base.settings
    chosen = DEFAULT_SETTINGS if settings is None else settings
    return preset_settings(preset or "robust", chosen)


def _overrides(
    preset: str, coverage: float | str | None, sigma_coef: float | None
) -> dict[str, Any]:
    """Return the parameters given over the preset's."""
    params: dict[str, Any] = {}
    if sigma_coef is not None:
        params["sigma_coef"] = sigma_coef
    if coverage == "none" and preset != "paper":
        raise InputError(
            f"--coverage none needs --preset paper: the {preset} preset's one distance "
            "threshold (its rejection of unknown objects) is calibrated on held-out groups"
        )
    if coverage is not None:
        params["coverage"] = None if coverage == "none" else coverage
    return params


def _base_model(
    add: Any,
    preset: str | None,
    coverage: float | str | None,
    sigma_coef: float | None,
    settings: FeatureSettings | None,
) -> TrainedModel | None:
    """Return the model ``add`` names, checked against what the call asks for (or None)."""
    if add is None:
        return None
    from rgbd_rbf.models.trained import TrainedModel

    base = add if isinstance(add, TrainedModel) else TrainedModel.load(add)
    base.require_settings(settings)
    name = base.path or "the model to add to"
    recorded = base.metadata.get("preset")
    if preset is not None and recorded is not None and preset != recorded:
        raise InputError(
            f"{name}: it was trained with the {recorded} preset and --add keeps its parameters; "
            f"preset {preset!r} cannot apply (leave --preset out; preset=None)"
        )
    if coverage is not None or sigma_coef is not None:
        raise InputError(
            f"{name}: --add keeps the model's parameters; --coverage and --sigma-coef "
            "cannot apply to the added classes"
        )
    return base


def _manifest_name(manifest: Any) -> str:
    """Return the manifest as a model records it: the path given, or a manifest's file."""
    path = getattr(manifest, "path", None)
    return str(path if path is not None else manifest)


@contextlib.contextmanager
def _dask(client: Any, n_jobs: int | None) -> Iterator[Any]:
    """Open (and close) a Dask client given as an address; pass any other through."""
    if not isinstance(client, str):
        yield client
        return
    from rgbd_rbf.models.parallel import dask_client

    workers = n_jobs if n_jobs is not None and n_jobs > 1 else None
    with dask_client(client, n_workers=workers) as opened:
        yield opened
