"""A corpus of damaged model files: every one refused with a ModelFileError naming the file.

Complements ``tests/models/test_persistence.py`` (owned by the persistence module) with the
damages a model file meets: truncation, bit flips, wrong versions, oversized header claims
and arrays, mismatched shapes, pickle-bearing archives and a zip-bomb-like member. The model
is trained on signatures of the real UW crops shipped in ``tests/data/uw``.
"""

from __future__ import annotations

import io
import json
import pickle
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fuzz import targets

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.errors import ModelFileError
from rgbd_rbf.models.persistence import FORMAT_VERSION

pytestmark = pytest.mark.real


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    x, y = targets.real_signatures()
    model = RBFSetClassifier().fit(x, y)
    path = save_model(model, tmp_path_factory.mktemp("model") / "good.npz")
    return path, model, x


def _arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as npz:
        return {name: npz[name] for name in npz.files}


def _write(path: Path, arrays: dict[str, np.ndarray], compressed: bool = False) -> Path:
    (np.savez_compressed if compressed else np.savez)(path, **arrays)
    return path


def _with_header(arrays: dict[str, np.ndarray], **entries) -> dict[str, np.ndarray]:
    header = json.loads(arrays["header"].tobytes())
    header.update(entries)
    return {**arrays, "header": np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)}


def _refused(path: Path, match: str = "") -> ModelFileError:
    with pytest.raises(ModelFileError, match=rf"{path.name}: .*{match}") as info:
        load_model(path)
    return info.value


def _peak_while_refused(path: Path) -> int:
    """Bytes traced at the peak while `load_model` refuses ``path``."""
    tracemalloc.start()
    try:
        _refused(path)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_the_good_file_loads(saved):
    path, model, x = saved
    assert np.array_equal(load_model(path).predict(x), model.predict(x))


def test_loading_never_unpickles(saved, tmp_path, monkeypatch):
    import pickle

    calls = []

    def spy(*args, **kwargs):
        calls.append(args)
        raise AssertionError("unpickling attempted")

    monkeypatch.setattr(pickle, "load", spy)
    monkeypatch.setattr(pickle, "loads", spy)
    monkeypatch.setattr(pickle, "Unpickler", spy)
    load_model(saved[0])
    evil = io.BytesIO()
    np.savez(evil, header=np.array([{"a": 1}], dtype=object), allow_pickle=True)
    (tmp_path / "evil.npz").write_bytes(evil.getvalue())
    _refused(tmp_path / "evil.npz", "never unpickled")
    assert calls == []


@pytest.mark.parametrize("keep", [0, 1, 4, 22, 100, 0.25, 0.5, 0.9, 0.999, -1])
def test_truncated(saved, tmp_path, keep):
    raw = saved[0].read_bytes()
    n = keep if isinstance(keep, int) and keep >= 0 else int(len(raw) * keep) if keep > 0 else -1
    cut = tmp_path / "cut.npz"
    cut.write_bytes(raw[:n])
    _refused(cut)


def test_bit_flips_never_give_another_model(saved, tmp_path):
    """150 random single-bit flips: refused, or (a flip in a field nobody reads) the same model."""
    path, model, x = saved
    raw = path.read_bytes()
    expected = model.decision_function(x)
    rng = np.random.default_rng(8)
    flipped = tmp_path / "flip.npz"
    n_refused = 0
    for pos in rng.integers(0, len(raw), 150):
        damaged = bytearray(raw)
        damaged[pos] ^= 1 << int(rng.integers(0, 8))
        flipped.write_bytes(bytes(damaged))
        try:
            again = load_model(flipped)
        except ModelFileError as err:
            assert "flip.npz" in str(err)
            n_refused += 1
            continue
        assert np.array_equal(again.decision_function(x), expected), f"flip at byte {pos}"
    assert n_refused > 100


@pytest.mark.parametrize(
    ("entries", "match"),
    [
        ({"format_version": FORMAT_VERSION + 1}, f"format version {FORMAT_VERSION + 1}"),
        ({"format_version": 0}, "bad format_version 0"),
        ({"format_version": "1"}, "bad format_version '1'"),
        ({"format_version": True}, "bad format_version True"),
        ({"format": "sklearn-pickle"}, "not an rgbd-rbf model file"),
        ({"estimator": "os.system"}, "not an RBFSetClassifier"),
        ({"surprise": 1}, "unexpected"),
    ],
)
def test_wrong_version_or_format(saved, tmp_path, entries, match):
    _refused(_write(tmp_path / "v.npz", _with_header(_arrays(saved[0]), **entries)), match)


def test_header_not_json(saved, tmp_path):
    arrays = {**_arrays(saved[0]), "header": np.frombuffer(b"{not json", dtype=np.uint8)}
    _refused(_write(tmp_path / "j.npz", arrays), "cannot be read")


