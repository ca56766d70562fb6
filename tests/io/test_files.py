"""Atomic writes: the user's umask (not mkstemp's private 0600), nothing half-written on a
failure, and the file the user named in the error (never the temporary one)."""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf import RBFSetClassifier, save_model
from rgbd_rbf.datasets import FeatureCache
from rgbd_rbf.datasets.cache import FeatureTable
from rgbd_rbf.datasets.manifest import ManifestReport, ManifestRow, write_manifest
from rgbd_rbf.io import CameraIntrinsics, PointCloud, write_pcd, write_ply
from rgbd_rbf.io._files import atomic_write
from rgbd_rbf.io.intrinsics import write_intrinsics

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX permission bits")


@pytest.fixture
def umask():
    """Set the process umask for one test, restoring it after."""
    saved = os.umask(0o022)
    os.umask(saved)

    def set_mask(mask: int) -> None:
        os.umask(mask)

    yield set_mask
    os.umask(saved)


def _cloud() -> PointCloud:
    xyz = np.array([[0.0, 0.1, 1.0], [0.2, 0.3, 2.0]], dtype=np.float32)
    return PointCloud(xyz, np.array([[255, 0, 0], [0, 255, 0]], dtype=np.uint8))


def _table() -> FeatureTable:
    n = 2
    return FeatureTable(
        X=np.arange(24, dtype=np.float64).reshape(n, 12),
        labels=np.array(["a", "b"]),
        objects=np.array(["a_1", "b_1"]),
        views=np.array(["1", "1"]),
        splits=np.array(["train", "train"]),
        paths=np.array(["a.pcd", "b.pcd"]),
        lines=np.array([2, 3]),
        report=ManifestReport("m.csv"),
    )


def _model() -> RBFSetClassifier:
    return RBFSetClassifier().fit([[0.0], [1.0]], ["a", "a"])


