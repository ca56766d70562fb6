"""Trained models: files without pickle, and training spread over processes or a cluster.

- `persistence`: ``save_model(clf, path)`` / ``load_model(path)`` (an ``.npz`` of arrays and
  a JSON header, never unpickled); ``load_predictor`` reads the same file into the small
  predict-only `~rgbd_rbf.classify.SetPredictor` (no scikit-learn import);
  ``read_model_metadata`` reads the header alone.
- `training`: ``train(manifest)`` → a `TrainedModel` (`trained`): the estimator with the
  signature settings it was trained on, ``save(path)`` / ``TrainedModel.load(path)``;
  `fitting`: ``fit_table(table, preset=...)``, the one way a preset is fitted.
- `parallel`: ``fit_parallel`` trains the classes on joblib workers or a Dask client (the
  same model as a serial fit), ``merge_class_models`` joins models of disjoint classes.

The names below are imported on first use, so reading a model does not import training.

Examples
--------
>>> import numpy as np, tempfile, os
>>> from rgbd_rbf.classify import RBFSetClassifier
>>> from rgbd_rbf.models import load_predictor, save_model
>>> clf = RBFSetClassifier().fit(np.array([[0.0, 0.0], [5.0, 5.0]]), ["cup", "box"])
>>> path = os.path.join(tempfile.mkdtemp(), "model.npz")
>>> _ = save_model(clf, path)
>>> load_predictor(path).classes_.tolist()
['box', 'cup']
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below are imported on first use (``__getattr__``)
    from .fitting import add_to_model, fit_table, preset_parameters
    from .parallel import coupled_options, dask_client, fit_parallel, merge_class_models
    from .persistence import (
        FORMAT_NAME,
        FORMAT_VERSION,
        load_model,
        load_model_and_metadata,
        load_predictor,
        load_predictor_and_metadata,
        read_model_metadata,
        save_model,
    )
    from .trained import TrainedModel, model_settings
    from .training import train

# public name -> the submodule defining it
_EXPORTS = {
    "TrainedModel": "trained",
    "model_settings": "trained",
    "train": "training",
    "add_to_model": "fitting",
    "fit_table": "fitting",
    "preset_parameters": "fitting",
    "FORMAT_NAME": "persistence",
    "FORMAT_VERSION": "persistence",
    "load_model": "persistence",
    "load_model_and_metadata": "persistence",
    "load_predictor": "persistence",
    "load_predictor_and_metadata": "persistence",
    "read_model_metadata": "persistence",
    "save_model": "persistence",
    "coupled_options": "parallel",
    "dask_client": "parallel",
    "fit_parallel": "parallel",
    "merge_class_models": "parallel",
}

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "TrainedModel",
    "add_to_model",
    "coupled_options",
    "dask_client",
    "fit_parallel",
    "fit_table",
    "load_model",
    "load_model_and_metadata",
    "load_predictor",
    "load_predictor_and_metadata",
    "merge_class_models",
    "model_settings",
    "preset_parameters",
    "read_model_metadata",
    "save_model",
    "train",
]


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