@pytest.mark.parametrize(
    "entries",
    [
        {"n_nodes": [[10**9] * 1] * 4},  # node counts the arrays do not hold
        {"n_features_in": 10**12},
        {"classes": [f"c{i}" for i in range(20_000)]},
        {"sigma": [[-1.0]] * 4},
        {"groups": [list(range(10**5))]},
    ],
)
def test_oversized_or_inconsistent_header_claims(saved, tmp_path, entries):
    path = _write(tmp_path / "claim.npz", _with_header(_arrays(saved[0]), **entries))
    peak = _peak_while_refused(path)
    assert peak < 64 << 20


def _npy_member(shape: tuple[int, ...], data: bytes, dtype: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": dtype, "fortran_order": False, "shape": shape}
    )
    return buf.getvalue() + data


def _replace_member(src: Path, dst: Path, name: str, payload: bytes, deflate=False) -> Path:
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for info in zin.infolist():
            if info.filename != name:
                zout.writestr(info, zin.read(info))
        method = zipfile.ZIP_DEFLATED if deflate else zipfile.ZIP_STORED
        zout.writestr(name, payload, compress_type=method)
    return dst


def test_array_header_claiming_terabytes(saved, tmp_path):
    big = _npy_member((10**12,), b"\x00" * 64)
    _refused(_replace_member(saved[0], tmp_path / "tb.npz", "weights_0_0.npy", big))


def test_array_header_claiming_more_than_the_file_allocates_nothing(saved, tmp_path):
    lying = _npy_member((10**8,), b"\x00" * 64)  # 800 MB claimed, 64 bytes present
    path = _replace_member(saved[0], tmp_path / "lie.npz", "weights_0_0.npy", lying)
    peak = _peak_while_refused(path)
    assert peak < 64 << 20


def test_zip_bomb_member_is_not_inflated(saved, tmp_path):
    bomb = _npy_member((8 << 20,), bytes(64 << 20))  # 64 MiB of zeros, ~64 KiB deflated
    path = _replace_member(saved[0], tmp_path / "bomb.npz", "zzz.npy", bomb, deflate=True)
    assert path.stat().st_size < 1 << 20
    peak = _peak_while_refused(path)
    assert peak < 16 << 20


def test_member_that_is_not_npy(saved, tmp_path):
    # found by atheris (fuzz/run.py model, 118,312th input): NpzFile returns raw bytes for a
    # member whose content lacks the .npy magic, and _network asks it for .dtype
    path = _replace_member(saved[0], tmp_path / "raw.npz", "centers_0_0.npy", b"\x00" * 64)
    _refused(path)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda a: a.update(centers_0_0=a["centers_0_0"][:, :-1]), "centers_0_0 is float64"),
        (lambda a: a.update(weights_0_0=a["weights_0_0"][:-1]), "weights_0_0 is float64"),
        (lambda a: a.update(centers_0_0=a["centers_0_0"].astype(np.float32)), "the header says"),
        (lambda a: a.update(weights_1_0=a["weights_1_0"] * np.nan), "NaN or infinite"),
        (lambda a: a.pop("weights_2_0"), "missing or unexpected"),
        (lambda a: a.update(extra=np.zeros(3)), "missing or unexpected"),
        (lambda a: a.update(header=a["header"].astype(np.int16)), "not a uint8 JSON"),
    ],
)
def test_mismatched_shapes_and_entries(saved, tmp_path, change, match):
    arrays = _arrays(saved[0])
    change(arrays)
    _refused(_write(tmp_path / "shape.npz", arrays, compressed=True), match)


class _Exploit:
    """Unpickling this would create a marker file: it must never happen."""

    marker: Path

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_pickle_bearing_npz_is_refused_without_running_it(saved, tmp_path):
    _Exploit.marker = tmp_path / "pwned"
    evil = np.empty(1, dtype=object)
    evil[0] = _Exploit()
    arrays = {**_arrays(saved[0]), "centers_0_0": evil}
    path = tmp_path / "evil.npz"
    np.savez(path, allow_pickle=True, **arrays)
    _refused(path, "cannot be read")
    header_evil = tmp_path / "evil_header.npz"
    np.savez(header_evil, allow_pickle=True, header=evil)
    _refused(header_evil)
    assert not _Exploit.marker.exists()


def test_a_bare_pickle_is_refused_without_running_it(tmp_path):
    _Exploit.marker = tmp_path / "pwned"
    path = tmp_path / "model.pkl"
    path.write_bytes(pickle.dumps(_Exploit()))
    _refused(path)
    assert not _Exploit.marker.exists()


@pytest.mark.parametrize("content", [b"", b"PK\x05\x06" + bytes(18), b"\x93NUMPY", b"{}"])
def test_empty_or_foreign_files(tmp_path, content):
    path = tmp_path / "odd.npz"
    path.write_bytes(content)
    _refused(path)


def test_missing_file_and_directory(tmp_path):
    _refused(tmp_path / "absent.npz")
    folder = tmp_path / "dir.npz"
    folder.mkdir()
    _refused(folder)
