"""save_model / load_model: round trip, atomic overwrite, refusal of damaged files."""

import io
import json
import zipfile

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.errors import InputError, ModelFileError
from rgbd_rbf.models.persistence import FORMAT_VERSION, load_predictor


def _data(seed=0, n_classes=3, n=15):
    rng = np.random.default_rng(seed)
    means = rng.uniform(0, 100, size=(n_classes, 12))
    X = np.concatenate([m + rng.normal(size=(n, 12)) * 8 for m in means])
    return X, np.repeat(np.arange(n_classes) * 10, n)


@pytest.fixture(scope="module")
def model_and_data():
    X, y = _data()
    return RBFSetClassifier(sigma_coef=1.5).fit(X, y), X


def _rewrite(src, dst, change):
    """Copy an .npz, letting ``change(arrays)`` edit the dict of arrays first."""
    with np.load(src) as npz:
        arrays = {name: npz[name] for name in npz.files}
    change(arrays)
    np.savez(dst, **arrays)


def _set_header(arrays, **entries):
    header = json.loads(arrays["header"].tobytes())
    header.update(entries)
    arrays["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)


@pytest.mark.parametrize(
    ("y", "kwargs"),
    [
        (None, {}),
        (
            ["chair", "box", "fan"],
            {"outlier_label": "unknown", "groups": [[0, 1, 2, 3], [*range(4, 12)]]},
        ),
        ([1.0, 2.0, 3.0], {"normalized": True, "groups": {"a": list(range(12))}}),
        ([True, False, True], {"shuffle": True, "random_state": 3}),
    ],
)
def test_round_trip_gives_identical_predictions(tmp_path, y, kwargs):
    X, labels = _data()
    if y is not None:  # class i of the data gets label y[i]
        kind = object if isinstance(y[0], str) else None
        labels = np.asarray(y, dtype=kind)[np.repeat(np.arange(3), 15)]
    clf = RBFSetClassifier(**kwargs).fit(X, labels)
    loaded = load_model(save_model(clf, tmp_path / "model.npz"))
    Xq = X + np.random.default_rng(1).normal(size=X.shape) * 5
    np.testing.assert_array_equal(loaded.predict_set(Xq), clf.predict_set(Xq))
    np.testing.assert_array_equal(loaded.decision_function(Xq), clf.decision_function(Xq))
    np.testing.assert_array_equal(loaded.predict(Xq), clf.predict(Xq))
    predictor = load_predictor(tmp_path / "model.npz")  # the scikit-learn-free reading
    np.testing.assert_array_equal(predictor.decision_function(Xq), clf.decision_function(Xq))
    np.testing.assert_array_equal(predictor.predict(Xq), clf.predict(Xq))
    assert predictor.classes_.dtype == clf.classes_.dtype
    assert loaded.classes_.dtype == clf.classes_.dtype
    assert loaded.get_params() == clf.get_params()
    np.testing.assert_array_equal(loaded.sigma_, clf.sigma_)
    np.testing.assert_array_equal(loaded.n_nodes_, clf.n_nodes_)
    assert loaded.group_names_ == clf.group_names_


def test_loaded_model_can_add_a_class(tmp_path, model_and_data):
    clf, X = model_and_data
    loaded = load_model(save_model(clf, tmp_path / "m.npz"))
    loaded.partial_fit(X[:5] + 500.0, [99] * 5)
    assert loaded.classes_.tolist() == [0, 10, 20, 99]
    np.testing.assert_array_equal(loaded.decision_function(X)[:, :3], clf.decision_function(X))


def test_header_content(tmp_path, model_and_data):
    clf, _ = model_and_data
    path = save_model(clf, tmp_path / "m.npz")
    with zipfile.ZipFile(path) as zf:
        assert "header.npy" in zf.namelist()
    with np.load(path) as npz:
        header = json.loads(npz["header"].tobytes())
    assert header["format"] == "rgbd-rbf-model" and header["format_version"] == FORMAT_VERSION
    assert header["estimator"] == "RBFSetClassifier" and header["classes"] == [0, 10, 20]
    assert header["params"]["sigma_coef"] == 1.5


def test_overwrite_is_atomic(tmp_path, model_and_data, monkeypatch):
    clf, X = model_and_data
    path = tmp_path / "m.npz"
    save_model(clf, path)
    other = RBFSetClassifier().fit(X[:20], [0] * 10 + [1] * 10)
    save_model(other, path)
    assert load_model(path).classes_.tolist() == [0, 1]

    def broken_savez(fh, **arrays):
        fh.write(b"PK\x03\x04 half a file")
        raise OSError("disk full")

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(OSError, match="disk full"):
        save_model(clf, path)
    assert load_model(path).classes_.tolist() == [0, 1]  # the old file, complete
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.npz"]  # no temporary left


def test_unfitted_or_unsavable_models_raise(tmp_path, model_and_data):
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError, match="not fitted yet"):
        save_model(RBFSetClassifier(), tmp_path / "m.npz")
    _, X = model_and_data
    odd = RBFSetClassifier(random_state=np.random.RandomState(0)).fit(X, [0] * len(X))
    with pytest.raises(InputError, match=r"parameter 'random_state' holds RandomState"):
        save_model(odd, tmp_path / "m.npz")


