"""GaussianRBFNetwork: Algorithm 1's exact small cases, numba kernel == plain-Python reference."""

import math

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.rbf import GaussianRBFNetwork, estimate_sigma
from rgbd_rbf.rbf._kernels import squared_distances, train_numba
from rgbd_rbf.rbf._reference import train_reference


def _train(net, X, centers0, weights0, kernel=train_numba):
    args = net._kernel_args(np.asarray(X, dtype=float))[:-2]
    return kernel(*args, np.asarray(centers0, dtype=float), np.asarray(weights0, dtype=float))


def test_one_point_recruits_one_node_with_weight_one():
    net = GaussianRBFNetwork(sigma=1.0, epochs=1).fit([[1.5, -2.0, 3.0]])
    assert net.centers_.tolist() == [[1.5, -2.0, 3.0]]
    assert net.weights_.tolist() == [1.0]


def test_update_moves_centre_20_percent_and_weight_by_lr_error():
    net = GaussianRBFNetwork(sigma=1.0, epochs=1, learning_rate=0.51, threshold=0.5)
    x = np.array([[0.3, 0.0]])  # 0.3 < threshold × sigma = 0.5: update, not recruit
    centers, weights = _train(net, x, [[0.0, 0.0]], [0.5])
    output = 0.5 * math.exp(-(0.3**2) / 2.0)
    assert centers.tolist() == [[0.8 * 0.0 + 0.2 * 0.3, 0.0]]
    assert weights[0] == 0.5 + 0.51 * (1.0 - output)


def test_far_point_recruits_instead_of_updating():
    net = GaussianRBFNetwork(sigma=1.0, epochs=1)
    centers, weights = _train(net, [[0.6, 0.0]], [[0.0, 0.0]], [0.5])  # 0.6 ≥ 0.5 × sigma
    assert centers.tolist() == [[0.0, 0.0], [0.6, 0.0]]
    assert weights.tolist() == [0.5, 1.0]


def test_point_within_tolerance_changes_nothing():
    net = GaussianRBFNetwork(sigma=1.0, epochs=3, tolerance=0.15)
    # output at the point is 0.9 exactly: |1 - 0.9| = 0.1 < 0.15
    centers, weights = _train(net, [[0.0, 0.0]], [[0.0, 0.0]], [0.9])
    assert centers.tolist() == [[0.0, 0.0]]
    assert weights.tolist() == [0.9]


def test_overshoot_beyond_tolerance_lowers_the_weight():
    # absolute error: an output of 1.3 is corrected too (error -0.3)
    net = GaussianRBFNetwork(sigma=1.0, epochs=1, learning_rate=0.5)
    _, weights = _train(net, [[0.0]], [[0.0]], [1.3])
    assert weights[0] == pytest.approx(1.3 - 0.5 * 0.3, abs=1e-15)


def test_centre_mix_parameter_sets_the_step():
    net = GaussianRBFNetwork(sigma=1.0, epochs=1, centre_mix=0.5)
    centers, _ = _train(net, [[0.4]], [[0.0]], [0.1])
    assert centers.tolist() == [[0.2]]


def _random_problem(seed, n, d, scale):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, d)) * scale + rng.uniform(-100, 100, size=d)


