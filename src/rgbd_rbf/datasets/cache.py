"""Signatures of a whole manifest, cached on disk so that a second run does not recompute.

Each cached signature is one small ``.npy`` file named by a SHA-256 key over the content of
every file the object is read from (the crop and its siblings, the depth and colour images, the
intrinsics JSON), the row's region/coords/intrinsics/encoding, the feature settings, the box
segmentation parameters, the library version and, for a ``segment:`` region, the frame's whole
default segmentation (the code can change it without a new version). A changed file, setting,
version or segmentation is a different key, so stale entries are never read; they are only left
behind (delete the folder to reclaim the space). Entries are written to a temporary file and
renamed (``os.replace``), so concurrent writers never leave a half-written entry; a corrupt entry
is recomputed.

Cache folder: ``$RGBD_RBF_CACHE`` if set, else ``$XDG_CACHE_HOME/rgbd-rbf``, else
``~/.cache/rgbd-rbf``; or pass ``cache=`` a folder.

`compute_features` is the one path for a table, in this process (``n_jobs=None``), on joblib
worker processes (``n_jobs=N``) or on a Dask cluster (``client=``): the rows are computed by the
same function (`row_signature`, through the cache) and the table is the same, row for row, bit
for bit. `FeatureTable` and `FeatureSettings` live in `rgbd_rbf.datasets.table` (and are
importable from here too).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf._runtime.cachedir import cache_root
from rgbd_rbf._runtime.limits import check_readable
from rgbd_rbf._runtime.workers import map_tasks, n_workers
from rgbd_rbf._version import __version__
from rgbd_rbf.errors import InputError
from rgbd_rbf.io import atomic_write

from .manifest import (
    Manifest,
    ManifestReport,
    ManifestRow,
    RowProblem,
    load_manifest,
    resolve_intrinsics_path,
)
from .samples import BOX_SEGMENTATION, load_object
from .segmented import segmentation_digest
from .table import (
    DEFAULT_SETTINGS,
    PAPER_SETTINGS,
    FeatureSettings,
    FeatureTable,
    read_feature_table,
)

__all__ = [
    "DEFAULT_SETTINGS",
    "PAPER_SETTINGS",
    "FeatureCache",
    "FeatureSettings",
    "FeatureTable",
    "compute_features",
    "default_cache_dir",
    "read_feature_table",
    "row_files",
    "row_signature",
    "split_features",
]

CACHE_FORMAT = 1
_MAX_ENTRY_BYTES = 1024  # a (12,) float64 .npy file is 224 bytes

# tasks per worker when the rows run on several: more balance the load, fewer cost less overhead
_CHUNKS_PER_WORKER = 4


def default_cache_dir() -> Path:
    """Return the cache folder (``$RGBD_RBF_CACHE``, else ``~/.cache/rgbd-rbf``).

    Examples
    --------
    >>> from rgbd_rbf._runtime.cachedir import cache_root
    >>> default_cache_dir() == cache_root()
    True
    """
    return cache_root()


class FeatureCache:
    """Signatures on disk, one ``.npy`` per key, written atomically.

    Parameters
    ----------
    folder : str or path-like, optional
        Default :func:`default_cache_dir`.

    Examples
    --------
    >>> import tempfile
    >>> cache = FeatureCache(tempfile.mkdtemp())
    >>> cache.put("ab" * 32, np.arange(12.0))
    >>> cache.get("ab" * 32)[:3].tolist(), cache.get("cd" * 32)
    ([0.0, 1.0, 2.0], None)
    """

    def __init__(self, folder: str | os.PathLike[str] | None = None) -> None:
        self.folder = Path(folder) if folder is not None else default_cache_dir()

    def _entry(self, key: str) -> Path:
        return self.folder / "signatures" / key[:2] / f"{key}.npy"

    def get(self, key: str, width: int = 12) -> np.ndarray | None:
        """Return the cached ``(width,)`` signature, or None when absent or unreadable.

        Examples
        --------
        >>> import tempfile
        >>> FeatureCache(tempfile.mkdtemp()).get("00" * 32) is None
        True
        """
        try:  # a named pipe or device in the cache folder is unreadable too (an OSError)
            entry = check_readable(self._entry(key), max_bytes=_MAX_ENTRY_BYTES)
            value: np.ndarray = np.load(entry, allow_pickle=False)
        except (OSError, ValueError, EOFError):
            return None
        if value.shape != (width,) or value.dtype != np.float64:
            return None
        return value

    def problem(self) -> str | None:
        """Say why signatures cannot be stored here (None when they can), trying once.

        Examples
        --------
        >>> import tempfile
        >>> FeatureCache(tempfile.mkdtemp()).problem() is None
        True
        >>> FeatureCache("/dev/null/cache").problem()
        '/dev/null/cache/signatures: Not a directory'
        """
        folder = self.folder / "signatures"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write(folder / ".probe", lambda out: out.write(b""))
        except OSError as err:  # the system's own words, not the writer's "not written (…)"
            reason = os.strerror(err.errno) if err.errno else str(err)
            return f"{err.filename or folder}: {reason}"
        return None

    def put(self, key: str, value: np.ndarray) -> None:
        """Store a ``(12,)`` or, with the surface cues, ``(17,)`` signature (file + rename).

        Examples
        --------
        >>> import tempfile
        >>> cache = FeatureCache(tempfile.mkdtemp())
        >>> cache.put("ef" * 32, np.full(12, 0.5))
        >>> float(cache.get("ef" * 32)[0])
        0.5
        """
        entry = self._entry(key)
        entry.parent.mkdir(parents=True, exist_ok=True)
        array = np.asarray(value, dtype=np.float64)
        atomic_write(entry, lambda out: np.save(out, array, allow_pickle=False))


_DIGESTS: dict[tuple[str, int, int], bytes] = {}


def _file_digest(path: Path) -> bytes:
    stat = path.stat()
    memo = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if memo not in _DIGESTS:
        digest = hashlib.sha256()
        with path.open("rb") as handle:
            # chunked by hand: hashlib.file_digest needs Python 3.11
            for chunk in iter(lambda: handle.read(1 << 20), b""):
                digest.update(chunk)
        _DIGESTS[memo] = digest.digest()
    return _DIGESTS[memo]


def row_files(row: ManifestRow, base: Path) -> list[Path]:
    """Return the existing files one row's signature is read from (``base``: the manifest's folder).

    Its path; a UW crop's depth, mask and location siblings; its colour image and intrinsics
    file. Its cache key digests them, and ``rgbd-rbf manifest`` never writes over one.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> m = load_sample_manifest()
    >>> [p.name.split("_")[-1] for p in row_files(m.rows[0], m.path.parent)]
    ['crop.png', 'depthcrop.png', 'maskcrop.png', 'loc.txt']
    """
    files = [row.path]
    if row.kind == "uw-crop":
        stem = row.path.name[: -len("_crop.png")]
        siblings = [row.path.with_name(stem + s) for s in ("_depthcrop.png", "_maskcrop.png")]
        files += [*siblings, row.path.with_name(stem + "_loc.txt")]
    if row.color is not None:
        files.append(row.color)
    intrinsics = resolve_intrinsics_path(row, base)
    if intrinsics is not None:
        files.append(intrinsics)
    return [f for f in files if f.is_file()]


def cache_key(row: ManifestRow, settings: FeatureSettings, base: Path) -> str:
    """Return the SHA-256 hex key of one row's signature (file content + everything that matters).

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> m = load_sample_manifest()
    >>> len(cache_key(m.rows[0], DEFAULT_SETTINGS, m.path.parent))
    64
    """
    spec = {
        "format": CACHE_FORMAT,
        "version": __version__,
        "settings": settings.entry(),  # as before the surface cues when they are off
        "kind": row.kind,
        "region": row.region,
        "coords": row.coords.lower(),
        "intrinsics": row.intrinsics.lower() if resolve_intrinsics_path(row, base) is None else "",
        "encoding": row.depth_encoding.lower(),
        "box": BOX_SEGMENTATION if row.kind.endswith("-box") else None,
    }
    if settings.surface:  # the cues' neighbours: ties to the earlier sample, not cKDTree's order
        spec["surface_neighbours"] = "stable"
    if row.kind == "segmented-frame":  # the region's points are what the segmentation gives
        spec["segmentation"] = segmentation_digest(row.path)
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True).encode())
    for path in row_files(row, base):
        digest.update(_file_digest(path))
    return digest.hexdigest()


def row_signature(row: ManifestRow, settings: FeatureSettings, base: Path) -> np.ndarray:
    """Read one row's object and compute its ``(settings.width,)`` float64 signature (no cache).

    With ``settings.surface``, the five surface cues of the same points follow the twelve.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> m = load_sample_manifest()
    >>> row_signature(m.rows[0], DEFAULT_SETTINGS, m.path.parent).shape
    (12,)
    """
    from rgbd_rbf.features import compute_signature  # here: features loads numba (~0.8 s)

    points, colors = load_object(row, clean=settings.clean, base=base)
    signature = compute_signature(points, colors, units=settings.units, colour=settings.colour)
    if settings.surface:
        from rgbd_rbf.features.surface import region_surface_cues

        signature = np.concatenate([signature, region_surface_cues(points)])
    return np.asarray(signature, dtype=np.float64)


def _as_cache(cache: bool | str | os.PathLike[str] | FeatureCache | None) -> FeatureCache | None:
    if cache is None or cache is False:
        return None
    if cache is True:
        return FeatureCache()
    return cache if isinstance(cache, FeatureCache) else FeatureCache(cache)


def _progress(total: int, enabled: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        desc="signatures",
        unit="obj",
        disable=not (enabled and sys.stderr.isatty()),
        leave=False,
    )


def compute_features(
    manifest: Manifest | str | os.PathLike[str],
    *,
    settings: FeatureSettings = DEFAULT_SETTINGS,
    cache: bool | str | os.PathLike[str] | FeatureCache | None = True,
    progress: bool = True,
    strict: bool = False,
    n_jobs: int | None = None,
    client: Any = None,
) -> FeatureTable:
    """Compute the signatures of every object of a manifest, from the cache where possible.

    Parameters
    ----------
    manifest : Manifest or path-like
        A manifest, or its CSV file (read with :func:`~rgbd_rbf.datasets.load_manifest`).
    settings : FeatureSettings
        :data:`DEFAULT_SETTINGS` or :data:`PAPER_SETTINGS` (or your own).
    cache : bool, path-like or FeatureCache
        True: the default cache folder; False/None: no cache; a folder or a cache object.
    progress : bool
        Show a progress bar of the objects done (only when stderr is a terminal).
    strict : bool
        Bad rows (manifest or unreadable object) raise instead of being skipped and counted.
    n_jobs : int, optional
        joblib worker processes (``-1``: every core). None or 1: in this process. The rows are
        cut into a few chunks per worker; the workers read and write the cache themselves
        (entries are written atomically, so they never clash).
    client : distributed.Client, optional
        Compute on this Dask cluster instead (see :func:`rgbd_rbf.models.parallel.dask_client`;
        needs the extra ``rgbd-rbf[dask]``; workers must see the manifest's files at the same
        paths). ``n_jobs`` is then ignored.

    Returns
    -------
    FeatureTable
        The same table whichever ``n_jobs``/``client``: same rows, order, numbers and
        skipped rows.

    Raises
    ------
    InputError
        ``strict`` and a bad row (message names manifest and line), a bad manifest, or a bad
        ``n_jobs``.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> table.X.shape[1], len(table) == len(load_sample_manifest())
    (12, True)
    >>> again = compute_features(load_sample_manifest(), cache=False, progress=False, n_jobs=1)
    >>> bool((again.X == table.X).all())
    True
    """
    workers = n_workers(n_jobs, client)
    if not isinstance(manifest, Manifest):
        manifest = load_manifest(manifest, strict=strict)
    rows, base, store = list(manifest.rows), manifest.path.parent, _as_cache(cache)
    with _progress(len(rows), progress) as bar:
        if workers == 1 and client is None:
            results = [
                _serial_row(row, settings, base, store, strict, manifest.path, bar) for row in rows
            ]
        else:
            results = _worker_rows(rows, (settings, base, store), workers, client, bar)
    return _table(manifest, results, settings, strict)


def split_features(
    manifest: Manifest | str | os.PathLike[str], split: str | None, **options: Any
) -> FeatureTable:
    """`compute_features` of a manifest, then the rows of one split (``train``, ``test``, …).

    ``options`` are those of `compute_features`. An empty split is an `InputError` naming
    the manifest, so a training or an evaluation never runs on nothing.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> options = {"cache": False, "progress": False}
    >>> len(split_features(load_sample_manifest(), "test", **options))
    26
    >>> split_features(load_sample_manifest(), "dev", **options)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    rgbd_rbf.errors.InputError: ...manifest.csv: no object in split 'dev'
    """
    chosen = compute_features(manifest, **options).select(split)
    if len(chosen) == 0:
        name = manifest.path if isinstance(manifest, Manifest) else manifest
        raise InputError(f"{name}: no object in split {split!r}")
    return chosen


_Result = tuple[np.ndarray | None, str | None]  # a signature, or why the row has none


def _cached_signature(
    row: ManifestRow, settings: FeatureSettings, base: Path, store: FeatureCache | None
) -> np.ndarray:
    """One row's signature: from the cache when there, else computed (and stored)."""
    key = cache_key(row, settings, base) if store is not None else ""
    value = store.get(key, settings.width) if store is not None else None
    if value is None:
        value = row_signature(row, settings, base)
        if store is not None:
            with contextlib.suppress(OSError):  # the cache saves time; a full disk is no bad row
                store.put(key, value)
    return value


