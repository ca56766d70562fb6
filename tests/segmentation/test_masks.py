"""`_masks.nan_to_num_into` is numpy's ``nan_to_num`` in place, bit for bit."""

import numpy as np
import pytest

from rgbd_rbf.segmentation._masks import nan_to_num_into


@pytest.mark.parametrize("seed", [0, 1])
def test_nan_to_num_into_equals_numpy_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    values = rng.normal(0, 1e-4, 5000)
    values[rng.random(values.size) < 0.2] = np.nan
    values[rng.random(values.size) < 0.05] = -np.nan  # a NaN with its sign bit set
    values[rng.random(values.size) < 0.05] = np.inf
    values[rng.random(values.size) < 0.05] = -np.inf
    values[:3] = (-0.0, 0.0, np.finfo(np.float64).max)
    want = np.nan_to_num(values.copy(), copy=False)
    got = values.copy()
    assert nan_to_num_into(got) is got
    assert got.tobytes() == want.tobytes()