def test_truncated_file_is_refused(tmp_path, model_and_data):
    clf, _ = model_and_data
    data = save_model(clf, tmp_path / "m.npz").read_bytes()
    for cut in (10, len(data) // 2, len(data) - 10):
        (tmp_path / "cut.npz").write_bytes(data[:cut])
        with pytest.raises(ModelFileError, match=r"cut\.npz: cannot be read as a model file"):
            load_model(tmp_path / "cut.npz")


def test_random_bytes_and_missing_file_are_refused(tmp_path):
    path = tmp_path / "noise.npz"
    path.write_bytes(np.random.default_rng(0).bytes(2000))
    with pytest.raises(ModelFileError, match=r"noise\.npz: not an \.npz archive"):
        load_model(path)
    np.save(tmp_path / "array.npy", np.zeros(3))
    with pytest.raises(ModelFileError, match=r"array\.npy: not an \.npz archive"):
        load_model(tmp_path / "array.npy")
    with pytest.raises(ModelFileError, match=r"absent\.npz: no such file"):
        load_model(tmp_path / "absent.npz")


def test_bit_flip_in_an_array_is_refused(tmp_path, model_and_data):
    clf, _ = model_and_data
    path = save_model(clf, tmp_path / "m.npz")
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("centers_0_0.npy")
    data[info.header_offset + 30 + len(info.filename) + 130] ^= 0x10  # inside the data
    path.write_bytes(bytes(data))
    with pytest.raises(ModelFileError, match=r"m\.npz: cannot be read as a model file.*CRC"):
        load_model(path)


def test_no_single_byte_flip_gives_a_different_model(tmp_path):
    X = np.array([[0.0], [1.0], [4.0], [5.0]])
    clf = RBFSetClassifier().fit(X, [0, 0, 1, 1])
    data = save_model(clf, tmp_path / "m.npz").read_bytes()
    Xq = np.linspace(-2, 7, 10)[:, None]
    expected = clf.decision_function(Xq)
    refused = 0
    for pos in range(0, len(data), 3):
        flipped = bytearray(data)
        flipped[pos] ^= 0x04
        (tmp_path / "f.npz").write_bytes(bytes(flipped))
        try:
            model = load_model(tmp_path / "f.npz")
        except ModelFileError:
            refused += 1
            continue
        np.testing.assert_array_equal(model.decision_function(Xq), expected)
    assert refused > len(data) // 6


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda a: _set_header(a, format_version=FORMAT_VERSION + 1),
         rf"m2\.npz: written with model format version {FORMAT_VERSION + 1} .* upgrade rgbd-rbf"),
        (lambda a: _set_header(a, format="something-else"), r"not an rgbd-rbf model file"),
        (lambda a: a.pop("header"), r"no 'header' entry"),
        (lambda a: a.pop("weights_1_2"), r"arrays missing or unexpected: \['weights_1_2'\]"),
        (lambda a: a.update(extra=np.zeros(2)), r"missing or unexpected: \['extra'\]"),
        (lambda a: a.update(weights_0_0=a["weights_0_0"][:-1]),
         r"weights_0_0 is float64 \(\d+,\); the header says float64"),
        (lambda a: a.update(centers_0_1=a["centers_0_1"].astype(np.float32)),
         r"centers_0_1 is float32"),
        (lambda a: a["weights_2_3"].__setitem__(0, np.nan), r"weights_2_3 holds NaN or infinite"),
        (lambda a: _set_header(a, sigma=[[1.0] * 4] * 2), r"inconsistent header"),
        (lambda a: _set_header(a, groups=[[0, 1, 2]] * 4), r"header.*in more than one group"),
        (lambda a: _set_header(a, params={"sigma_coef": -1}), r"inconsistent header.*sigma_coef"),
        (lambda a: _set_header(a, params={"bogus": 1}), r"inconsistent header.*bogus"),
        # wrong JSON types are refused by explicit checks, not by catching TypeError
        (lambda a: _set_header(a, params=[1]), r"inconsistent header \('params' is not a JSON"),
        (lambda a: _set_header(a, sigma={"a": 1}), r"'sigma' is not a list of number lists"),
        (lambda a: _set_header(a, sigma=[[True] * 4] * 3), r"'sigma' is not a list of number"),
        (lambda a: _set_header(a, classes=[{}, 1, 2]), r"'classes' is not a list of labels"),
        (lambda a: _set_header(a, groups=[[0, "x"]]), r"'groups' is not a list of column lists"),
        (lambda a: _set_header(a, n_features_in="12"), r"'n_features_in' is not an integer"),
        (lambda a: _set_header(a, group_names=None), r"'group_names' is not a list of strings"),
        (lambda a: _set_header(a, n_nodes=[[1.5] * 4] * 3), r"'n_nodes' is not a list of integer"),
        (lambda a: _set_header(a, sigma=[[1.0] * 4, [1.0]]), r"inconsistent header"),  # ragged
        (lambda a: _set_header(a, params={"combine": "max"}), r"header.*'combine' parameter"),
        (lambda a: _set_header(a, params={"epochs": 2.5}), r"header.*'epochs' .* an int"),
        (lambda a: _set_header(a, estimator="SVC"), r"holds a 'SVC', not an RBFSetClassifier"),
        (lambda a: _set_header(a, extra_entry=1), r"header entries missing or unexpected"),
    ],
)  # fmt: skip
@pytest.mark.parametrize("load", [load_model, load_predictor])
def test_tampered_file_is_refused(tmp_path, model_and_data, change, match, load):
    clf, _ = model_and_data
    src = save_model(clf, tmp_path / "m.npz")
    _rewrite(src, tmp_path / "m2.npz", change)
    with pytest.raises(ModelFileError, match=match):
        load(tmp_path / "m2.npz")


