"""Feature transforms in front of the networks: log of the shape columns and scalings.

None of these is in the paper (which feeds raw millimetres and degrees to the networks);
each is opt-in through a parameter of `RBFSetClassifier`.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError

__all__ = [
    "LOG_FLOOR",
    "apply_log",
    "class_scaling",
    "log_columns",
    "positive_columns",
    "skew_reducing_columns",
    "standard_scaling",
]

# Values below this are clipped before the log: a variance of exactly 0 (a flat object)
# would otherwise give -inf. Far below any real size (m) or variance of mass (m²).
LOG_FLOOR = 1e-12
# Group names whose columns each ``shape_transform`` takes the log of: ``"log"`` the
# signature's size and variance-of-mass blocks (positive, spread over decades),
# ``"log-var"`` the colour-variance block too (positive variances, also over decades).
LOG_GROUPS = {"log": ("size", "mass"), "log-var": ("size", "mass", "colour_var")}


def log_columns(groups: list[np.ndarray], names: list[str], kind: str = "log") -> np.ndarray:
    """Return the column indices of the groups ``shape_transform=kind`` logs, ``(m,)`` int64.

    Raises
    ------
    InputError
        If no group has one of those names.

    Examples
    --------
    >>> log_columns([np.array([0, 1]), np.array([2])], ["size", "colour"]).tolist()
    [0, 1]
    >>> log_columns([np.array([0]), np.array([1])], ["size", "colour_var"], "log-var").tolist()
    [0, 1]
    """
    wanted = LOG_GROUPS[kind]
    chosen = [cols for cols, name in zip(groups, names, strict=True) if name in wanted]
    if not chosen:
        raise InputError(
            f"shape_transform={kind!r} takes the log of the groups named {list(wanted)}; "
            f"the groups are {names}: use the 12-column signature with groups='auto', name "
            "groups that way in a dict, or pass shape_transform='log-positive' or None"
        )
    return np.concatenate(chosen)


def positive_columns(X: np.ndarray) -> np.ndarray:
    """Columns whose every value is > 0 (``shape_transform="log-positive"``), ``(m,)`` int64.

    Fitted on the first fit's samples and stored in the model: a positive column spread
    over decades (a size, a variance) is compared on a log scale, a signed one (a colour
    coordinate) as it is.

    Examples
    --------
    >>> positive_columns(np.array([[1.0, -1.0, 0.5], [2.0, 3.0, 0.1]])).tolist()
    [0, 2]
    """
    return np.flatnonzero((X > 0.0).all(axis=0)).astype(np.int64)


def skew_reducing_columns(X: np.ndarray) -> np.ndarray:
    """Positive columns whose log is less skewed than the column (``"log-skew"``), ``(m,)``.

    A per-column choice fitted on the first fit's samples and stored in the model: a
    column all > 0 is logged when the absolute sample skewness of ``ln x`` is smaller than
    that of ``x`` (a size or variance spread over decades becomes symmetric on a log scale;
    a positive column already symmetric, such as a mean brightness, stays as it is).

    Examples
    --------
    >>> X = np.array([[1.0, 0.2, -1.0], [10.0, 0.5, 1.0], [100.0, 0.8, 2.0], [1000.0, 0.9, 3.0]])
    >>> skew_reducing_columns(X).tolist()
    [0]
    """
    positive = positive_columns(X)
    raw, logged = _skewness(X[:, positive]), _skewness(np.log(X[:, positive]))
    out: np.ndarray = positive[np.abs(logged) < np.abs(raw)]
    return out


def _skewness(X: np.ndarray) -> np.ndarray:
    """Sample skewness of each column (0 for a constant column)."""
    centred = X - X.mean(axis=0)
    spread = np.sqrt((centred**2).mean(axis=0))
    safe = np.where(spread > 0.0, spread, 1.0)
    out: np.ndarray = np.where(spread > 0.0, (centred**3).mean(axis=0) / safe**3, 0.0)
    return out


def apply_log(X: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """Return a copy of ``X`` with ``ln(max(x, LOG_FLOOR))`` in ``columns``.

    Examples
    --------
    >>> apply_log(np.array([[1.0, 0.0]]), np.array([0, 1])).tolist()
    [[0.0, -27.631021115928547]]
    """
    out: np.ndarray = X.copy()
    out[:, columns] = np.log(np.maximum(X[:, columns], LOG_FLOOR))
    return out


def standard_scaling(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-column mean and standard deviation of ``X`` (a constant column gets scale 1).

    Examples
    --------
    >>> shift, scale = standard_scaling(np.array([[0.0, 5.0], [2.0, 5.0]]))
    >>> shift.tolist(), scale.tolist()
    ([1.0, 5.0], [1.0, 1.0])
    """
    shift = X.mean(axis=0)
    scale = X.std(axis=0)
    return shift, np.where(scale > 0.0, scale, 1.0)


def class_scaling(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-column mean and spread of one class's points: per-axis widths of its Gaussians.

    Dividing a class's coordinates by its own standard deviation per column before an
    isotropic network is the same as giving that class's Gaussians a diagonal covariance
    ``diag(scale² sigma²)``: the per-axis widths the paper proposes as future work (§VII).
    """
    return standard_scaling(points)
