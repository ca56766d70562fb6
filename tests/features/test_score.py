import numpy as np
import pytest
from sklearn.ensemble import GradientBoostingClassifier

from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.features import (
    SCORE_FEATURES,
    BackgroundRule,
    BackgroundScore,
    ScoreTransform,
    score_features,
)


def _real_rows(desk_folder, sample_model_path):
    """Every region of three real desk frames, as the score's columns."""
    from rgbd_rbf import TrainedModel
    from rgbd_rbf.io import read_frame
    from rgbd_rbf.recognition import FrameRecognizer

    model = TrainedModel.load(sample_model_path)
    run = FrameRecognizer(model, background_rule=BackgroundRule())
    rows = []
    for n in (1, 3, 5):
        objects = run(read_frame(desk_folder / f"desk_1_{n}_depth.png"))
        assert run.geometry is not None
        sigs = np.array([o.signature for o in objects])
        pixels = np.array([len(o.indices) for o in objects])
        rows.append(score_features(run.geometry, sigs, pixels))
    return np.concatenate(rows)


def _fitted(X, y, **params):
    transform = ScoreTransform.fit(X)
    Z = transform(X)
    w = np.linspace(0.5, 2.0, len(y))
    gb = GradientBoostingClassifier(random_state=0, **params).fit(Z, y, sample_weight=w)
    return transform, Z, gb


@pytest.mark.real
@pytest.mark.shared
def test_probabilities_are_scikit_learns_on_real_regions(desk_folder, sample_model_path):
    X = _real_rows(desk_folder, sample_model_path)
    assert X.shape[1] == len(SCORE_FEATURES) and len(X) > 30
    j = SCORE_FEATURES.index
    y = ((X[:, j("extent")] > 0.25) | (X[:, j("attached")] > 0.4)).astype(int)
    assert 0 < y.sum() < len(y)
    transform, Z, gb = _fitted(X, y, n_estimators=60, max_depth=3)
    score = BackgroundScore.from_gradient_boosting(transform, gb, threshold=0.5)
    np.testing.assert_allclose(score.probability(X), gb.predict_proba(Z)[:, 1], rtol=0, atol=1e-12)
    assert (score.marks(X) == (gb.predict_proba(Z)[:, 1] >= 0.5)).all()


def _synthetic_score(tmp_path=None):
    rng = np.random.default_rng(1)
    X = np.abs(rng.normal(size=(300, len(SCORE_FEATURES))))
    X[rng.random(300) < 0.3, SCORE_FEATURES.index("top")] = np.nan  # no support
    y = (X[:, 0] + X[:, 5] > 1.6).astype(int)
    transform, Z, gb = _fitted(X, y, n_estimators=40, max_depth=4)
    return X, Z, gb, BackgroundScore.from_gradient_boosting(transform, gb, threshold=0.3)


def test_missing_columns_take_their_indicator_and_still_match():
    X, Z, gb, score = _synthetic_score()
    assert score.transform.flagged.tolist() == [SCORE_FEATURES.index("top")]
    assert Z.shape[1] == len(SCORE_FEATURES) + 1
    np.testing.assert_allclose(score.probability(X), gb.predict_proba(Z)[:, 1], rtol=0, atol=1e-12)


def test_a_saved_score_loads_with_the_same_numbers(tmp_path):
    X, _, _, score = _synthetic_score()
    path = tmp_path / "score.npz"
    score.save(path)
    loaded = BackgroundScore.load(path)
    assert loaded.threshold == score.threshold and loaded.init == score.init
    assert (loaded.probability(X) == score.probability(X)).all()
    assert not (tmp_path / "score.npz.tmp").exists()


def test_no_pickle_in_the_file(tmp_path):
    *_, score = _synthetic_score()
    path = tmp_path / "score.npz"
    score.save(path)
    with np.load(path, allow_pickle=False) as data:
        assert all(data[name].dtype != object for name in data.files)


@pytest.mark.parametrize(
    "damage",
    ["truncate", "not a zip", "no trees", "bad child", "other format"],
)
def test_a_damaged_file_is_one_model_file_error_naming_it(tmp_path, damage):
    *_, score = _synthetic_score()
    path = tmp_path / "score.npz"
    score.save(path)
    if damage == "truncate":
        path.write_bytes(path.read_bytes()[:200])
    elif damage == "not a zip":
        path.write_text("hello")
    else:
        with np.load(path) as data:
            arrays = dict(data)
        if damage == "no trees":
            del arrays["value"]
        elif damage == "bad child":
            arrays["children_left"][0, 0] = 10_000
        else:
            arrays["header"] = np.array('{"format": "something else", "version": 1}')
        np.savez(path, **arrays)
    with pytest.raises(ModelFileError, match=r"score\.npz: .*background score"):
        BackgroundScore.load(path)