def test_file_like_bytes_are_not_unpickled(tmp_path):
    buf = io.BytesIO()
    np.savez(buf, header=np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (tmp_path / "p.npz").write_bytes(buf.getvalue())
    with pytest.raises(ModelFileError, match=r"p\.npz: cannot be read.*allow_pickle"):
        load_model(tmp_path / "p.npz")


def test_metadata_round_trip(tmp_path, model_and_data):
    from rgbd_rbf.models.persistence import read_model_metadata

    model, X = model_and_data
    meta = {"features": {"units": "si", "colour": "cartesian", "clean": True}, "preset": "robust"}
    path = save_model(model, tmp_path / "m.npz", metadata=meta)
    assert read_model_metadata(path) == meta
    assert np.array_equal(load_model(path).predict_set(X), model.predict_set(X))
    assert read_model_metadata(save_model(model, tmp_path / "plain.npz")) == {}


def test_bad_metadata_is_refused(tmp_path, model_and_data):
    from rgbd_rbf.models.persistence import read_model_metadata

    model, _ = model_and_data
    with pytest.raises(InputError, match="metadata must be a dict"):
        save_model(model, tmp_path / "m.npz", metadata=["not", "a", "dict"])
    with pytest.raises(InputError, match="cannot store"):
        save_model(model, tmp_path / "m.npz", metadata={"x": object()})
    good = save_model(model, tmp_path / "good.npz", metadata={"a": 1})
    bad = tmp_path / "bad.npz"
    _rewrite(good, bad, lambda arrays: _set_header(arrays, metadata=[1, 2]))
    with pytest.raises(ModelFileError, match="'metadata' entry is not a JSON object"):
        read_model_metadata(bad)


@pytest.mark.parametrize(
    ("name", "tag"),
    [
        ("paper", "v3"),
        ("robust", "v3"),
        ("class_auto", "v3"),
        ("robust", "v4"),
        ("robust", "v5"),
        ("robust", "v6"),
        ("robust", "v7"),
    ],
)
def test_files_of_older_formats_load_and_answer_identically(test_data, name, tag):
    folder = test_data / "models"
    model = load_model(folder / f"{name}_{tag}.npz")
    with np.load(folder / f"expected_{tag}.npz") as expected:
        X = expected["X"]
        np.testing.assert_array_equal(model.decision_function(X), expected[f"{name}_decision"])
        np.testing.assert_array_equal(model.nonconformity(X), expected[f"{name}_nonconformity"])
        np.testing.assert_array_equal(model.predict(X).astype(str), expected[f"{name}_predict"])
        predictor = load_predictor(folder / f"{name}_{tag}.npz")
        np.testing.assert_array_equal(predictor.decision_function(X), expected[f"{name}_decision"])
        np.testing.assert_array_equal(predictor.novelty_score(X), model.novelty_score(X))
        model.partial_fit(expected["X_add"], expected["y_add"])
        after = expected[f"{name}_after_partial_fit"]
    np.testing.assert_array_equal(model.decision_function(X), after)
