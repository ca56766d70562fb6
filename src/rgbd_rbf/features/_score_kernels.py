"""The background score's tree walks in one compiled pass (private; see `score`).

`rgbd_rbf.features.score.BackgroundScore._leaves` walks every row through every tree with
numpy gathers, one depth level per step; :func:`tree_leaves` walks each row down each tree
on its own and reaches the same leaves (the same ``<=`` comparisons of the same float64
values: no arithmetic, so no rounding to agree on). The gathers' setup and steps cost a
frame a few tenths of a millisecond for a few dozen regions.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf._runtime.kernels import kernel

__all__ = ["compiled_leaves", "tree_leaves"]


@kernel(
    "const f8[:, ::1], const i8[:, ::1], const i8[:, ::1], const i8[:, ::1], const f8[:, ::1], "
    "i8[:, ::1]"
)
def tree_leaves(  # pragma: no cover - compiled
    Z: NDArray[np.float64],
    left: NDArray[np.int64],
    right: NDArray[np.int64],
    feature: NDArray[np.int64],
    split: NDArray[np.float64],
    out: NDArray[np.int64],
) -> bool:
    """``out`` (N, T) ← the flat leaf ``t × M + node`` each row of ``Z`` (N, F) reaches in tree t.

    The trees are ``(T, M)`` node arrays (a node with a negative left child is a leaf; a row
    goes left when its column is ``<=`` the split, so NaN goes right), at most M steps per
    walk as `BackgroundScore._leaves` takes. Returns False, ``out`` unfinished, when a walk
    meets an inner node whose children leave its tree or whose column is not one of Z's
    (numpy's flat gathers would read elsewhere there: the caller walks with them instead).
    """
    n, width = Z.shape
    trees, m = left.shape
    if m == 0:
        return False
    for r in range(n):
        for t in range(trees):
            node = 0
            for _ in range(m):
                child = left[t, node]
                if child < 0:
                    break
                col, other = feature[t, node], right[t, node]
                if child >= m or other < 0 or other >= m or col < 0 or col >= width:
                    return False
                node = child if Z[r, col] <= split[t, node] else other
            out[r, t] = t * m + node
    return True


def compiled_leaves(
    Z: np.ndarray, left: np.ndarray, right: np.ndarray, feature: np.ndarray, split: np.ndarray
) -> NDArray[np.int64] | None:
    """`tree_leaves` of C-contiguous int64/float64 trees, or None (then walk with numpy).

    Trees of other types or layouts (a score built by hand) are left to the numpy walk
    rather than converted per call, and so are trees `tree_leaves` cannot walk.

    Examples
    --------
    >>> stump = [np.array([[1, -1, -1]]), np.array([[2, -1, -1]]), np.array([[0, -2, -2]])]
    >>> compiled_leaves(np.array([[1.0], [3.0]]), *stump, np.array([[2.0, 0, 0]])).tolist()
    [[1], [2]]
    """
    arrays = (Z, left, right, feature, split)
    kinds = (np.float64, np.int64, np.int64, np.int64, np.float64)
    if any(a.dtype != k or not a.flags.c_contiguous for a, k in zip(arrays, kinds, strict=True)):
        return None
    # the kernel reads without bounds checks: every node array of the trees' one shape
    if Z.ndim != 2 or left.ndim != 2 or any(a.shape != left.shape for a in arrays[2:]):
        return None
    out = np.empty((Z.shape[0], left.shape[0]), dtype=np.int64)
    return out if tree_leaves(Z, left, right, feature, split, out) else None