def test_a_missing_file_names_it():
    with pytest.raises(ModelFileError, match=r"nowhere\.npz: cannot read"):
        BackgroundScore.load("nowhere.npz")


def test_rows_of_the_wrong_width_are_refused():
    *_, score = _synthetic_score()
    with pytest.raises(InputError, match="rows of 20 columns"):
        score.probability(np.zeros((3, 12)))
    assert score.probability(np.zeros((0, 20))).shape == (0,)


def test_score_features_puts_missing_measurements_as_nan():
    from rgbd_rbf.features import RegionGeometry

    g = RegionGeometry(np.array([1.0, 2.0]), np.array([0.1, 0.2]), np.array([0.1, np.nan]),
                       np.array([0.0, np.nan]))  # fmt: skip
    X = score_features(g, np.arange(24.0).reshape(2, 12), np.array([10, 20]))
    assert X.shape == (2, 20)
    assert np.isnan(X[:, SCORE_FEATURES.index("border")]).all()
    assert X[1, SCORE_FEATURES.index("size_1")] == 12.0
    assert X[:, -1].tolist() == [10.0, 20.0]


def test_flat_leaves_are_the_reference_walk():
    """The one-dimensional walk reaches the reference's leaf in every tree (NaN columns too)."""
    X, _, _, score = _synthetic_score()
    Z = score.transform(X).astype(np.float32).astype(np.float64)
    Z[::7, 2] = np.nan  # a NaN goes right, in both
    m = score.value.shape[1]
    reference = score._leaves_reference(Z) + np.arange(score.value.shape[0]) * m
    np.testing.assert_array_equal(score._leaves(Z), reference)
    assert len(np.unique(reference % m)) > 3  # several leaves reached


def test_compiled_leaves_are_the_flat_walk():
    """The compiled walk reaches the numpy walk's leaf in every tree (NaN columns too)."""
    from rgbd_rbf.features._score_kernels import compiled_leaves

    X, _, _, score = _synthetic_score()
    Z = score.transform(X).astype(np.float32).astype(np.float64)
    Z[::5, 1] = np.nan
    trees = (score.children_left, score.children_right, score.feature, score.threshold_node)
    got = compiled_leaves(Z, *trees)
    assert got is not None and got.dtype == np.int64
    np.testing.assert_array_equal(got, score._leaves(Z))
    assert compiled_leaves(Z[:0], *trees).shape == (0, score.value.shape[0])


def test_compiled_leaves_leave_other_trees_to_the_numpy_walk():
    from rgbd_rbf.features._score_kernels import compiled_leaves

    left, right = np.array([[1, -1, -1]]), np.array([[2, -1, -1]])
    feature, split = np.array([[0, -2, -2]]), np.array([[2.0, 0.0, 0.0]])
    Z = np.array([[1.0], [3.0]])
    assert compiled_leaves(Z, left, right, feature, split).tolist() == [[1], [2]]
    assert compiled_leaves(Z, left.astype(np.int32), right, feature, split) is None  # type
    assert compiled_leaves(Z, left, right, feature, split[:, :2]) is None  # shape
    assert compiled_leaves(Z, left, right, np.array([[1, -2, -2]]), split) is None  # column
    assert compiled_leaves(Z, left, np.array([[3, -1, -1]]), feature, split) is None  # child


def test_probability_walks_hand_built_trees_with_numpy():
    t = ScoreTransform(np.full(20, np.nan), np.zeros(20), np.ones(20), np.zeros(0, int))
    stump = dict(children_left=np.array([[1, -1, -1]], np.int32),
                 children_right=np.array([[2, -1, -1]], np.int32),
                 feature=np.array([[0, -2, -2]], np.int32),
                 threshold_node=np.array([[2.0, 0, 0]]),
                 value=np.array([[0.0, -3.0, 3.0]]))  # fmt: skip
    score = BackgroundScore(t, **stump, init=0.0, learning_rate=1.0, threshold=0.5)
    X = np.zeros((2, 20))
    X[1, 0] = 3.0
    assert score.reasons(X).tolist() == ["", "score"]


def test_the_shipped_score_walks_as_the_reference():
    from rgbd_rbf.features import default_background_score

    score = default_background_score()
    assert score is not None
    width = len(score.transform.mean) + len(score.transform.flagged)
    Z = np.random.default_rng(3).normal(size=(50, width))
    m = score.value.shape[1]
    reference = score._leaves_reference(Z) + np.arange(score.value.shape[0]) * m
    np.testing.assert_array_equal(score._leaves(Z), reference)