def _serial_row(
    row: ManifestRow,
    settings: FeatureSettings,
    base: Path,
    store: FeatureCache | None,
    strict: bool,
    manifest_path: Path,
    bar: Any,
) -> _Result:
    """`_cached_signature` in this process; with ``strict`` the first bad row stops the run."""
    try:
        result: _Result = (_cached_signature(row, settings, base, store), None)
    except (InputError, OSError) as err:
        if strict:
            raise InputError(f"{manifest_path}: line {row.line}: {err}") from err
        result = (None, str(err))
    bar.update(1)
    return result


def _signature_chunk(
    rows: list[ManifestRow], settings: FeatureSettings, base: Path, folder: str | None
) -> list[_Result]:
    """Run a worker's task: some rows' `_cached_signature` (errors as text, to travel)."""
    store = FeatureCache(folder) if folder is not None else None
    out: list[_Result] = []
    for row in rows:
        try:
            out.append((_cached_signature(row, settings, base, store), None))
        except (InputError, OSError) as err:
            out.append((None, str(err)))
    return out


def _worker_rows(
    rows: list[ManifestRow],
    job: tuple[FeatureSettings, Path, FeatureCache | None],
    workers: int,
    client: Any,
    bar: Any,
) -> list[_Result]:
    """Every row's result from tasks of a few rows each, on joblib processes or Dask."""
    settings, base, store = job
    chunks = _chunks(rows, workers * _CHUNKS_PER_WORKER)
    shared = (settings, base, None if store is None else str(store.folder))

    def done(part: list[_Result]) -> None:
        bar.update(len(part))

    parts = map_tasks(_signature_chunk, chunks, shared, workers, client, done)
    return [r for part in parts for r in part]


