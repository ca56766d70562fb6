"""One Gaussian RBF network trained with Bugmann's algorithm (paper §V, eq. (1)–(4), Alg. 1)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from ._kernels import (
    log_network_outputs,
    nearest_center_distances,
    network_outputs,
    runs_outputs,
    train_numba,
)

__all__ = ["GaussianRBFNetwork", "evaluate_networks"]

# Elements of the (rows × nodes) activation block evaluated at once: 2**18 float64 = 2 MB.
_BLOCK_ELEMENTS = 2**18


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``value`` as a float if it is finite and > 0 (or ≥ 0); else raise InputError."""
    try:
        value = float(value)
    except (TypeError, ValueError) as err:
        raise InputError(f"{name} must be a real number; got {value!r}") from err
    ok = value >= 0.0 if allow_zero else value > 0.0
    if not (ok and math.isfinite(value)):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(f"{name} must be finite and {bound}; got {value!r}")
    return value


def _check_points(X: Any, n_dims: int | None = None) -> np.ndarray:
    """Return ``X`` as a C-contiguous finite ``(n, d)`` float64 array."""
    points = np.ascontiguousarray(X, dtype=np.float64)
    if points.ndim != 2:
        raise InputError(f"X must be a 2-D array (n_points, n_dims); got shape {points.shape}")
    if n_dims is not None and points.shape[1] != n_dims:
        raise InputError(
            f"X must have {n_dims} columns like the training points; got {points.shape[1]}"
        )
    if not np.isfinite(points).all():
        raise InputError("X contains NaN or infinity; remove or impute those rows first")
    return points