@pytest.mark.parametrize("normalized", [False, True])
@pytest.mark.parametrize("shuffle", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_numba_kernel_equals_reference(seed, shuffle, normalized):
    X = _random_problem(seed, 150, 3, [1.0, 10.0, 0.01])
    # The normalised output of weight-1 nodes is 1 wherever any phi is > 0, so it only
    # recruits where every phi underflows: a narrow sigma makes it build several nodes.
    sigma = estimate_sigma(X) / (50.0 if normalized else 1.0)
    net = GaussianRBFNetwork(sigma, normalized=normalized, shuffle=shuffle, random_state=seed)
    args = net._kernel_args(X)
    c_fast, w_fast = train_numba(*args)
    c_ref, w_ref = train_reference(*args)
    assert len(w_fast) > 1
    np.testing.assert_array_equal(c_fast, c_ref)
    np.testing.assert_array_equal(w_fast, w_ref)


def test_numba_kernel_equals_reference_on_signature_like_data():
    # mm-sized boxes with repeated frames, as in the paper's size group (Table II: sigma ~ 50)
    rng = np.random.default_rng(5)
    X = np.repeat(rng.uniform([200, 150, 80], [600, 400, 300], size=(60, 3)), 2, axis=0)
    net = GaussianRBFNetwork(estimate_sigma(X, 0.6), epochs=5)
    args = net._kernel_args(X)
    for a, b in zip(train_numba(*args), train_reference(*args), strict=True):
        np.testing.assert_array_equal(a, b)


def test_warm_start_equals_reference():
    X = _random_problem(3, 80, 2, 1.0)
    X[40:] += 10.0
    net = GaussianRBFNetwork(estimate_sigma(X[:40])).fit(X[:40])
    n_before = net.n_nodes
    args = net._kernel_args(X[40:], warm=True)
    c_ref, w_ref = train_reference(*args)
    net.partial_fit(X[40:])
    np.testing.assert_array_equal(net.centers_, c_ref)
    np.testing.assert_array_equal(net.weights_, w_ref)
    assert net.n_nodes > n_before  # the far half of the data recruited nodes


def test_training_is_deterministic_and_order_matters():
    X = _random_problem(4, 100, 3, 1.0)
    sigma = estimate_sigma(X)
    a = GaussianRBFNetwork(sigma, shuffle=True, random_state=7).fit(X)
    b = GaussianRBFNetwork(sigma, shuffle=True, random_state=7).fit(X)
    c = GaussianRBFNetwork(sigma).fit(X)
    np.testing.assert_array_equal(a.centers_, b.centers_)
    np.testing.assert_array_equal(a.weights_, b.weights_)
    assert not np.array_equal(a.weights_, c.weights_)


def test_training_accepts_its_points():
    X = _random_problem(6, 300, 3, 1.0)
    net = GaussianRBFNetwork(estimate_sigma(X)).fit(X)
    out = net.predict(X)
    assert np.mean(out >= 0.5) > 0.95
    assert net.predict(X.mean(axis=0) + 100.0 * X.std(axis=0)[None])[0] < 1e-6


@pytest.mark.parametrize("normalized", [False, True])
def test_predict_matches_eq1_brute_force(normalized):
    rng = np.random.default_rng(8)
    centers, weights = rng.normal(size=(7, 3)), rng.uniform(0.2, 1.5, size=7)
    X = rng.normal(size=(20, 3)) * 2.0
    net = GaussianRBFNetwork.from_nodes(centers, weights, sigma=0.7, normalized=normalized)
    d2 = ((X[:, None, :] - centers[None]) ** 2).sum(axis=2)
    phi = np.exp(-d2 / (2 * 0.7**2))
    expected = phi @ weights / (phi.sum(axis=1) if normalized else 1.0)
    np.testing.assert_allclose(net.predict(X), expected, rtol=1e-12, atol=1e-300)


def test_normalized_output_is_zero_far_away_not_nan():
    net = GaussianRBFNetwork.from_nodes([[0.0]], [1.0], sigma=0.01, normalized=True)
    assert net.predict([[1e3]]).tolist() == [0.0]


def test_squared_distances_are_accurate_far_from_origin():
    rng = np.random.default_rng(9)
    C = 1e6 + rng.normal(size=(5, 3)) * 1e-3
    X = C[:2] + 1e-4
    d2 = squared_distances(X, C)
    exact = ((X[:, None] - C[None]) ** 2).sum(axis=2)
    np.testing.assert_allclose(d2, exact, rtol=1e-6)
    assert (d2 >= 0).all()


def test_no_nodes_when_tolerance_exceeds_one():
    net = GaussianRBFNetwork(sigma=1.0, tolerance=1.5).fit([[0.0]])
    assert net.n_nodes == 0
    assert net.predict([[0.0]]).tolist() == [0.0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sigma": 0.0}, r"sigma must be finite and > 0; got 0\.0"),
        ({"sigma": -1.0}, r"sigma must be finite and > 0"),
        ({"sigma": float("nan")}, r"sigma must be finite and > 0"),
        ({"sigma": "wide"}, r"sigma must be a real number; got 'wide'"),
        ({"sigma": 1.0, "epochs": 0}, r"epochs must be an integer >= 1; got 0"),
        ({"sigma": 1.0, "tolerance": -0.1}, r"tolerance must be finite and >= 0"),
        ({"sigma": 1.0, "centre_mix": 1.5}, r"centre_mix must lie in \[0, 1\]; got 1\.5"),
    ],
)
def test_bad_parameters_raise(kwargs, match):
    with pytest.raises(InputError, match=match):
        GaussianRBFNetwork(**kwargs)


def test_bad_inputs_raise():
    net = GaussianRBFNetwork(sigma=1.0)
    with pytest.raises(InputError, match=r"not trained yet; call fit\(X\) first"):
        net.predict([[0.0]])
    for name in ("centers_", "weights_"):  # the learned state is refused before training
        with pytest.raises(InputError, match=r"not trained yet; call fit\(X\) first"):
            getattr(net, name)
    with pytest.raises(InputError, match=r"X contains NaN or infinity"):
        net.fit([[0.0], [np.nan]])
    with pytest.raises(InputError, match=r"at least one training point; got 0 rows"):
        net.fit(np.empty((0, 2)))
    with pytest.raises(InputError, match=r"must be a 2-D array \(n_points, n_dims\); got shape"):
        net.fit([0.0, 1.0])
    net.fit([[0.0, 0.0]])
    with pytest.raises(InputError, match=r"X must have 2 columns like the training points; got 3"):
        net.predict([[0.0, 0.0, 0.0]])
    with pytest.raises(InputError, match=r"2 centres and 1 weights"):
        GaussianRBFNetwork.from_nodes([[0.0], [1.0]], [1.0], sigma=1.0)