# every writer of the library: each goes through atomic_write
WRITERS = {
    "atomic_write": lambda p: atomic_write(p, lambda f: f.write(b"x")),
    "save_model": lambda p: save_model(_model(), p),
    "write_pcd binary": lambda p: write_pcd(p, _cloud()),
    "write_pcd ascii": lambda p: write_pcd(p, _cloud(), data="ascii"),
    "write_ply": lambda p: write_ply(p, _cloud()),
    "write_intrinsics": lambda p: write_intrinsics(p, CameraIntrinsics(525.0, 525.0, 2.0, 1.5)),
    "write_manifest": lambda p: write_manifest([ManifestRow(p.parent / "a.pcd", "cup")], p),
    "FeatureTable.save": lambda p: _table().save(p),
}


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("name", sorted(WRITERS))
@pytest.mark.parametrize(("mask", "expected"), [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_writers_create_files_with_the_umask(tmp_path, umask, name, mask, expected):
    umask(mask)
    path = tmp_path / "out.file"
    WRITERS[name](path)
    assert _mode(path) == expected
    assert [p.name for p in tmp_path.iterdir()] == ["out.file"]  # no temporary left behind


def test_cache_entries_follow_the_umask(tmp_path, umask):
    umask(0o022)
    cache = FeatureCache(tmp_path / "cache")
    cache.put("ab" * 32, np.arange(12, dtype=np.float64))
    (entry,) = (tmp_path / "cache").rglob("*.npy")
    assert _mode(entry) == 0o644
    assert np.array_equal(cache.get("ab" * 32), np.arange(12, dtype=np.float64))


def test_replacing_a_file_gives_the_new_file_the_umask(tmp_path, umask):
    path = tmp_path / "old.bin"
    path.write_bytes(b"old")
    path.chmod(0o600)
    umask(0o022)
    atomic_write(path, lambda f: f.write(b"new"))
    assert path.read_bytes() == b"new"
    assert _mode(path) == 0o644


def test_a_name_collision_takes_another_name(tmp_path, monkeypatch):
    names = iter(["taken", "taken", "free"])
    monkeypatch.setattr("rgbd_rbf.io._files.secrets.token_hex", lambda n: next(names))
    (tmp_path / ".out.bin.taken.tmp").write_bytes(b"someone else's")
    atomic_write(tmp_path / "out.bin", lambda f: f.write(b"mine"))
    assert (tmp_path / "out.bin").read_bytes() == b"mine"
    assert (tmp_path / ".out.bin.taken.tmp").read_bytes() == b"someone else's"


def test_no_free_temporary_name_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setattr("rgbd_rbf.io._files.secrets.token_hex", lambda n: "taken")
    (tmp_path / ".out.bin.taken.tmp").write_bytes(b"")
    with pytest.raises(FileExistsError, match=r"no free temporary name for out\.bin"):
        atomic_write(tmp_path / "out.bin", lambda f: f.write(b"x"))


def test_a_failed_write_leaves_nothing(tmp_path):
    def fail(handle):
        handle.write(b"half")
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError, match="disk on fire"):
        atomic_write(tmp_path / "out.bin", fail)
    assert list(tmp_path.iterdir()) == []


def _disk_full(handle):
    handle.write(b"half")
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_disk_full_names_the_file_and_keeps_the_previous_one(tmp_path):
    path = tmp_path / "model.npz"
    path.write_bytes(b"the previous model")
    with pytest.raises(OSError, match=r"not written \(No space left on device\)") as caught:
        atomic_write(path, _disk_full)
    assert caught.value.errno == errno.ENOSPC and caught.value.filename == str(path)
    assert path.read_bytes() == b"the previous model"
    assert [p.name for p in tmp_path.iterdir()] == ["model.npz"]  # no temporary left


def test_disk_full_on_fsync_or_rename_names_the_file(tmp_path, monkeypatch):
    def full(*_args):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    for where in ("fsync", "replace"):
        monkeypatch.setattr(f"rgbd_rbf.io._files.os.{where}", full)
        with pytest.raises(OSError, match="No space left") as caught:
            atomic_write(tmp_path / "out.bin", lambda f: f.write(b"x"))
        assert caught.value.filename == str(tmp_path / "out.bin")
        monkeypatch.undo()
        assert list(tmp_path.iterdir()) == []


def test_onto_a_folder_names_the_folder_not_the_temporary_file(tmp_path):
    folder = tmp_path / "taken"
    folder.mkdir()
    with pytest.raises(IsADirectoryError) as caught:
        atomic_write(folder, lambda f: f.write(b"x"))
    assert caught.value.filename == str(folder) and ".tmp" not in str(caught.value)
    assert list(tmp_path.iterdir()) == [folder] and list(folder.iterdir()) == []


def test_a_folder_that_refuses_new_files_is_named_by_the_target(tmp_path, monkeypatch):
    def refuse(name, *_args):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), name)

    monkeypatch.setattr("rgbd_rbf.io._files.os.open", refuse)
    with pytest.raises(PermissionError, match="Permission denied") as caught:
        atomic_write(tmp_path / "out.bin", lambda f: f.write(b"x"))
    assert caught.value.filename == str(tmp_path / "out.bin")


def test_our_own_errors_pass_unchanged(tmp_path):
    from rgbd_rbf.errors import FileFormatError

    def bad(_handle):
        raise FileFormatError("cloud.pcd", "cannot encode")

    with pytest.raises(FileFormatError, match=r"^cloud\.pcd: cannot encode$"):
        atomic_write(tmp_path / "out.pcd", bad)


def test_same_file_finds_links_and_other_spellings(tmp_path):
    from rgbd_rbf.io import same_file

    frame = tmp_path / "frame.pcd"
    frame.write_bytes(b"x")
    (tmp_path / "hard.pcd").hardlink_to(frame)
    (tmp_path / "soft.pcd").symlink_to(frame)
    (tmp_path / "dangling.pcd").symlink_to(tmp_path / "gone.pcd")
    listed = [tmp_path / "missing.pcd", frame]
    for spelling in ("hard.pcd", "soft.pcd", "./frame.pcd"):
        assert same_file(tmp_path / spelling, listed) == frame
    assert same_file(tmp_path / "dangling.pcd", listed) is None
    assert same_file(tmp_path / "new.csv", listed) is None
    other = tmp_path / "other.pcd"
    other.write_bytes(b"x")  # same bytes, another file
    assert same_file(other, listed) is None
