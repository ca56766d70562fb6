"""Shape features of one region (paper §IV): variance of mass and the principal-axes box.

These are the plain, one-region reference versions; :mod:`rgbd_rbf.features._grouped` computes
the same numbers for many regions at once and is tested equal to them.

Covariances are **population** covariances (divide by N, ``ddof=0``): the region is the whole
object as seen, not a sample of it, and a one-point region then has variance 0 instead of NaN.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mass_variances", "pca_box_extents", "principal_axes"]


def principal_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PCA of positions: eigenvalues (descending) and eigenvectors of the population covariance.

    Parameters
    ----------
    points : (N, 3) float
        Finite positions, N ≥ 1 (not checked here; see ``compute_signature``).

    Returns
    -------
    variances : (3,) float64
        Eigenvalues, descending, clipped at 0 (rounding can make a null one slightly negative);
        units of ``points`` squared.
    axes : (3, 3) float64
        Unit eigenvectors as **columns**, in the order of ``variances``.

    Examples
    --------
    >>> import numpy as np
    >>> variances, axes = principal_axes(np.array([[0.0, 0, 0], [0, 2, 0]]))
    >>> variances.tolist(), np.abs(axes[:, 0]).tolist()
    ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    """
    _, _, variances, axes = centred_axes(points)
    return variances, axes


def centred_axes(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`principal_axes` with what it computes on the way: ``(mean, centred, variances, axes)``.

    ``mean`` is ``(3,)`` and ``centred`` ``(N, 3)`` (the points minus their mean), so that a
    caller which needs them too (`rgbd_rbf.features.oriented_box`) does not compute them again.

    Examples
    --------
    >>> import numpy as np
    >>> mean, centred, variances, _ = centred_axes(np.array([[0.0, 0, 0], [0, 2, 0]]))
    >>> mean.tolist(), centred[1].tolist(), variances.tolist()
    ([0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    """
    mean = points.mean(axis=0)
    centred = points - mean
    cov = centred.T @ centred / len(points)
    eigval, eigvec = np.linalg.eigh(cov)
    return mean, centred, np.clip(eigval[::-1], 0.0, None), eigvec[:, ::-1]


def mass_variances(points: np.ndarray) -> np.ndarray:
    """Variance of mass (paper §IV ii): PCA eigenvalues of the positions, descending.

    Parameters
    ----------
    points : (N, 3) float
        Finite positions.

    Returns
    -------
    (3,) float64
        Population variances along the principal axes, units of ``points`` squared.

    Examples
    --------
    >>> import numpy as np
    >>> mass_variances(np.array([[0.0, 0, 0], [0, 0, 2]])).tolist()
    [1.0, 0.0, 0.0]
    """
    return principal_axes(points)[0]


def pca_box_extents(points: np.ndarray) -> np.ndarray:
    """Size (paper §IV i): extents of the box aligned with the region's principal axes.

    The centred points are projected on the PCA eigenvectors; each extent is max − min along one
    axis. The paper calls it the smallest bounding box; it is the smallest box *with these
    axes* (the minimum-volume box of any orientation can differ for odd shapes). Sorted
    descending, so that the order does not depend on which eigenvalue is larger.

    Parameters
    ----------
    points : (N, 3) float
        Finite positions.

    Returns
    -------
    (3,) float64
        Extents, descending, units of ``points``.

    Examples
    --------
    >>> import numpy as np
    >>> corners = np.array([[x, y, z] for x in (0, 3.0) for y in (0, 2.0) for z in (0, 1.0)])
    >>> pca_box_extents(corners).round(12).tolist()
    [3.0, 2.0, 1.0]
    """
    _, axes = principal_axes(points)
    projected = (points - points.mean(axis=0)) @ axes
    return np.sort(projected.max(axis=0) - projected.min(axis=0))[::-1]
