"""Gaussian RBF networks and Bugmann's training (paper §V) — plain maths on numpy arrays.

Examples
--------
>>> import numpy as np
>>> from rgbd_rbf.rbf import GaussianRBFNetwork, estimate_sigma
>>> X = np.array([[0.0, 0.0], [0.2, 0.0], [0.0, 0.2]])
>>> net = GaussianRBFNetwork(sigma=estimate_sigma(X)).fit(X)
>>> bool(net.predict(X).min() >= 0.5)
True
"""

from .network import GaussianRBFNetwork
from .sigma import SIGMA_RULES, estimate_sigma

__all__ = ["SIGMA_RULES", "GaussianRBFNetwork", "estimate_sigma"]
