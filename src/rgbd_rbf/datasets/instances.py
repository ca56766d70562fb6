"""Physical objects where the captures do not name them: views grouped by their box sides.

The mOSD captures name every object-in-frame on its own (``box#2`` of frame ``learn12``), with
no instance id across frames, and their scenes reuse the same boxes and cylinders. A box's
PCA-aligned sides hardly change with its pose, so the views of one physical box lie together
in the size columns: :func:`pseudo_instances` clusters a class's views there.

:func:`instance_calibration_groups` uses them where :func:`~rgbd_rbf.datasets.calibration_groups`
can only hold out one view at a time (a scene frame): the class's scene views are grouped by
pseudo-instance instead, so a held-out calibration group is a physical object the fit has not
seen, as a new capture's boxes are.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from rgbd_rbf.datasets.splits import calibration_groups
from rgbd_rbf.errors import InputError

__all__ = [
    "INSTANCE_CLUSTERS",
    "SIZE_COLUMNS",
    "instance_calibration_groups",
    "pseudo_instances",
]

INSTANCE_CLUSTERS = 3
"""Pseudo-instances per class (k of the k-means on the box sides)."""

SIZE_COLUMNS = (0, 1, 2)
"""The signature's PCA-aligned box sides (metres)."""


def pseudo_instances(
    X: np.ndarray, k: int = INSTANCE_CLUSTERS, random_state: int = 0
) -> np.ndarray:
    """Return ``(n,)`` int cluster ids: views grouped by the log of their box sides.

    k-means (scikit-learn, 10 starts, fixed seed) on ``log`` of the signature's
    `SIZE_COLUMNS`, each standardised over the rows given: views of one physical object
    (whatever its pose) share a cluster. Fewer than ``2 k`` rows: one cluster.

    Parameters
    ----------
    X : (n, F) float
        Signatures (the size columns in metres, positive).
    k : int
        Clusters.
    random_state : int

    Examples
    --------
    >>> small = np.tile([0.10, 0.05, 0.02], (4, 1))
    >>> large = np.tile([0.40, 0.20, 0.10], (4, 1))
    >>> ids = pseudo_instances(np.r_[small, large], k=2)
    >>> len(set(ids[:4])), len(set(ids[4:])), bool(ids[0] != ids[4])
    (1, 1, True)
    """
    from sklearn.cluster import KMeans

    X = np.asarray(X, dtype=np.float64)
    if len(X) < 2 * k:
        return np.zeros(len(X), dtype=np.int64)
    Z = np.log(np.maximum(X[:, list(SIZE_COLUMNS)], 1e-6))
    Z = (Z - Z.mean(axis=0)) / np.maximum(Z.std(axis=0), 1e-12)
    ids = KMeans(n_clusters=k, n_init=10, random_state=random_state).fit_predict(Z)
    return np.asarray(ids, dtype=np.int64)


def instance_calibration_groups(
    objects: Sequence[Hashable] | np.ndarray,
    views: Sequence[Hashable] | np.ndarray,
    labels: Sequence[Hashable] | np.ndarray,
    X: np.ndarray,
    *,
    k: int = INSTANCE_CLUSTERS,
    block: int = 20,
) -> np.ndarray:
    """Calibration groups in which a scene's views of one physical object stay together.

    :func:`~rgbd_rbf.datasets.calibration_groups`, except for the rows it can only group by
    their own view (scene frames, such as mOSD's): those of each class are grouped by
    :func:`pseudo_instances` of their signatures (``"<label>:instance<j>"``). Turntable
    videos and sweep frame blocks keep their groups.

    Parameters
    ----------
    objects, views, labels : (n,) sequences
        The ``object``, ``view`` and label columns of a feature table.
    X : (n, F) float
        The signatures (box sides first, metres).
    k : int, default INSTANCE_CLUSTERS
        Pseudo-instances per class.
    block : int, default 20
        As `calibration_groups`.

    Returns
    -------
    (n,) str array

    Examples
    --------
    Two boxes seen in four frames each, and one turntable apple:

    >>> X = np.r_[np.tile([0.3, 0.2, 0.1], (4, 1)), np.tile([0.1, 0.05, 0.02], (4, 1)),
    ...           [[0.08, 0.08, 0.07]]]
    >>> views = [f"learn{i}" for i in range(8)] + ["1_5"]
    >>> groups = instance_calibration_groups(["box#1"] * 8 + ["apple_1"], views,
    ...                                      ["box"] * 8 + ["apple"], X, k=2)
    >>> len(set(groups[:4])), len(set(groups[4:8])), bool(groups[0] != groups[4]), str(groups[8])
    (1, 1, True, 'apple_1:1:0')
    """
    views_str = np.asarray(views).astype(str)
    labels_str = np.asarray(labels).astype(str)
    X = np.asarray(X, dtype=np.float64)
    if not (len(views_str) == len(labels_str) == len(X)):
        raise InputError(
            f"views, labels and X must have the same length; got {len(views_str)}, "
            f"{len(labels_str)} and {len(X)}"
        )
    groups = calibration_groups(objects, views, block=block).astype(object)
    alone = groups == views_str  # grouped by their own view: no object id across frames
    for label in np.unique(labels_str[alone]):
        rows = np.flatnonzero(alone & (labels_str == label))
        ids = pseudo_instances(X[rows], k)
        groups[rows] = [f"{label}:instance{j}" for j in ids]
    return np.asarray(groups, dtype=str)
