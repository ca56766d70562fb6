import doctest

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rgbd_rbf.errors import InputError
from rgbd_rbf.fusion import rules
from rgbd_rbf.fusion.rules import fuse_groups, fuse_scores, fuse_sets_intersection


def test_docstring_examples_run():
    assert doctest.testmod(rules).failed == 0


def test_intersection_keeps_labels_every_view_accepts():
    sets = np.array([[1, 1, 1, 0], [1, 1, 0, 0], [0, 1, 1, 0]], dtype=bool)
    np.testing.assert_array_equal(fuse_sets_intersection(sets), [False, True, False, False])


@pytest.mark.parametrize(
    ("fallback", "expected"),
    [
        ("union", [True, True, True]),
        ("majority", [False, True, False]),
        ("best-score", [True, False, False]),
        ("empty", [False, False, False]),
    ],
)
def test_fallbacks_when_intersection_is_empty(fallback, expected):
    sets = np.array([[1, 0, 0], [0, 1, 0], [0, 1, 1]], dtype=bool)
    scores = np.array([[0.99, 0.1, 0.0], [0.49, 0.6, 0.0], [0.45, 0.55, 0.5]])
    fused = fuse_sets_intersection(sets, scores, fallback=fallback)
    np.testing.assert_array_equal(fused, expected)


def test_majority_fallback_keeps_ties_and_stays_empty_when_all_views_empty():
    tie = np.array([[1, 0], [0, 1]], dtype=bool)
    np.testing.assert_array_equal(fuse_sets_intersection(tie, fallback="majority"), [True, True])
    none = np.zeros((3, 2), dtype=bool)
    assert not fuse_sets_intersection(none, fallback="majority").any()


def test_fallback_is_not_used_when_the_intersection_is_not_empty():
    sets = np.array([[1, 1], [0, 1]], dtype=bool)
    np.testing.assert_array_equal(fuse_sets_intersection(sets, fallback="union"), [False, True])


def test_vectorised_groups_equal_one_group_at_a_time():
    rng = np.random.default_rng(0)
    sets = rng.random((20, 3, 4)) < 0.5
    scores = rng.random((20, 3, 4))
    for fallback in rules.FALLBACKS:
        many = fuse_sets_intersection(sets, scores, fallback=fallback)
        pairs = zip(sets, scores, strict=True)
        one = [fuse_sets_intersection(s, c, fallback=fallback) for s, c in pairs]
        np.testing.assert_array_equal(many, one)
    for rule in rules.SCORE_RULES:
        fused, accepted = fuse_scores(scores, rule=rule)
        ones = [fuse_scores(c, rule=rule) for c in scores]
        np.testing.assert_allclose(fused, [o[0] for o in ones])
        np.testing.assert_array_equal(accepted, [o[1] for o in ones])


def test_score_rules_exact_values():
    scores = np.array([[0.9, 0.6, 0.2], [0.4, 0.6, 0.8]])
    fused, accepted = fuse_scores(scores, rule="product")
    np.testing.assert_allclose(fused, [0.36, 0.36, 0.16])
    np.testing.assert_array_equal(accepted, [True, True, False])  # 0.36 >= 0.5**2
    np.testing.assert_allclose(fuse_scores(scores, rule="geometric")[0], [0.6, 0.6, 0.4])
    np.testing.assert_allclose(fuse_scores(scores, rule="mean")[0], [0.65, 0.6, 0.5])
    np.testing.assert_array_equal(fuse_scores(scores, rule="mean")[1], [True, True, True])
    np.testing.assert_array_equal(fuse_scores(scores, rule="min")[1], [False, True, False])


def test_negative_scores_veto_product_and_geometric():
    scores = np.array([[0.9, 0.9], [-0.1, 0.9]])
    for rule in ("product", "geometric"):
        fused, accepted = fuse_scores(scores, rule=rule)
        assert fused[0] == 0.0
        np.testing.assert_array_equal(accepted, [False, True])


@settings(max_examples=60, deadline=None)
@given(arrays(float, (4, 3), elements=st.floats(0, 2)), st.sampled_from([0.3, 0.5, 0.8]))
def test_product_threshold_matches_geometric_and_min_matches_intersection(scores, threshold):
    _, product = fuse_scores(scores, rule="product", threshold=threshold)
    geo_scores, geometric = fuse_scores(scores, rule="geometric", threshold=threshold)
    # Away from the threshold itself (rounding), both rules accept the same classes.
    clear = np.abs(geo_scores - threshold) > 1e-9
    np.testing.assert_array_equal(product[clear], geometric[clear])
    _, minimum = fuse_scores(scores, rule="min", threshold=threshold)
    inter = fuse_sets_intersection(scores >= threshold, fallback="empty")
    np.testing.assert_array_equal(minimum, inter)


def test_one_view_is_the_view_itself():
    scores = np.array([[0.7, 0.3, 0.5]])
    for rule in rules.SCORE_RULES:
        np.testing.assert_array_equal(fuse_scores(scores, rule=rule)[1], [True, False, True])
    np.testing.assert_array_equal(fuse_sets_intersection(scores >= 0.5), [True, False, True])


def test_inputs_are_not_modified():
    sets = np.array([[1, 0], [0, 1]], dtype=bool)
    scores = np.array([[0.9, -0.2], [0.1, 0.8]])
    sets_copy, scores_copy = sets.copy(), scores.copy()
    fuse_sets_intersection(sets, scores, fallback="best-score")
    fuse_scores(scores, rule="product")
    np.testing.assert_array_equal(sets, sets_copy)
    np.testing.assert_array_equal(scores, scores_copy)


def test_fuse_groups_handles_unequal_group_sizes():
    sets = np.array([[1, 1], [0, 1], [1, 0], [1, 1], [1, 0]], dtype=bool)
    scores = sets * 0.8
    groups, fused = fuse_groups(np.array([2, 2, 5, 5, 5]), sets=sets)
    np.testing.assert_array_equal(groups, [2, 5])
    np.testing.assert_array_equal(fused, [[False, True], [True, False]])
    _, by_mean = fuse_groups(np.array([2, 2, 5, 5, 5]), scores=scores, rule="mean")
    np.testing.assert_array_equal(by_mean, [[False, True], [True, False]])


def test_errors():
    with pytest.raises(InputError, match=r"shape \(n_views, n_classes\).*got .* shape \(3,\)"):
        fuse_sets_intersection(np.ones(3, dtype=bool))
    with pytest.raises(InputError, match="at least one view"):
        fuse_scores(np.zeros((0, 3)))
    with pytest.raises(InputError, match="NaN or inf"):
        fuse_scores(np.array([[np.nan, 0.5]]))
    with pytest.raises(InputError, match="'fallback' parameter must be one of"):
        fuse_sets_intersection(np.ones((2, 2), dtype=bool), fallback="vote")
    with pytest.raises(InputError, match="'rule' parameter must be one of"):
        fuse_scores(np.ones((2, 2)), rule="max")
    with pytest.raises(InputError, match="threshold must be a finite number > 0"):
        fuse_scores(np.ones((2, 2)), threshold=0)
    with pytest.raises(InputError, match=r"best-score.*needs scores of the same shape"):
        fuse_sets_intersection(np.ones((2, 2), dtype=bool), fallback="best-score")
    with pytest.raises(InputError, match="needs scores; got None"):
        fuse_groups(np.array([0, 0]), sets=np.ones((2, 2), dtype=bool), rule="mean")
    with pytest.raises(InputError, match=r"sets must have shape \(n_observations, n_classes\)"):
        fuse_groups(np.array([0, 0, 1]), sets=np.ones((2, 2), dtype=bool))