class GaussianRBFNetwork:
    """A single-output Gaussian RBF network trained with Bugmann's algorithm.

    The output is eq. (1), ``y(x) = sum_j w_j phi_j(x)``, with the isotropic Gaussians of
    eq. (2), ``phi_j(x) = exp(-||x - c_j||² / (2 sigma²))``, all sharing one ``sigma``. The
    paper writes (and its numbers refer to) this unnormalised output; ``normalized=True``
    gives Bugmann's normalised output ``sum(w phi) / sum(phi)`` (0 where every phi is 0).

    Training is Algorithm 1 with target output 1 on one class's points (no negative examples):
    for each epoch and each point, ``error = 1 - y(x)``; if ``|error| < tolerance`` nothing
    happens (we read the paper's "error < tolerance" as the absolute error, so an output
    overshooting 1 by more than the tolerance also corrects the weight); otherwise the nearest
    centre is moved toward the point, ``c = (1 - centre_mix) c + centre_mix x`` (eq. (3)), and
    its weight becomes ``w + learning_rate * error`` (eq. (4)) when that centre is closer than
    ``threshold * sigma``; else a node is recruited on the point with weight 1.

    Parameters
    ----------
    sigma : float
        Width of the Gaussians, in the units of the points (see `estimate_sigma`), > 0.
    normalized : bool, default False
        Normalised output instead of eq. (1).
    tolerance : float, default 0.15
        Errors with absolute value below this change nothing (Table III).
    epochs : int, default 5
        Passes over the training points (Table III).
    learning_rate : float, default 0.51
        Step of the output-weight update, eq. (4) (Table III).
    threshold : float, default 0.5
        A node is updated when its centre is closer than ``threshold * sigma`` (Table III).
    centre_mix : float, default 0.2
        Fraction of the way a centre moves toward the point, eq. (3) (the paper's 0.2).
    shuffle : bool, default False
        Show the points in a new random order each epoch instead of the given order.
    random_state : int, numpy Generator or None, default None
        Seed of the shuffling (only used with ``shuffle=True``).

    Attributes
    ----------
    centers_ : (n_nodes, n_dims) float64
        Centres of the Gaussians, in the units of the points.
    weights_ : (n_nodes,) float64
        Output weights (amplitudes) of the Gaussians.

    Notes
    -----
    Training costs ``O(epochs × n_points × n_nodes × n_dims)`` in a compiled loop; results
    depend only on the inputs (and the seed when shuffling).

    Examples
    --------
    >>> import numpy as np
    >>> net = GaussianRBFNetwork(sigma=1.0).fit(np.array([[0.0, 0.0]]))
    >>> net.centers_.tolist(), net.weights_.tolist()
    ([[0.0, 0.0]], [1.0])
    >>> float(net.predict(np.array([[0.0, 0.0]]))[0])
    1.0
    """

    def __init__(
        self,
        sigma: float,
        *,
        normalized: bool = False,
        tolerance: float = 0.15,
        epochs: int = 5,
        learning_rate: float = 0.51,
        threshold: float = 0.5,
        centre_mix: float = 0.2,
        shuffle: bool = False,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.sigma = _check_positive("sigma", sigma)
        self.normalized = bool(normalized)
        self.tolerance = _check_positive("tolerance", tolerance, allow_zero=True)
        if isinstance(epochs, bool) or int(epochs) != epochs or epochs < 1:
            raise InputError(f"epochs must be an integer >= 1; got {epochs!r}")
        self.epochs = int(epochs)
        self.learning_rate = _check_positive("learning_rate", learning_rate, allow_zero=True)
        self.threshold = _check_positive("threshold", threshold, allow_zero=True)
        self.centre_mix = _check_positive("centre_mix", centre_mix, allow_zero=True)
        if self.centre_mix > 1.0:
            raise InputError(f"centre_mix must lie in [0, 1]; got {centre_mix!r}")
        self.shuffle = bool(shuffle)
        self.random_state = random_state
        # The learned nodes: None until fit, partial_fit or from_nodes (read via centers_ and
        # weights_, which refuse an untrained network).
        self._centers: np.ndarray | None = None
        self._weights: np.ndarray | None = None

    @property
    def centers_(self) -> np.ndarray:
        """``(n_nodes, n_dims)`` float64: the centres (InputError before training)."""
        return self._nodes()[0]

    @centers_.setter
    def centers_(self, centers: np.ndarray) -> None:
        self._centers = centers

    @property
    def weights_(self) -> np.ndarray:
        """``(n_nodes,)`` float64: the output weights (InputError before training)."""
        return self._nodes()[1]

    @weights_.setter
    def weights_(self, weights: np.ndarray) -> None:
        self._weights = weights

    def _nodes(self) -> tuple[np.ndarray, np.ndarray]:
        if self._centers is None or self._weights is None:
            raise InputError("this GaussianRBFNetwork is not trained yet; call fit(X) first")
        return self._centers, self._weights

    def _order(self, n_points: int) -> np.ndarray:
        """Return the indices shown in each epoch, ``(epochs, n_points)`` int64."""
        if not self.shuffle:
            return np.tile(np.arange(n_points, dtype=np.int64), (self.epochs, 1))
        rng = np.random.default_rng(self.random_state)
        return np.stack([rng.permutation(n_points) for _ in range(self.epochs)]).astype(np.int64)

    def _kernel_args(self, X: np.ndarray, *, warm: bool = False) -> tuple[Any, ...]:
        """Arguments of the training kernels (numba and reference share them).

        ``warm`` starts from the current nodes instead of none.
        """
        if warm and self._centers is not None and self._weights is not None:
            centers0, weights0 = self._centers, self._weights
        else:
            centers0, weights0 = np.empty((0, X.shape[1])), np.empty(0)
        return (
            X,
            self._order(len(X)),
            self.sigma,
            self.tolerance,
            self.learning_rate,
            self.threshold * self.sigma,
            self.centre_mix,
            self.normalized,
            np.ascontiguousarray(centers0, dtype=np.float64),
            np.ascontiguousarray(weights0, dtype=np.float64),
        )

    def fit(self, X: Any) -> GaussianRBFNetwork:
        """Train on one class's points (target output 1), Algorithm 1, from no nodes.

        Parameters
        ----------
        X : (n_points, n_dims) array-like of float
            The class's training points, finite, at least one row.

        Returns
        -------
        self : GaussianRBFNetwork

        Examples
        --------
        >>> import numpy as np
        >>> net = GaussianRBFNetwork(sigma=0.5).fit(np.array([[0.0], [0.1], [3.0]]))
        >>> net.n_nodes
        2
        """
        X = _check_points(X)
        if len(X) == 0:
            raise InputError("X must hold at least one training point; got 0 rows")
        self.centers_, self.weights_ = train_numba(*self._kernel_args(X))
        return self

    def partial_fit(self, X: Any) -> GaussianRBFNetwork:
        """Continue Algorithm 1 on more points of the class, from the current nodes.

        ``sigma`` is kept. On an untrained network this is the same as `fit`.

        Parameters
        ----------
        X : (n_points, n_dims) array-like of float
            More training points of the class, same columns as before.

        Returns
        -------
        self : GaussianRBFNetwork

        Examples
        --------
        >>> import numpy as np
        >>> net = GaussianRBFNetwork(sigma=0.5).fit(np.array([[0.0]]))
        >>> net.partial_fit(np.array([[3.0]])).n_nodes
        2
        """
        n_dims = None if self._centers is None else self._centers.shape[1]
        X = _check_points(X, n_dims)
        if len(X) == 0:
            raise InputError("X must hold at least one training point; got 0 rows")
        self.centers_, self.weights_ = train_numba(*self._kernel_args(X, warm=True))
        return self

    @classmethod
    def from_nodes(
        cls, centers: Any, weights: Any, sigma: float, **params: Any
    ) -> GaussianRBFNetwork:
        """Build a trained network from its nodes (used when loading a saved model).

        Parameters
        ----------
        centers : (n_nodes, n_dims) array-like of float
        weights : (n_nodes,) array-like of float
        sigma : float
        **params
            The other constructor parameters.

        Returns
        -------
        GaussianRBFNetwork

        Examples
        --------
        >>> net = GaussianRBFNetwork.from_nodes([[0.0]], [2.0], sigma=1.0)
        >>> float(net.predict([[0.0]])[0])
        2.0
        """
        net = cls(sigma, **params)
        centers = np.array(centers, dtype=np.float64, ndmin=2)
        weights = np.array(weights, dtype=np.float64).ravel()
        if len(centers) != len(weights):
            raise InputError(
                f"centers and weights must describe the same nodes; got {len(centers)} "
                f"centres and {len(weights)} weights"
            )
        net.centers_, net.weights_ = centers, weights
        return net

    @property
    def n_nodes(self) -> int:
        """Number of hidden nodes (Gaussians) of the trained network."""
        return len(self._fitted_weights())

    def _fitted_weights(self) -> np.ndarray:
        return self._nodes()[1]

    def predict(self, X: Any) -> np.ndarray:
        """Network output at each point, eq. (1) (or the normalised output).

        Parameters
        ----------
        X : (n_points, n_dims) array-like of float

        Returns
        -------
        (n_points,) float64
            Analog outputs; the paper thresholds them at 0.5.

        Examples
        --------
        >>> import numpy as np
        >>> net = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=1.0)
        >>> np.round(net.predict([[0.0], [1.0]]), 4).tolist()
        [1.0, 0.6065]
        """
        self._fitted_weights()
        return self._evaluate(_check_points(X, self.centers_.shape[1]))

    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        """Evaluate the outputs at checked points ``(n, d)`` float64, in bounded-memory blocks."""
        out = np.zeros(len(X))
        if self.n_nodes == 0:
            return out
        rows = max(1, _BLOCK_ELEMENTS // self.n_nodes)
        for start in range(0, len(X), rows):
            block = np.ascontiguousarray(X[start : start + rows])
            out[start : start + rows] = network_outputs(
                block, self.centers_, self.weights_, self.sigma, self.normalized
            )
        return out

    def distance(self, X: Any, kind: str = "soft") -> np.ndarray:
        """Distance-like score of each point to the network (units of the points, ≥ 0).

        ``kind="soft"``: ``sigma * sqrt(max(0, -2 ln y(x)))``, the distance at which a lone
        unit-weight Gaussian would give the network's output ``y(x)`` (eq. (1) inverted;
        0 wherever ``y(x) >= 1``), computed by log-sum-exp so that it does not saturate far
        from the nodes. ``kind="centre"``: Euclidean distance to the nearest centre.

        Parameters
        ----------
        X : (n_points, n_dims) array-like of float
        kind : {"soft", "centre"}, default "soft"

        Returns
        -------
        (n_points,) float64
            ``inf`` where the soft output is not positive, or for a network without nodes.

        Examples
        --------
        >>> net = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=1.0)
        >>> net.distance([[2.0]]).tolist(), net.distance([[2.0]], kind="centre").tolist()
        ([2.0], [2.0])
        """
        self._fitted_weights()
        X = _check_points(X, self.centers_.shape[1])
        if kind not in ("soft", "centre"):
            raise InputError(f"kind must be 'soft' or 'centre'; got {kind!r}")
        if self.n_nodes == 0:
            return np.full(len(X), np.inf)
        if kind == "centre":
            return nearest_center_distances(X, self.centers_)
        log_y = self.log_predict(X)
        with np.errstate(invalid="ignore"):
            return np.asarray(self.sigma * np.sqrt(np.maximum(0.0, -2.0 * log_y)))

    def log_predict(self, X: Any) -> np.ndarray:
        """Natural log of the output, eq. (1), by log-sum-exp (finite far from the nodes).

        Only nodes of positive weight count (Algorithm 1 can push a weight below 0 where
        outputs overshoot 1; such a node would make the output, and its log, undefined far
        from the class); with every weight positive this is exactly ``ln y(x)``.

        Parameters
        ----------
        X : (n_points, n_dims) array-like of float

        Returns
        -------
        (n_points,) float64
            ``-inf`` if the network has no node of positive weight.

        Examples
        --------
        >>> net = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=1.0)
        >>> net.log_predict([[100.0]]).tolist()  # exp(-5000) underflows; its log does not
        [-5000.0]
        """
        self._fitted_weights()
        X = _check_points(X, self.centers_.shape[1])
        if self.n_nodes == 0:
            return np.full(len(X), -np.inf)
        return log_network_outputs(X, self.centers_, self.weights_, self.sigma)


def evaluate_networks(X: np.ndarray, networks: Sequence[GaussianRBFNetwork]) -> np.ndarray:
    """Evaluate several trained networks at the same checked points: ``(n, K)`` float64.

    Column ``k`` is bit for bit ``networks[k].predict(X)``: each network's nodes are
    evaluated with the same operations in the same order, but all networks go through two
    compiled calls and one exponential together (one call pair per network was most of the
    cost of classifying a frame's few regions), in bounded-memory blocks of rows.

    Parameters
    ----------
    X : (n, d) float64, finite
    networks : sequence of K trained networks of dimension d

    Returns
    -------
    (n, K) float64

    Examples
    --------
    >>> a = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=1.0)
    >>> b = GaussianRBFNetwork.from_nodes([[1.0], [2.0]], [0.5, 0.5], sigma=0.5)
    >>> X = np.array([[0.0], [1.5]])
    >>> out = evaluate_networks(X, [a, b])
    >>> bool((out[:, 0] == a.predict(X)).all() and (out[:, 1] == b.predict(X)).all())
    True
    """
    nodes = [net._nodes() for net in networks]
    counts = [len(weights) for _, weights in nodes]
    starts = np.zeros(len(nodes) + 1, dtype=np.int64)
    np.cumsum(counts, out=starts[1:])
    d = X.shape[1]
    centers = np.concatenate([np.reshape(c, (-1, d)) for c, _ in nodes] or [np.empty((0, d))])
    centers = np.ascontiguousarray(centers, dtype=np.float64)
    weights = np.ascontiguousarray(
        np.concatenate([w for _, w in nodes] or [np.empty(0)]), dtype=np.float64
    )
    two_s2 = np.array([2.0 * net.sigma * net.sigma for net in networks], dtype=np.float64)
    normalized = np.array([net.normalized for net in networks], dtype=bool)
    out = np.empty((len(X), len(nodes)))
    rows = max(1, _BLOCK_ELEMENTS // max(int(starts[-1]), 1))
    for start in range(0, len(X), rows):
        block = np.ascontiguousarray(X[start : start + rows], dtype=np.float64)
        out[start : start + rows] = runs_outputs(
            block, centers, starts, weights, two_s2, normalized
        )
    return out
