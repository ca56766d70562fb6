"""A manifest's signatures as one table, the settings they were computed with, and its CSV.

`FeatureTable` is what `compute_features` returns (and `FeatureTable.save` /
`read_feature_table` write and read); `FeatureSettings` says how its signatures were computed.
"""

from __future__ import annotations

import csv
import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from rgbd_rbf._runtime.limits import check_readable
from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import atomic_write

from .manifest import ManifestReport, select_split

__all__ = [
    "DEFAULT_SETTINGS",
    "PAPER_SETTINGS",
    "SIGNATURE_WIDTH",
    "SURFACE_WIDTH",
    "FeatureSettings",
    "FeatureTable",
    "read_feature_table",
]


SIGNATURE_WIDTH = 12
"""Columns of the paper's signature (`rgbd_rbf.features.SIGNATURE_NAMES`)."""
SURFACE_WIDTH = 5
"""Columns of the surface cues (`rgbd_rbf.features.SURFACE_CUE_NAMES`)."""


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
    surface : bool
        Append the five surface cues of the region's points
        (`rgbd_rbf.features.surface_cues`) to the twelve numbers: signatures of 17 columns.
        Off by default; the ``robust-surface`` preset turns it on.

    Examples
    --------
    >>> PAPER_SETTINGS
    FeatureSettings(clean=False, units='paper', colour='degrees', surface=False)
    >>> FeatureSettings(surface=True).width
    17
    """

    clean: bool = True
    units: Literal["si", "paper"] = "si"
    colour: Literal["cartesian", "degrees"] = "cartesian"
    surface: bool = False

    def __post_init__(self) -> None:
        if self.units not in ("si", "paper"):
            raise InputError(f"units must be 'si' or 'paper'; got {self.units!r}")
        if self.colour not in ("cartesian", "degrees"):
            raise InputError(f"colour must be 'cartesian' or 'degrees'; got {self.colour!r}")
        if not isinstance(self.surface, bool):
            raise InputError(f"surface must be True or False; got {self.surface!r}")

    @property
    def width(self) -> int:
        """Columns of a signature computed with these settings: 12, or 17 with ``surface``."""
        return SIGNATURE_WIDTH + (SURFACE_WIDTH if self.surface else 0)

    def entry(self) -> dict[str, object]:
        """Return the settings as a JSON object, ``surface`` written only when on.

        A model file or cache key of the twelve-number signature then reads as it did before
        the surface cues existed (older versions of the library load such a file).

        Examples
        --------
        >>> DEFAULT_SETTINGS.entry()
        {'clean': True, 'units': 'si', 'colour': 'cartesian'}
        """
        entry: dict[str, object] = {"clean": self.clean, "units": self.units,
                                    "colour": self.colour}  # fmt: skip
        if self.surface:
            entry["surface"] = True
        return entry


DEFAULT_SETTINGS = FeatureSettings()
"""The project's defaults: cleaning on, SI units, Cartesian colour."""

PAPER_SETTINGS = FeatureSettings(clean=False, units="paper", colour="degrees")
"""The paper-faithful settings: no cleaning, millimetres, hue in degrees."""


