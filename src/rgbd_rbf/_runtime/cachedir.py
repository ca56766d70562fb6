"""The user's cache folder, shared by the feature cache and the compiled kernels.

Its own module because the kernels look it up while the package is still being imported:
it imports nothing of ours and nothing heavy.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["cache_root"]


def cache_root() -> Path:
    """Return the cache folder: ``$RGBD_RBF_CACHE``, else ``$XDG_CACHE_HOME/rgbd-rbf``.

    Without either variable it is ``~/.cache/rgbd-rbf``.

    Examples
    --------
    >>> saved = os.environ.get("RGBD_RBF_CACHE")
    >>> os.environ["RGBD_RBF_CACHE"] = "~/robot-cache"
    >>> cache_root() == Path.home() / "robot-cache"
    True
    >>> if saved is None: del os.environ["RGBD_RBF_CACHE"]
    ... else: os.environ["RGBD_RBF_CACHE"] = saved
    """
    if os.environ.get("RGBD_RBF_CACHE"):
        return Path(os.environ["RGBD_RBF_CACHE"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "rgbd-rbf"