def _chunks(rows: list[ManifestRow], n_chunks: int) -> list[list[ManifestRow]]:
    size = max(1, -(-len(rows) // max(1, n_chunks)))
    return [rows[i : i + size] for i in range(0, len(rows), size)]


def _table(
    manifest: Manifest, results: list[_Result], settings: FeatureSettings, strict: bool
) -> FeatureTable:
    """Build the table of the rows that gave a signature; report (or raise) the others."""
    base = manifest.path.parent
    report = ManifestReport(
        manifest.report.path, manifest.report.n_rows, list(manifest.report.problems)
    )
    kept: list[ManifestRow] = []
    values: list[np.ndarray] = []
    for row, (value, error) in zip(manifest.rows, results, strict=True):
        if value is None:
            if strict:
                raise InputError(f"{manifest.path}: line {row.line}: {error}")
            report.problems.append(RowProblem(row.line, str(error)))
            continue
        kept.append(row)
        values.append(value)

    def column(get: Callable[[ManifestRow], Any]) -> np.ndarray:
        return np.array([get(r) for r in kept], dtype=str)

    return FeatureTable(
        np.array(values, dtype=np.float64).reshape(-1, settings.width),
        column(lambda r: r.label),
        column(lambda r: r.object),
        column(lambda r: r.view),
        column(lambda r: r.split),
        column(lambda r: r.cells(base)["path"]),
        np.array([r.line for r in kept], dtype=np.int64),
        report,
        settings,
    )