@dataclass(frozen=True, eq=False)
class FeatureTable:
    """Signatures of a manifest's objects and what is known about each.

    Attributes
    ----------
    X : (n, 12) or (n, 17) float64
        Signatures, columns in the order of :data:`rgbd_rbf.features.SIGNATURE_NAMES`, then
        (``settings.surface``) of :data:`rgbd_rbf.features.SURFACE_CUE_NAMES`.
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
        """``(n,)`` str: the labels (an alias for scikit-learn style code).

        Examples
        --------
        >>> table = FeatureTable(np.zeros((2, 12)), *(np.array(c) for c in (
        ...     ["cup", "box"], ["cup_1", "box_1"], ["1", "1"], ["train", "test"],
        ...     ["cup.png", "box.png"])), np.array([2, 3]))
        >>> table.y.tolist()
        ['cup', 'box']
        """
        return self.labels

    def select(self, split: str | None) -> FeatureTable:
        """Return the objects of one split (the rule of :func:`~rgbd_rbf.datasets.select_split`).

        Examples
        --------
        >>> table = FeatureTable(np.zeros((2, 12)), *(np.array(c) for c in (
        ...     ["cup", "box"], ["cup_1", "box_1"], ["1", "1"], ["train", "test"],
        ...     ["cup.png", "box.png"])), np.array([2, 3]))
        >>> table.select("test").labels.tolist()
        ['box']
        """
        chosen = [s.index for s in select_split(_Split.of(self.splits), split)]
        return self.take(np.array(chosen, dtype=np.int64))

    def take(self, index: np.ndarray) -> FeatureTable:
        """Return the objects at ``index`` (int array), same report and settings.

        Examples
        --------
        >>> table = FeatureTable(np.zeros((2, 12)), *(np.array(c) for c in (
        ...     ["cup", "box"], ["cup_1", "box_1"], ["1", "1"], ["train", "test"],
        ...     ["cup.png", "box.png"])), np.array([2, 3]))
        >>> table.take(np.array([1, 0])).lines.tolist()
        [3, 2]
        """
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
        """Write the table as CSV (``path,label,object,view,split,line`` + the signature columns).

        The twelve signature columns, then the five surface cues' when the table has them.

        Floats are written with 17 significant digits, so :func:`read_feature_table` gives
        back the same numbers.

        Examples
        --------
        >>> import tempfile
        >>> table = FeatureTable(np.zeros((2, 12)), *(np.array(c) for c in (
        ...     ["cup", "box"], ["cup_1", "box_1"], ["1", "1"], ["train", "test"],
        ...     ["cup.png", "box.png"])), np.array([2, 3]))
        >>> out = table.save(Path(tempfile.mkdtemp()) / "features.csv")
        >>> out.read_text().splitlines()[0].split(",")[:7]
        ['path', 'label', 'object', 'view', 'split', 'line', 'size_1']
        """
        # here: features loads numba (~0.8 s)
        from rgbd_rbf.features import SIGNATURE_NAMES, SURFACE_CUE_NAMES

        names = [*SIGNATURE_NAMES, *SURFACE_CUE_NAMES][: self.X.shape[1]]

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = zip(
            self.paths, self.labels, self.objects, self.views, self.splits, self.lines, strict=True
        )
        text = io.StringIO(newline="")
        writer = csv.writer(text)
        writer.writerow(["path", "label", "object", "view", "split", "line", *names])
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

    A table with the surface cues' five columns reads with ``settings.surface`` on; the other
    settings are not in the file, and read as the defaults.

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
        check_readable(path, what="a feature table")
        with path.open(newline="", encoding="utf-8") as handle:
            records = list(csv.reader(handle))
    except FileFormatError as err:  # not a regular file
        raise InputError(f"feature table {err}") from err
    except (OSError, UnicodeDecodeError, csv.Error) as err:
        raise InputError(f"feature table {path} cannot be read: {err}") from err
    if not records or records[0][:6] != ["path", "label", "object", "view", "split", "line"]:
        raise InputError(f"{path}: expected a feature table written by FeatureTable.save")
    settings = FeatureSettings(surface=len(records[0]) == 6 + SIGNATURE_WIDTH + SURFACE_WIDTH)
    body = records[1:]
    try:
        meta = np.array([r[:6] for r in body], dtype=str).reshape(-1, 6)
        X = np.array([[float(v) for v in r[6:]] for r in body], dtype=np.float64)
        X = X.reshape(-1, settings.width)
        lines = meta[:, 5].astype(np.int64)
    except (ValueError, OverflowError) as err:
        raise InputError(
            f"{path}: expected rows of 6 names and {settings.width} numbers (a table written "
            f"by FeatureTable.save); got a damaged row ({err})"
        ) from err
    return FeatureTable(
        X, meta[:, 1], meta[:, 2], meta[:, 3], meta[:, 4], meta[:, 0],
        lines, ManifestReport(str(path), len(body)), settings,
    )  # fmt: skip
