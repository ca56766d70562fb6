"""Exemplar subsets and nearest-exemplar distances, the kernel against a slow reference."""

from __future__ import annotations

import math

import numpy as np

from rgbd_rbf.rbf.exemplars import (
    column_groups,
    farthest_point_subset,
    nearest_exemplar_distances,
)


def _reference(X: np.ndarray, exemplars: list[np.ndarray], groups: list[list[int]]) -> np.ndarray:
    """The obvious triple loop: per object, per class, per exemplar, summed group norms."""
    out = np.full((len(X), len(exemplars)), np.inf)
    for i, x in enumerate(X):
        for k, E in enumerate(exemplars):
            for e in E:
                d = sum(float(np.linalg.norm(x[g] - e[g])) for g in groups)
                out[i, k] = min(out[i, k], d)
    return out


def test_kernel_matches_the_reference() -> None:
    rng = np.random.default_rng(3)
    groups = [[0, 1, 2], [3, 4], [5]]
    X = rng.normal(size=(40, 6))
    exemplars = [rng.normal(size=(m, 6)) for m in (1, 7, 30)]
    got = nearest_exemplar_distances(X, exemplars, column_groups([np.array(g) for g in groups], 6))
    np.testing.assert_allclose(got, _reference(X, exemplars, groups), rtol=1e-12, atol=0)


def _same_order_reference(X: np.ndarray, exemplars: list[np.ndarray], group: np.ndarray):
    """The triple loop in the kernel's order of operations: columns sorted by group, each
    group's squares summed in column order, the group norms summed in group order."""
    columns = np.argsort(group, kind="stable")
    out = np.full((len(X), len(exemplars)), np.inf)
    for i, x in enumerate(X[:, columns].tolist()):
        for k, E in enumerate(exemplars):
            for e in E[:, columns].tolist():
                total, acc, previous = 0.0, 0.0, group[columns[0]]
                for c, (a, b) in zip(columns, zip(x, e, strict=True), strict=True):
                    if group[c] != previous:
                        total, acc, previous = total + math.sqrt(acc), 0.0, group[c]
                    acc += (a - b) * (a - b)
                total += math.sqrt(acc)
                out[i, k] = min(out[i, k], total)
    return out


def test_kernel_gives_the_reference_bits() -> None:
    # the kernel vectorises over the exemplars without fastmath: each distance is summed in
    # the reference's order, so the values are equal bit for bit, not merely close
    rng = np.random.default_rng(7)
    group = np.array([2, 0, 0, 1, 2, 0, 3])  # columns out of group order, a 1-column group
    X = np.r_[rng.normal(size=(60, 7)), rng.normal(size=(5, 7)) * 1e6]
    exemplars = [rng.normal(size=(m, 7)) for m in (1, 13, 64, 0, 40)]
    exemplars[2][:5] = X[:5]  # objects exactly on an exemplar: distance 0
    got = nearest_exemplar_distances(X, exemplars, group)
    assert got.tobytes() == _same_order_reference(X, exemplars, group).tobytes()
    assert (got[:5, 2] == 0.0).all() and np.isinf(got[:, 3]).all()


def test_a_class_without_exemplars_is_infinitely_far() -> None:
    got = nearest_exemplar_distances(np.zeros((2, 1)), [np.zeros((0, 1)), np.ones((1, 1))],
                                     np.array([0]))  # fmt: skip
    assert np.isinf(got[:, 0]).all() and got[:, 1].tolist() == [1.0, 1.0]


def test_groups_sum_their_own_norms() -> None:
    # (3, 4) in one group is 5 away; in two groups it is 3 + 4 = 7 away
    E = [np.array([[3.0, 4.0]])]
    x = np.zeros((1, 2))
    assert nearest_exemplar_distances(x, E, np.array([0, 0]))[0, 0] == 5.0
    assert nearest_exemplar_distances(x, E, np.array([0, 1]))[0, 0] == 7.0


def test_subset_keeps_everything_under_the_limit() -> None:
    pts = np.arange(6.0).reshape(3, 2)
    assert farthest_point_subset(pts, 3, np.array([0, 0])).tolist() == [0, 1, 2]


def test_subset_is_bounded_and_keeps_the_extremes() -> None:
    pts = np.linspace(0.0, 1.0, 101)[:, None]
    chosen = farthest_point_subset(pts, 3, np.array([0]))
    assert chosen.tolist() == [50, 0, 100]  # the most central first, then the farthest


def test_subset_covers_every_sample_within_its_radius() -> None:
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(300, 4))
    group = np.array([0, 0, 1, 1])
    chosen = farthest_point_subset(pts, 20, group)
    assert len(chosen) == 20
    radius = nearest_exemplar_distances(pts, [pts[chosen]], group).max()
    # farthest-point sampling: each kept sample was the farthest one when it was added, so
    # any two kept samples are at least as far apart as the final covering radius
    kept = pts[chosen]
    apart = [nearest_exemplar_distances(kept[[j]], [np.delete(kept, j, axis=0)], group)[0, 0]
             for j in range(len(kept))]  # fmt: skip
    assert 0 < radius <= min(apart)


def test_duplicates_stop_the_subset_early() -> None:
    pts = np.array([[0.0], [0.0], [1.0], [1.0]])
    assert farthest_point_subset(pts, 3, np.array([0])).tolist() == [0, 2]
