"""SIGKILL a process at random points while it saves: the file is the old one or the new one.

A forked child rewrites one file in a loop, alternating two complete versions (A, B); the test
kills it after a random delay, then reads the file: it must be exactly A or exactly B — never
partial, never missing. ``RGBD_RBF_KILLS`` sets the number of kills per kind: 30 by default (CI),
``RGBD_RBF_KILLS=100`` for the full run of RELIABILITY.md. Kinds: models (``save_model``), feature
cache entries (``FeatureCache.put``), feature tables (``FeatureTable.save``), point clouds
(``write_pcd``, three encodings) and PLY (``write_ply``). The cache is also written by several
processes at once while it is read.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from fuzz import targets

from rgbd_rbf import RBFSetClassifier, load_model, save_model
from rgbd_rbf.datasets import FeatureCache, read_feature_table
from rgbd_rbf.datasets.cache import FeatureTable
from rgbd_rbf.datasets.manifest import ManifestReport
from rgbd_rbf.io import PointCloud, read_pcd, read_ply, write_pcd, write_ply

KILLS = int(os.environ.get("RGBD_RBF_KILLS", "30"))

pytestmark = pytest.mark.skipif(
    "fork" not in multiprocessing.get_all_start_methods(), reason="needs fork (POSIX)"
)


def _writer(save, versions, path: Path, ready, done) -> None:
    """Child: save A, B, A, B… over ``path`` forever (until killed), counting saves in ``done``."""
    i = 0
    ready.set()
    while True:
        save(path, versions[i % 2])
        i += 1
        done.value = i


def _kill_loop(save, versions, path: Path, check, seed: int) -> dict[str, int]:
    """Kill the writer KILLS times at random points; ``check(path)`` returns 0 (A) or 1 (B)."""
    ctx = multiprocessing.get_context("fork")
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    save(path, versions[1])
    save(path, versions[0])  # the old file
    one_save = (time.perf_counter() - start) / 2
    seen = [0, 0]
    # Each kill lands after a random number of the child's completed saves (0-3, counted by
    # the child itself, so a slow start cannot shift them) plus a random part of one more
    # save: before, during and between writes, whatever the machine's load.
    k = 0
    # go on past KILLS (up to 5×) until a kill has landed inside a write (a temporary file
    # left behind), so that a fast writer cannot make the test pass without ever being hit
    while k < KILLS or (k < 5 * KILLS and len(list(path.parent.iterdir())) < 2):
        k += 1
        ready, done = ctx.Event(), ctx.Value("i", 0)
        child = ctx.Process(target=_writer, args=(save, versions, path, ready, done), daemon=True)
        child.start()
        ready.wait(5)
        target, deadline = k % 4, time.perf_counter() + 10
        while done.value < target and time.perf_counter() < deadline:
            time.sleep(one_save / 20)
        time.sleep(float(rng.uniform(0, one_save)))
        os.kill(child.pid, signal.SIGKILL)
        child.join()
        assert child.exitcode == -signal.SIGKILL
        seen[check(path)] += 1
    leftovers = [p for p in path.parent.iterdir() if p != path]
    return {"A": seen[0], "B": seen[1], "killed_mid_write": len(leftovers)}


def _assert_varied(stats: dict[str, int]) -> None:
    print("kills:", KILLS, stats)  # shown with pytest -s (figures of RELIABILITY.md)
    # both versions were seen after kills, and some kills hit a write in progress (a temporary
    # file left behind): the kills really landed at different points of the save
    assert stats["A"] > 0 and stats["B"] > 0, stats
    assert stats["killed_mid_write"] > 0, stats


@pytest.mark.real
def test_killed_model_saves(tmp_path):
    x, y = targets.real_signatures()
    models = [RBFSetClassifier().fit(x, y), RBFSetClassifier(sigma_coef=1.0).fit(x, y)]
    expected = [m.decision_function(x) for m in models]

    def check(path: Path) -> int:
        got = load_model(path).decision_function(x)
        matches = [i for i, e in enumerate(expected) if np.array_equal(got, e)]
        assert len(matches) == 1
        return matches[0]

    stats = _kill_loop(lambda p, m: save_model(m, p), models, tmp_path / "model.npz", check, 1)
    _assert_varied(stats)


def test_killed_cache_entries(tmp_path):
    cache = FeatureCache(tmp_path / "cache")
    key = "ab" * 32
    versions = [np.arange(12.0), np.arange(12.0)[::-1] * 1e3]

    def check(_path: Path) -> int:
        got = cache.get(key)
        assert got is not None
        return 0 if np.array_equal(got, versions[0]) else int(np.array_equal(got, versions[1])) or 9

    entry = cache._entry(key)
    entry.parent.mkdir(parents=True)
    stats = _kill_loop(lambda _p, v: cache.put(key, v), versions, entry, check, 2)
    _assert_varied(stats)


def _table(n: int, scale: float) -> FeatureTable:
    rng = np.random.default_rng(n)
    labels = np.array([f"label{i % 3}" for i in range(n)])
    text = np.array([f"v{i}" for i in range(n)])
    return FeatureTable(
        rng.normal(size=(n, 12)) * scale, labels, text, text, np.array(["train"] * n), text,
        np.arange(n), ManifestReport("m.csv", n),
    )  # fmt: skip


def test_killed_feature_table_saves(tmp_path):
    tables = [_table(400, 1.0), _table(700, 1e6)]

    def check(path: Path) -> int:
        got = read_feature_table(path).X
        return next(i for i, t in enumerate(tables) if np.array_equal(got, t.X))

    stats = _kill_loop(lambda p, t: t.save(p), tables, tmp_path / "features.csv", check, 3)
    _assert_varied(stats)


def _clouds() -> list[PointCloud]:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(3000, 3)).astype(np.float32)
    b = rng.normal(size=(60, 80, 3)).astype(np.float32)
    colours = rng.integers(0, 256, size=(60, 80, 3), dtype=np.uint8)
    return [PointCloud(a), PointCloud(b, colours)]


@pytest.mark.parametrize("data", ["binary", "ascii", "binary_compressed"])
def test_killed_pcd_writes(tmp_path, data):
    clouds = _clouds()

    def check(path: Path) -> int:
        got = read_pcd(path).xyz
        return next(i for i, c in enumerate(clouds) if np.array_equal(got, c.xyz))

    save = lambda p, c: write_pcd(p, c, data=data)  # noqa: E731
    _assert_varied(_kill_loop(save, clouds, tmp_path / "cloud.pcd", check, 4))


def test_killed_ply_writes(tmp_path):
    clouds = _clouds()
    flat = [c.xyz.reshape(-1, 3) for c in clouds]

    def check(path: Path) -> int:
        got = read_ply(path).xyz
        return next(i for i, f in enumerate(flat) if np.array_equal(got, f))

    _assert_varied(_kill_loop(write_ply, clouds, tmp_path / "cloud.ply", check, 5))


# ------------------------------------------------------------------ concurrent cache writers


def _cache_writer(folder: Path, keys: list[str], values: list[np.ndarray], seed: int) -> None:
    cache = FeatureCache(folder)
    rng = np.random.default_rng(seed)
    while True:
        k = int(rng.integers(0, len(keys)))
        cache.put(keys[k], values[k])


def test_concurrent_cache_writers_and_readers(tmp_path):
    """Four processes write the same 16 entries (as parallel runs of one manifest would) while
    the test reads them and kills writers at random: every read is None or the right value."""
    ctx = multiprocessing.get_context("fork")
    keys = [f"{i:02x}" * 32 for i in range(16)]
    values = [np.full(12, float(i)) + np.arange(12) for i in range(16)]
    cache = FeatureCache(tmp_path / "cache")
    rng = np.random.default_rng(6)
    writers = []
    hits = 0
    for round_ in range(max(KILLS // 10, 3)):
        while len(writers) < 4:
            args = (cache.folder, keys, values, round_ * 10 + len(writers))
            w = ctx.Process(target=_cache_writer, args=args, daemon=True)
            w.start()
            writers.append(w)
        # read for 50 ms and at least 20 times a round: on a loaded machine 50 ms alone may
        # hold only a few reads (CI saw 27 over a whole run), and the reads are the test
        deadline = time.monotonic() + 0.05
        n_round = 0
        while time.monotonic() < deadline or n_round < 20:
            k = int(rng.integers(0, len(keys)))
            got = cache.get(keys[k])
            assert got is None or np.array_equal(got, values[k])
            n_round += 1
            hits += got is not None
        victim = writers.pop(int(rng.integers(0, len(writers))))
        os.kill(victim.pid, signal.SIGKILL)
        victim.join()
    for w in writers:
        os.kill(w.pid, signal.SIGKILL)
        w.join()
    for key, value in zip(keys, values, strict=True):
        assert np.array_equal(cache.get(key), value)
    # some reads met an entry while writers were replacing it (not only empty misses)
    assert hits > 0
