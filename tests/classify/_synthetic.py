"""Synthetic signatures shared by the classify tests."""

import numpy as np


def signatures(n_per_class=30, n_classes=4, seed=0):
    """12-column synthetic signatures, one Gaussian cluster per class (paper-like scales)."""
    rng = np.random.default_rng(seed)
    means = rng.uniform(0, 300, size=(n_classes, 12))
    X = np.concatenate([m + rng.normal(size=(n_per_class, 12)) * 15 for m in means])
    y = np.repeat(
        np.array(["chair", "box", "ball", "fan", "plant", "cup"][:n_classes]), n_per_class
    )
    return X, y
