"""Signatures of a whole manifest, cached on disk so that a second run does not recompute.

Each cached signature is one small ``.npy`` file named by a SHA-256 key over the content of
every file the object is read from (the crop and its siblings, the depth and colour images, the
intrinsics JSON), the row's region/coords/intrinsics/encoding, the feature settings, the box
segmentation parameters and the library version. A changed file, setting or version is a
different key, so stale entries are never read; they are only left behind (delete the folder to
reclaim the space). Entries are written to a temporary file and renamed (``os.replace``), so
concurrent writers never leave a half-written entry; a corrupt entry is recomputed.

Cache folder: ``$RGBD_RBF_CACHE`` if set, else ``$XDG_CACHE_HOME/rgbd-rbf``, else
``~/.cache/rgbd-rbf``; or pass ``cache=`` a folder.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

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
    select_split,
)
from .samples import BOX_SEGMENTATION, load_object

__all__ = [
    "DEFAULT_SETTINGS",
    "PAPER_SETTINGS",
    "FeatureCache",
    "FeatureSettings",
    "FeatureTable",
    "compute_features",
    "default_cache_dir",
    "read_feature_table",
    "row_signature",
]

CACHE_FORMAT = 1


@dataclass(frozen=True)
class FeatureSettings:
    """How signatures are computed.

    Attributes
    ----------
    clean : bool
        Drop flying pixels/background from UW crops before the signature.
    units : {"si", "paper"}
        Metres (default) or the paper's millimetres (Table II).
    colour : {"cartesian", "degrees"}
        Mean colour in the Cartesian HSV cylinder (default) or the paper's (H°, S, V).

    Examples
    --------
    >>> PAPER_SETTINGS
    FeatureSettings(clean=False, units='paper', colour='degrees')
    """

    clean: bool = True
    units: Literal["si", "paper"] = "si"
    colour: Literal["cartesian", "degrees"] = "cartesian"

    def __post_init__(self) -> None:
        if self.units not in ("si", "paper"):
            raise InputError(f"units must be 'si' or 'paper'; got {self.units!r}")
        if self.colour not in ("cartesian", "degrees"):
            raise InputError(f"colour must be 'cartesian' or 'degrees'; got {self.colour!r}")


DEFAULT_SETTINGS = FeatureSettings()
"""The project's defaults: cleaning on, SI units, Cartesian colour."""

PAPER_SETTINGS = FeatureSettings(clean=False, units="paper", colour="degrees")
"""The paper-faithful settings: no cleaning, millimetres, hue in degrees."""


