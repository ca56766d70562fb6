"""The module paths of the previous release, kept importable for one release.

``import rgbd_rbf.pipeline`` still works and gives the module that now lives at
``rgbd_rbf.recognition.pipeline`` (the same module object, so patching either patches both),
with a `DeprecationWarning` naming the new path. A finder on `sys.meta_path` (installed by
``rgbd_rbf/__init__.py``) answers only for the old names in `MOVED`; every other import goes
past it untouched.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType

__all__ = ["MOVED", "install"]

#: old module path -> new module path
MOVED = {
    "rgbd_rbf._autocompile": "rgbd_rbf._runtime.autocompile",
    "rgbd_rbf._cachedir": "rgbd_rbf._runtime.cachedir",
    "rgbd_rbf._compiled": "rgbd_rbf._runtime.kernels",
    "rgbd_rbf._compiled_build": "rgbd_rbf._runtime.build",
    "rgbd_rbf._workers": "rgbd_rbf._runtime.workers",
    "rgbd_rbf._model_header": "rgbd_rbf.models._header",
    "rgbd_rbf.parallel": "rgbd_rbf.models.parallel",
    "rgbd_rbf.persistence": "rgbd_rbf.models.persistence",
    "rgbd_rbf._results": "rgbd_rbf.recognition._results",
    "rgbd_rbf._scratch": "rgbd_rbf.recognition._scratch",
    "rgbd_rbf._segment_options": "rgbd_rbf.recognition._segment_options",
    "rgbd_rbf._tracker": "rgbd_rbf.recognition._tracker",
    "rgbd_rbf.pipeline": "rgbd_rbf.recognition.pipeline",
    "rgbd_rbf.stream": "rgbd_rbf.recognition.stream",
    "rgbd_rbf.tracking": "rgbd_rbf.recognition.tracking",
    "rgbd_rbf.rotations": "rgbd_rbf.geometry.quaternions",
    "rgbd_rbf.segmentation.frame": "rgbd_rbf.segmentation.depth_gap_frame",
    "rgbd_rbf.datasets.regions": "rgbd_rbf.datasets.region_cells",
    "rgbd_rbf.plots.sweep": "rgbd_rbf.plots.sigma_sweep",
}


class _AliasLoader(importlib.abc.Loader):
    """Loads an old name as the module at its new path."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None  # a placeholder; exec_module puts the real module in its place

    def exec_module(self, module: ModuleType) -> None:
        old = module.__name__
        warnings.warn(
            f"{old} is deprecated and will be removed in the next release; "
            f"import {self.new} instead",
            DeprecationWarning,
            stacklevel=2,  # the importing line: warnings skips the import system's frames
        )
        # the import system returns whatever sys.modules holds under the name once this
        # returns: the real module, whose own spec stays untouched
        sys.modules[old] = importlib.import_module(self.new)


class _AliasFinder(importlib.abc.MetaPathFinder):
    """Finds the old names of `MOVED`, and nothing else."""

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None,
        target: ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        new = MOVED.get(fullname)
        if new is None:
            return None
        return importlib.machinery.ModuleSpec(fullname, _AliasLoader(new))


def install() -> None:
    """Put the finder on `sys.meta_path` once (a second call does nothing).

    Examples
    --------
    >>> install()
    >>> sum(isinstance(f, _AliasFinder) for f in sys.meta_path)
    1
    """
    if not any(isinstance(f, _AliasFinder) for f in sys.meta_path):
        sys.meta_path.append(_AliasFinder())
