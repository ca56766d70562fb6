import numpy as np
import pytest

from rgbd_rbf.datasets import PAPER_TRAINING_COUNTS, synthetic_clusters
from rgbd_rbf.errors import InputError
from rgbd_rbf.features import SIGNATURE_NAMES


def test_the_default_is_the_papers_training_set_size():
    X, y = synthetic_clusters(seed=0)
    assert sum(PAPER_TRAINING_COUNTS) == 561 and len(PAPER_TRAINING_COUNTS) == 10
    assert X.shape == (561, len(SIGNATURE_NAMES)) and X.dtype == np.float64
    assert np.bincount(y).tolist() == list(PAPER_TRAINING_COUNTS)


def test_the_same_seed_gives_the_same_samples():
    first, again = synthetic_clusters([5, 7], seed=3), synthetic_clusters([5, 7], seed=3)
    assert all(np.array_equal(a, b) for a, b in zip(first, again, strict=True))
    other = synthetic_clusters([5, 7], seed=4)[0]
    assert not np.array_equal(first[0], other)


def test_a_query_set_of_another_size_has_the_same_class_centres():
    X, y = synthetic_clusters([400, 400, 400], seed=2)
    Xq, yq = synthetic_clusters([4000, 4000, 4000], seed=2)
    spread = X.std(axis=0)
    for k in range(3):
        gap = np.abs(X[y == k].mean(axis=0) - Xq[yq == k].mean(axis=0))
        assert (gap < 0.25 * spread).all()
    # another seed draws other centres
    Xo, yo = synthetic_clusters([400, 400, 400], seed=3)
    assert not np.allclose(Xo[yo == 0].mean(axis=0), X[y == 0].mean(axis=0), rtol=0.05)


def test_class_centres_lie_in_the_papers_ranges():
    X, y = synthetic_clusters([2000] * 20, seed=0)
    means = np.stack([X[y == k].mean(axis=0) for k in range(20)])
    size, hue = means[:, 0], means[:, 6]  # the largest box extent (mm), the first colour column
    assert (size > 50 - 5).all() and (size < 600 + 5).all()
    assert (hue > 0 - 5).all() and (hue < 360 + 5).all()
    assert size.std() > 50  # the centres are spread over the range, not piled at one end


@pytest.mark.parametrize("counts", [[], [3, 0], [2.5, 3], [-1]])
def test_counts_that_are_not_positive_whole_numbers_are_refused(counts):
    with pytest.raises(InputError, match="counts must hold one positive whole number"):
        synthetic_clusters(counts)