def default_cache_dir() -> Path:
    """Return the cache folder (``$RGBD_RBF_CACHE``, else ``~/.cache/rgbd-rbf``).

    Examples
    --------
    >>> default_cache_dir().name in ("rgbd-rbf", os.environ.get("RGBD_RBF_CACHE", "rgbd-rbf"))
    True
    """
    if os.environ.get("RGBD_RBF_CACHE"):
        return Path(os.environ["RGBD_RBF_CACHE"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "rgbd-rbf"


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

    def get(self, key: str) -> np.ndarray | None:
        """Return the cached ``(12,)`` signature, or None when absent or unreadable."""
        try:
            value = np.load(self._entry(key), allow_pickle=False)
        except (OSError, ValueError, EOFError):
            return None
        if value.shape != (12,) or value.dtype != np.float64:
            return None
        return value

    def put(self, key: str, value: np.ndarray) -> None:
        """Store a ``(12,)`` signature (temporary file + rename)."""
        entry = self._entry(key)
        entry.parent.mkdir(parents=True, exist_ok=True)
        array = np.asarray(value, dtype=np.float64)
        atomic_write(entry, lambda out: np.save(out, array, allow_pickle=False))


_DIGESTS: dict[tuple[str, int, int], bytes] = {}


def _file_digest(path: Path) -> bytes:
    stat = path.stat()
    memo = (str(path.resolve()), stat.st_mtime_ns, stat.st_size)
    if memo not in _DIGESTS:
        with path.open("rb") as handle:
            _DIGESTS[memo] = hashlib.file_digest(handle, "sha256").digest()
    return _DIGESTS[memo]


def _row_files(row: ManifestRow, base: Path) -> list[Path]:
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
        "settings": asdict(settings),
        "kind": row.kind,
        "region": row.region,
        "coords": row.coords.lower(),
        "intrinsics": row.intrinsics.lower() if resolve_intrinsics_path(row, base) is None else "",
        "encoding": row.depth_encoding.lower(),
        "box": BOX_SEGMENTATION if row.kind.endswith("-box") else None,
    }
    digest = hashlib.sha256(json.dumps(spec, sort_keys=True).encode())
    for path in _row_files(row, base):
        digest.update(_file_digest(path))
    return digest.hexdigest()


def row_signature(row: ManifestRow, settings: FeatureSettings, base: Path) -> np.ndarray:
    """Read one row's object and compute its ``(12,)`` float64 signature (no cache).

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> m = load_sample_manifest()
    >>> row_signature(m.rows[0], DEFAULT_SETTINGS, m.path.parent).shape
    (12,)
    """
    from rgbd_rbf.features import compute_signature

    points, colors = load_object(row, clean=settings.clean, base=base)
    signature = compute_signature(points, colors, units=settings.units, colour=settings.colour)
    return np.asarray(signature, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class FeatureTable:
    """Signatures of a manifest's objects and what is known about each.

    Attributes
    ----------
    X : (n, 12) float64
        Signatures, columns in the order of :data:`rgbd_rbf.features.SIGNATURE_NAMES`.
    labels, objects, views, splits, paths : (n,) str arrays
        Per object, from the manifest (``paths`` as written in it, relative or absolute).
    lines : (n,) int64
        Manifest line of each object.
    report : ManifestReport
        Rows skipped (manifest problems and objects that could not be read).
    settings : FeatureSettings

    Examples
    --------
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> train = table.select("train")
    >>> train.X.shape[1], set(train.splits) == {"train"}
    (12, True)
    """

    X: np.ndarray
    labels: np.ndarray
    objects: np.ndarray
    views: np.ndarray
    splits: np.ndarray
    paths: np.ndarray
    lines: np.ndarray
    report: ManifestReport = field(default_factory=lambda: ManifestReport(""))
    settings: FeatureSettings = DEFAULT_SETTINGS

    def __len__(self) -> int:
        return len(self.X)

    @property
    def y(self) -> np.ndarray:
        """``(n,)`` str: the labels (an alias for scikit-learn style code)."""
        return self.labels

    def select(self, split: str | None) -> FeatureTable:
        """Return the objects of one split (the rule of :func:`~rgbd_rbf.datasets.select_split`)."""
        chosen = [s.index for s in select_split(_Split.of(self.splits), split)]
        return self.take(np.array(chosen, dtype=np.int64))

    def take(self, index: np.ndarray) -> FeatureTable:
        """Return the objects at ``index`` (int array), same report and settings."""
        return FeatureTable(
            self.X[index],
            self.labels[index],
            self.objects[index],
            self.views[index],
            self.splits[index],
            self.paths[index],
            self.lines[index],
            self.report,
            self.settings,
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the table as CSV (``path,label,object,view,split,line`` + 12 signature columns).

        Floats are written with 17 significant digits, so :func:`read_feature_table` gives
        back the same numbers.
        """
        from rgbd_rbf.features import SIGNATURE_NAMES

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = zip(
            self.paths, self.labels, self.objects, self.views, self.splits, self.lines, strict=True
        )
        text = io.StringIO(newline="")
        writer = csv.writer(text)
        writer.writerow(["path", "label", "object", "view", "split", "line", *SIGNATURE_NAMES])
        for cells, x in zip(meta, self.X, strict=True):
            writer.writerow([*cells, *(f"{v:.17g}" for v in x)])
        payload = text.getvalue().encode("utf-8")
        # temporary file + fsync + rename: a killed writer never leaves a partial table
        return atomic_write(path, lambda handle: handle.write(payload))


@dataclass(frozen=True)
class _Split:
    index: int
    split: str

    @staticmethod
    def of(splits: np.ndarray) -> list[_Split]:
        return [_Split(i, str(s)) for i, s in enumerate(splits)]


def read_feature_table(path: str | os.PathLike[str]) -> FeatureTable:
    """Read a table written by :meth:`FeatureTable.save`.

    Examples
    --------
    >>> import tempfile
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> out = table.save(Path(tempfile.mkdtemp()) / "f.csv")
    >>> bool((read_feature_table(out).X == table.X).all())
    True
    """
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as handle:
            records = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise InputError(f"feature table {path} cannot be read: {err}") from err
    if not records or records[0][:6] != ["path", "label", "object", "view", "split", "line"]:
        raise InputError(f"{path}: expected a feature table written by FeatureTable.save")
    body = records[1:]
    try:
        meta = np.array([r[:6] for r in body], dtype=str).reshape(-1, 6)
        X = np.array([[float(v) for v in r[6:]] for r in body], dtype=np.float64).reshape(-1, 12)
        lines = meta[:, 5].astype(np.int64)
    except (ValueError, OverflowError) as err:
        raise InputError(
            f"{path}: expected rows of 6 names and 12 numbers (a table written by "
            f"FeatureTable.save); got a damaged row ({err})"
        ) from err
    return FeatureTable(
        X, meta[:, 1], meta[:, 2], meta[:, 3], meta[:, 4], meta[:, 0],
        lines, ManifestReport(str(path), len(body)),
    )  # fmt: skip


def _as_cache(cache: bool | str | os.PathLike[str] | FeatureCache | None) -> FeatureCache | None:
    if cache is None or cache is False:
        return None
    if cache is True:
        return FeatureCache()
    return cache if isinstance(cache, FeatureCache) else FeatureCache(cache)


def _progress(total: int, enabled: bool):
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
        Show a progress bar (only when stderr is a terminal).
    strict : bool
        Bad rows (manifest or unreadable object) raise instead of being skipped and counted.

    Returns
    -------
    FeatureTable

    Raises
    ------
    InputError
        ``strict`` and a bad row (message names manifest and line), or a bad manifest.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> table.X.shape[1], len(table) == len(load_sample_manifest())
    (12, True)
    """
    if not isinstance(manifest, Manifest):
        manifest = load_manifest(manifest, strict=strict)
    store = _as_cache(cache)
    base = manifest.path.parent
    report = ManifestReport(
        manifest.report.path, manifest.report.n_rows, list(manifest.report.problems)
    )
    kept: list[ManifestRow] = []
    signatures: list[np.ndarray] = []
    with _progress(len(manifest.rows), progress) as bar:
        for row in manifest.rows:
            value = _cached_signature(row, settings, base, store, strict, manifest.path, report)
            if value is not None:
                kept.append(row)
                signatures.append(value)
            bar.update(1)
    return _table(kept, signatures, base, report, settings)


def _cached_signature(
    row: ManifestRow,
    settings: FeatureSettings,
    base: Path,
    store: FeatureCache | None,
    strict: bool,
    manifest_path: Path,
    report: ManifestReport,
) -> np.ndarray | None:
    try:
        key = cache_key(row, settings, base) if store is not None else ""
        value = store.get(key) if store is not None else None
        if value is None:
            value = row_signature(row, settings, base)
            if store is not None:
                store.put(key, value)
    except (InputError, OSError) as err:
        if strict:
            raise InputError(f"{manifest_path}: line {row.line}: {err}") from err
        report.problems.append(RowProblem(row.line, str(err)))
        return None
    return value


def _table(
    rows: list[ManifestRow],
    signatures: list[np.ndarray],
    base: Path,
    report: ManifestReport,
    settings: FeatureSettings,
) -> FeatureTable:
    def column(values) -> np.ndarray:
        return np.array(list(values), dtype=str)

    X = np.array(signatures, dtype=np.float64).reshape(-1, 12)
    return FeatureTable(
        X,
        column(r.label for r in rows),
        column(r.object for r in rows),
        column(r.view for r in rows),
        column(r.split for r in rows),
        column(r.cells(base)["path"] for r in rows),
        np.array([r.line for r in rows], dtype=np.int64),
        report,
        settings,
    )
