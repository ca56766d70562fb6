"""Synthetic signatures for timing: Gaussian clusters with the scales of the paper's features.

Speed benchmarks need a classifier of a real model's size without real captures: one
Gaussian cluster per class in the 12 signature columns (the four 3-column groups of
:data:`rgbd_rbf.features.SIGNATURE_NAMES`), with class centres drawn in the ranges the paper's
Table II reports (sizes in mm, hue in degrees, saturation and value in [0, 1]). Such clusters
say nothing about accuracy on real captures; they give a model with as many classes, samples
and RBF nodes as a real one, which is what its cost depends on.

Examples
--------
>>> from rgbd_rbf.datasets import PAPER_TRAINING_COUNTS, synthetic_clusters
>>> X, y = synthetic_clusters(PAPER_TRAINING_COUNTS, seed=0)
>>> X.shape, int(y.max()) + 1
((561, 12), 10)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from rgbd_rbf.errors import InputError

__all__ = ["PAPER_TRAINING_COUNTS", "synthetic_clusters"]

#: training objects per class in the paper's Table I (black chair, wheeled chair, yellow chair,
#: white box, blue box, orange cylinder, green cylinder, fan, red ball, plant): 561 in all
PAPER_TRAINING_COUNTS: tuple[int, ...] = (31, 116, 86, 65, 39, 50, 42, 50, 39, 43)

# the range of the class centres, per signature column: PCA box size (mm), variance of mass,
# mean colour (hue in degrees, saturation, value) and its variance, as in the paper's Table II
_CENTRE_LOW = np.array([50, 50, 20, 5, 2, 1, 0, 0.1, 0.1, 5, 0.01, 0.01], dtype=np.float64)
_CENTRE_HIGH = np.array([600, 500, 400, 150, 80, 40, 360, 0.9, 0.9, 60, 0.1, 0.1], np.float64)
#: each cluster's standard deviation per column is the column's centre range over this
_SPREAD_DIVISOR = 15.0


def _check_counts(counts: Sequence[int]) -> list[int]:
    """Return the per-class sample counts as a list of positive ints (InputError otherwise)."""
    if not counts or not all(isinstance(c, int | np.integer) and c >= 1 for c in counts):
        raise InputError(
            "synthetic_clusters: counts must hold one positive whole number of samples per "
            f"class; got {list(counts)!r}"
        )
    return [int(c) for c in counts]


def synthetic_clusters(
    counts: Sequence[int] = PAPER_TRAINING_COUNTS, *, seed: int = 0
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Draw one Gaussian cluster of synthetic signatures per class.

    Parameters
    ----------
    counts : sequence of int
        Samples per class (class ``k`` gets ``counts[k]``); the default is the paper's
        Table I training column, :data:`PAPER_TRAINING_COUNTS`.
    seed : int
        Seed of the generator. The class centres depend only on ``seed`` and the number of
        classes, so two calls with the same seed and as many classes draw samples of the same
        classes (a training set and a query set, say) whatever their counts.

    Returns
    -------
    X : (sum(counts), 12) float64
        Signatures in the columns of :data:`rgbd_rbf.features.SIGNATURE_NAMES`, class by class.
    y : (sum(counts),) int64
        Class index of each row, ``0 .. len(counts) - 1``.

    Raises
    ------
    rgbd_rbf.errors.InputError
        When ``counts`` is empty or holds a count that is not a positive whole number.

    Examples
    --------
    >>> X, y = synthetic_clusters([3, 2], seed=1)
    >>> X.shape, y.tolist()
    ((5, 12), [0, 0, 0, 1, 1])
    """
    counts = _check_counts(counts)
    rng = np.random.default_rng(seed)
    spread = (_CENTRE_HIGH - _CENTRE_LOW) / _SPREAD_DIVISOR
    means = rng.uniform(_CENTRE_LOW, _CENTRE_HIGH, size=(len(counts), len(_CENTRE_LOW)))
    X = np.concatenate(
        [m + rng.normal(size=(c, len(m))) * spread for m, c in zip(means, counts, strict=True)]
    )
    y = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
    return X, y
