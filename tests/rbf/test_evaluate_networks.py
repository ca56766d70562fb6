"""evaluate_networks: several networks in one compiled pass == each network's own predict."""

import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.rbf import GaussianRBFNetwork
from rgbd_rbf.rbf import network as network_module
from rgbd_rbf.rbf.network import evaluate_networks


def _networks(rng, d):
    nets = [
        GaussianRBFNetwork(sigma=s, normalized=n).fit(rng.normal(size=(30, d)) + shift)
        for s, n, shift in [(0.4, False, 0.0), (1.3, True, 1.0), (0.05, False, -2.0)]
    ]
    nets.append(GaussianRBFNetwork.from_nodes(np.empty((0, d)), np.empty(0), sigma=1.0))
    return nets


@pytest.mark.parametrize("d", [1, 3, 6])
def test_each_column_is_bit_for_bit_the_networks_own_output(d):
    rng = np.random.default_rng(d)
    nets = _networks(rng, d)
    X = rng.normal(size=(200, d)) * 2.0
    out = evaluate_networks(X, nets)
    assert out.shape == (200, len(nets))
    for k, net in enumerate(nets):
        np.testing.assert_array_equal(out[:, k], net.predict(X))
    assert (out[:, -1] == 0.0).all()  # a network without nodes answers 0


def test_blocks_of_rows_give_the_same_outputs(monkeypatch):
    rng = np.random.default_rng(7)
    nets = _networks(rng, 2)
    X = rng.normal(size=(50, 2))
    whole = evaluate_networks(X, nets)
    monkeypatch.setattr(network_module, "_BLOCK_ELEMENTS", 7)  # a few rows per block
    np.testing.assert_array_equal(evaluate_networks(X, nets), whole)


def test_no_rows_and_no_networks():
    nets = _networks(np.random.default_rng(0), 2)
    assert evaluate_networks(np.empty((0, 2)), nets).shape == (0, len(nets))
    assert evaluate_networks(np.zeros((3, 2)), []).shape == (3, 0)


def test_an_untrained_network_is_refused():
    with pytest.raises(InputError, match="not trained yet"):
        evaluate_networks(np.zeros((1, 2)), [GaussianRBFNetwork(sigma=1.0)])
