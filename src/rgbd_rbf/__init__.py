"""rgbd-rbf: recognise everyday objects in RGB-D captures with label sets.

The pipeline of Gholami Shahbandi & Lucidarme: depth-gap segmentation, a 12-number global
signature per region, and one Gaussian RBF network per class and feature group trained with
Bugmann's algorithm, answering with a *set* of 0 … K candidate labels.

The public names below are imported lazily, so ``import rgbd_rbf`` stays cheap on a robot.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf import RBFSetClassifier
>>> X = np.array([[0.0, 0.0], [0.1, 0.0], [5.0, 5.0], [5.1, 5.0]])
>>> clf = RBFSetClassifier().fit(X, ["cup", "cup", "box", "box"])
>>> clf.predict_set(np.array([[0.05, 0.0]])).tolist()
[[False, True]]
"""

from __future__ import annotations

import importlib
from typing import Any

from ._runtime.aliases import install as _install_aliases
from ._version import __version__

_install_aliases()  # the module paths of the previous release (one release)

# public name -> module that defines it
_PUBLIC = {
    "GaussianRBFNetwork": "rgbd_rbf.rbf",
    "RBFSetClassifier": "rgbd_rbf.classify",
    "save_model": "rgbd_rbf.models.persistence",
    "load_model": "rgbd_rbf.models.persistence",
    "load_predictor": "rgbd_rbf.models.persistence",
    "read_pcd": "rgbd_rbf.io",
    "read_frame": "rgbd_rbf.io",
    "read_rgbd": "rgbd_rbf.io",
    "Frame": "rgbd_rbf.io",
    "RGBDFrame": "rgbd_rbf.io",
    "CameraIntrinsics": "rgbd_rbf.io",
    "segment_points": "rgbd_rbf.segmentation",
    "compute_signature": "rgbd_rbf.features",
    "recognize": "rgbd_rbf.recognition.pipeline",
    "train": "rgbd_rbf.models.training",
    "TrainedModel": "rgbd_rbf.models.trained",
    "evaluate": "rgbd_rbf.evaluation.model_evaluation",
    "segment": "rgbd_rbf.recognition.pipeline",
}

__all__ = ["__version__", *sorted(_PUBLIC)]


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'rgbd_rbf' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


def __dir__() -> list[str]:
    return sorted(__all__)
