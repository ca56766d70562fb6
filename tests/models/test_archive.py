"""The model file's archive reader: sizes checked, header decoded first, one-line errors."""

import json
import zipfile

import numpy as np
import pytest

from rgbd_rbf.errors import ModelFileError
from rgbd_rbf.models._archive import read_archive


def _decode(path, raw):
    return json.loads(raw.tobytes())


def _write(path, **arrays):
    np.savez(path, header=np.frombuffer(b'{"k": 1}', np.uint8), **arrays)
    return path


def test_reads_the_header_then_every_other_member(tmp_path):
    header, arrays = read_archive(_write(tmp_path / "m.npz", a=np.arange(4.0)), _decode)
    assert header == {"k": 1}
    assert sorted(arrays) == ["a"] and arrays["a"].tolist() == [0.0, 1.0, 2.0, 3.0]


def test_a_header_the_decoder_refuses_stops_the_read(tmp_path):
    path = _write(tmp_path / "m.npz", a=np.arange(4.0))
    calls = []

    def refuse(p, raw):
        calls.append(p)
        raise ModelFileError(p, "not ours")

    with pytest.raises(ModelFileError, match="not ours"):
        read_archive(path, refuse)
    assert calls == [path]


def test_an_object_array_is_refused_unread(tmp_path):
    path = tmp_path / "m.npz"
    np.savez(path, header=np.frombuffer(b"{}", np.uint8), a=np.array([{"x": 1}], dtype=object))
    with pytest.raises(ModelFileError, match="never unpickled"):
        read_archive(path, _decode)


def test_no_header_member_and_not_a_zip_are_named(tmp_path):
    with zipfile.ZipFile(tmp_path / "h.npz", "w") as zf:
        zf.writestr("a.npy", b"")
    with pytest.raises(ModelFileError, match="no 'header' entry"):
        read_archive(tmp_path / "h.npz", _decode)
    (tmp_path / "t.npz").write_bytes(b"plain text, not a zip")
    with pytest.raises(ModelFileError, match=r"not an \.npz archive"):
        read_archive(tmp_path / "t.npz", _decode)


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(ModelFileError, match="no such file"):
        read_archive(tmp_path / "none.npz", _decode)
