"""Manifest CSV files: which file holds which labelled object.

A manifest is a CSV file with a header. Columns:

``path`` (required)
    The file, relative to the manifest's folder (absolute paths are kept as they are).
``label`` (required)
    The class label, any non-empty string.
``object``, ``view``, ``split`` (optional)
    The physical object's id (several views of one object share it), the view's id, and the
    split (``train``, ``test``, …; empty = no split, see :func:`select_split`).
``region`` (optional)
    Where the object is in ``path`` when the file holds more than the object
    (:mod:`rgbd_rbf.datasets.region_cells`):

    - empty: the file is the object (a segmented PCD/PLY cloud, or a UW ``*_crop.png``);
    - raw label values of the object's points in a labelled organized PCD frame (its ``label``
      field): ``20-29``, ``20;21`` or ``20-29;40`` (ranges inclusive);
    - ``box:top,left,bottom,right``: a bounding box in a depth+colour frame or an organized
      cloud, **0-based pixel rows/columns, bottom and right exclusive** (numpy slice order, like
      scikit-image's ``bbox``). The object is the largest segmented region inside the box
      after the support plane is removed. (UW Scenes' own boxes are 1-based inclusive; the
      ``uw-scenes-v1`` layout converts them: ``top - 1, left - 1, bottom, right``.)
    - ``segment:region,pixels``: one region of an organized PCD frame's default segmentation
      (:func:`rgbd_rbf.segment`, no options), ``pixels`` its size when the row was written;
      a frame whose region no longer has that size (the segmentation changed) is a bad row
      (``layout_rows(..., regions="segmented")`` writes these rows).
``color`` (optional, depth+colour frames)
    The colour image. When empty and ``path`` is ``<stem>_depth.<ext>``, ``<stem>.<ext>`` is used
    when it exists (the UW Scenes naming); otherwise the frame has no colour and is a bad row.
``intrinsics`` (optional, depth+colour frames)
    A name of :data:`rgbd_rbf.io.INTRINSICS_PRESETS` (``kinect_v1``: fx = fy = 525, centre
    (319.5, 239.5); ``uw``: UW's Kinect, f = 570.3, centre (320, 240) 1-based) or a JSON file,
    as :func:`rgbd_rbf.io.resolve_intrinsics` reads them. Empty = ``kinect_v1``.
``depth_encoding`` (optional, depth+colour frames)
    As :func:`rgbd_rbf.io.read_rgbd`; empty = ``mm``.
``coords`` (optional, point-cloud files)
    ``camera`` (default: x right, y down, z forward) or ``uw`` (the UW object PCDs: x right,
    y forward, z up), converted to the camera frame on reading.

A bad row (missing file, unknown region syntax, …) is reported with its line number (the
header is line 1). With ``strict=True`` it raises :class:`~rgbd_rbf.errors.InputError` naming the
manifest and the line; otherwise it is skipped and counted in :class:`ManifestReport`.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Protocol, TypeVar

from rgbd_rbf._runtime.limits import check_readable
from rgbd_rbf.errors import FileFormatError, InputError
from rgbd_rbf.io import DEPTH_ENCODINGS, INTRINSICS_PRESETS, atomic_write

from .region_cells import BoxRegion, LabelRegion, parse_region, path_kind

__all__ = [
    "COLUMNS",
    "INTRINSICS_PRESETS",
    "BoxRegion",
    "LabelRegion",
    "Manifest",
    "ManifestReport",
    "ManifestRow",
    "RowProblem",
    "load_manifest",
    "parse_region",
    "path_kind",
    "select_split",
    "write_manifest",
]

COLUMNS = (
    "path",
    "label",
    "object",
    "view",
    "split",
    "region",
    "color",
    "intrinsics",
    "depth_encoding",
    "coords",
)
"""Every column a manifest may have, in the order :func:`write_manifest` writes them."""

_COORDS = ("", "camera", "uw")
#: The largest manifest read (bytes; it is read whole): ten million rows of 100 characters.
MAX_MANIFEST_BYTES = 1 << 30
_DEPTH_ENCODINGS = ("", *DEPTH_ENCODINGS)  # empty = mm


@dataclass(frozen=True)
class ManifestRow:
    """One row of a manifest, with its paths resolved.

    Attributes
    ----------
    path : Path
        The object's file (absolute, or relative to the current folder if the manifest path was).
    label, object, view, split : str
        As in the manifest; empty when absent.
    region : str
        The raw ``region`` cell (see :func:`parse_region`).
    color : Path or None
        The colour image of a depth+colour frame, resolved (sibling rule applied).
    intrinsics, depth_encoding, coords : str
        As in the manifest (empty = default).
    line : int
        Line number in the manifest (header = 1); 0 for rows built in code.

    Examples
    --------
    >>> row = ManifestRow(Path("a.pcd"), "cup", split="train")
    >>> row.label, row.split, row.kind
    ('cup', 'train', 'object')
    """

    path: Path
    label: str
    object: str = ""
    view: str = ""
    split: str = ""
    region: str = ""
    color: Path | None = None
    intrinsics: str = ""
    depth_encoding: str = ""
    coords: str = ""
    line: int = 0

    @property
    def kind(self) -> str:
        """What the file is: see :func:`path_kind`."""
        return path_kind(self.path, parse_region(self.region))

    def cells(self, base: Path | None = None) -> dict[str, str]:
        """Return the row as manifest cells, paths relative to ``base`` when given.

        Examples
        --------
        >>> ManifestRow(Path("/d/a.pcd"), "cup").cells(Path("/d"))["path"]
        'a.pcd'
        """
        return {
            "path": _relative(self.path, base),
            "label": self.label,
            "object": self.object,
            "view": self.view,
            "split": self.split,
            "region": self.region,
            "color": "" if self.color is None else _relative(self.color, base),
            "intrinsics": self.intrinsics,
            "depth_encoding": self.depth_encoding,
            "coords": self.coords,
        }


@dataclass(frozen=True)
class RowProblem:
    """A bad manifest row: its line number and what is wrong.

    Examples
    --------
    >>> str(RowProblem(7, "no such file: a_crop.png"))
    'line 7: no such file: a_crop.png'
    """

    line: int
    message: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.message}"


@dataclass
class ManifestReport:
    """What happened to a manifest's rows: how many were read, which were skipped and why.

    Examples
    --------
    >>> report = ManifestReport("m.csv", n_rows=3, problems=[RowProblem(3, "missing file")])
    >>> report.n_skipped, report.n_ok
    (1, 2)
    >>> print(report)
    m.csv: 2 of 3 rows used, 1 skipped
      line 3: missing file
    """

    path: str
    n_rows: int = 0
    problems: list[RowProblem] = field(default_factory=list)

    @property
    def n_skipped(self) -> int:
        """Number of rows skipped (each bad row counts once)."""
        return len({p.line for p in self.problems})

    @property
    def n_ok(self) -> int:
        """Number of rows used."""
        return self.n_rows - self.n_skipped

    def __str__(self) -> str:
        head = f"{self.path}: {self.n_ok} of {self.n_rows} rows used, {self.n_skipped} skipped"
        return "\n".join([head, *(f"  {p}" for p in self.problems)])


@dataclass(frozen=True)
class Manifest:
    """A manifest that was read: its rows (the good ones) and its report.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> manifest = load_sample_manifest()
    >>> len(manifest) > 0, manifest.report.n_skipped
    (True, 0)
    """

    path: Path
    rows: tuple[ManifestRow, ...]
    report: ManifestReport

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[ManifestRow]:
        return iter(self.rows)

    @property
    def labels(self) -> list[str]:
        """Sorted distinct labels."""
        return sorted({r.label for r in self.rows})


def load_manifest(path: str | os.PathLike[str], *, strict: bool = False) -> Manifest:
    """Read a manifest CSV and check every row.

    Parameters
    ----------
    path : str or path-like
        The CSV file; relative paths in it are relative to its folder.
    strict : bool
        Raise on the first bad row instead of skipping it.

    Returns
    -------
    Manifest

    Raises
    ------
    InputError
        When the file is missing, has no ``path``/``label`` columns, or (``strict``) a row is bad;
        the message names the manifest and the line.

    Examples
    --------
    >>> from rgbd_rbf.datasets import sample_path
    >>> manifest = load_manifest(sample_path() / "manifest.csv")
    >>> sorted({row.split for row in manifest})
    ['test', 'train']
    """
    path = Path(path)
    reader = csv.DictReader(_read_text(path).splitlines(keepends=True))
    try:
        return _read_rows(path, reader, strict)
    except csv.Error as err:  # e.g. a field over csv's size limit
        raise InputError(f"manifest {path}: line {reader.line_num}: not valid CSV ({err})") from err


def _read_rows(path: Path, reader: csv.DictReader[str], strict: bool) -> Manifest:
    _check_header(path, reader.fieldnames)
    report = ManifestReport(str(path))
    rows: list[ManifestRow] = []
    for cells in reader:
        line = reader.line_num
        report.n_rows += 1
        try:
            rows.append(_parse_row(cells, path.parent, line))
        except InputError as err:
            if strict:
                raise InputError(f"{path}: line {line}: {err}") from err
            report.problems.append(RowProblem(line, str(err)))
    return Manifest(path, tuple(rows), report)


def _read_text(path: Path) -> str:
    try:
        check_readable(path, what="a manifest", max_bytes=MAX_MANIFEST_BYTES)
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(f"manifest {path} not found") from None
    except FileFormatError as err:  # not a regular file, or too large
        raise InputError(f"manifest {err}") from err
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(f"manifest {path} cannot be read as UTF-8 CSV: {err}") from err
    if "\0" in text:
        # refused on every Python: csv raises on NUL before 3.11 and reads it as a character since
        line = text.count("\n", 0, text.index("\0")) + 1
        raise InputError(f"manifest {path}: line {line}: holds a NUL byte, not CSV text")
    return text


def _check_header(path: Path, fieldnames: Sequence[str] | None) -> None:
    names = list(fieldnames or [])
    missing = [c for c in ("path", "label") if c not in names]
    if missing:
        raise InputError(
            f"manifest {path}: line 1: expected a header with columns 'path,label' "
            f"(optional: {','.join(COLUMNS[2:])}); got {','.join(names) or 'nothing'}"
        )


def _parse_row(cells: dict[str, str | None], base: Path, line: int) -> ManifestRow:
    get = {k: (v or "").strip() for k, v in cells.items() if k is not None}
    if not get.get("path"):
        raise InputError("empty 'path'")
    if not get.get("label"):
        raise InputError("empty 'label'")
    path = _resolve(base, get["path"])
    region = parse_region(get.get("region", ""))
    kind = path_kind(path, region)
    if not path.is_file():
        raise InputError(f"file {path} not found")
    row = ManifestRow(
        path,
        get["label"],
        object=get.get("object", ""),
        view=get.get("view", ""),
        split=get.get("split", ""),
        region=str(region) if isinstance(region, BoxRegion) else get.get("region", ""),
        intrinsics=get.get("intrinsics", ""),
        depth_encoding=get.get("depth_encoding", ""),
        coords=get.get("coords", ""),
        line=line,
    )
    _check_options(row, base)
    if kind == "uw-crop":
        _check_crop_siblings(path)
    if kind == "rgbd-box":
        row = replace(row, color=_colour_path(path, get.get("color", ""), base))
    return row


def _check_options(row: ManifestRow, base: Path) -> None:
    if row.coords.lower() not in _COORDS:
        raise InputError(f"coords {row.coords!r}: expected 'camera' or 'uw'")
    if row.depth_encoding.lower() not in _DEPTH_ENCODINGS:
        raise InputError(
            f"depth_encoding {row.depth_encoding!r}: "
            f"expected one of {', '.join(_DEPTH_ENCODINGS[1:])}"
        )
    value = row.intrinsics
    if value and value.lower() not in INTRINSICS_PRESETS and not _resolve(base, value).is_file():
        raise InputError(
            f"intrinsics {value!r}: expected a preset ({', '.join(INTRINSICS_PRESETS)}) "
            "or an existing JSON file"
        )


def _check_crop_siblings(path: Path) -> None:
    stem = path.name[: -len("_crop.png")]
    for suffix in ("_depthcrop.png", "_loc.txt"):
        sibling = path.with_name(stem + suffix)
        if not sibling.is_file():
            raise InputError(f"UW crop {path.name}: sibling {sibling.name} not found")


def _colour_path(depth: Path, cell: str, base: Path) -> Path:
    if cell:
        color = _resolve(base, cell)
        if not color.is_file():
            raise InputError(f"colour file {color} not found")
        return color
    stem = depth.stem
    if stem.endswith("_depth"):
        color = depth.with_name(stem[: -len("_depth")] + depth.suffix)
        if color.is_file():
            return color
    raise InputError(
        f"{depth.name}: no colour image; give a 'color' column or name the depth "
        "'<stem>_depth.png' beside '<stem>.png'"
    )


def _resolve(base: Path, cell: str) -> Path:
    path = Path(cell)
    # normpath: "m/../../data/x.png" reads as ".../data/x.png" in messages and tables
    return path if path.is_absolute() else Path(os.path.normpath(base / path))


def resolve_intrinsics_path(row: ManifestRow, base: Path) -> Path | None:
    """Return the JSON intrinsics file of ``row``, or None for a preset / the default."""
    if not row.intrinsics or row.intrinsics.lower() in INTRINSICS_PRESETS:
        return None
    return _resolve(base, row.intrinsics)


def _relative(path: Path, base: Path | None) -> str:
    if base is None:
        return path.as_posix()
    try:
        return Path(os.path.relpath(path, base)).as_posix()
    except ValueError:  # another drive on Windows
        return path.as_posix()


def write_manifest(rows: Iterable[ManifestRow], out_path: str | os.PathLike[str]) -> Path:
    """Write rows as a manifest CSV, paths relative to its folder, atomically.

    Optional columns that are empty in every row are left out.

    Parameters
    ----------
    rows : iterable of ManifestRow
    out_path : str or path-like

    Returns
    -------
    Path
        ``out_path``.

    Examples
    --------
    >>> import tempfile
    >>> out = Path(tempfile.mkdtemp()) / "m.csv"
    >>> _ = write_manifest([ManifestRow(out.parent / "a.pcd", "cup", split="test")], out)
    >>> out.read_text().splitlines()
    ['path,label,split', 'a.pcd,cup,test']
    """
    out_path = Path(out_path)
    base = out_path.resolve().parent
    table = [row.cells(base) for row in rows]
    columns = [c for c in COLUMNS if c in ("path", "label") or any(t[c] for t in table)]
    out_path.parent.mkdir(parents=True, exist_ok=True)
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fieldnames=columns, extrasaction="ignore")
    writer.writeheader()
    writer.writerows(table)
    payload = text.getvalue().encode("utf-8")
    return atomic_write(out_path, lambda handle: handle.write(payload))


class _HasSplit(Protocol):
    @property
    def split(self) -> str: ...  # read-only: frozen dataclasses match


T = TypeVar("T", bound=_HasSplit)


def select_split(rows: Iterable[T], split: str | None) -> list[T]:
    """Rows of one split, with the rule for rows that have none.

    When no row has a split, every row is used by every split (train and evaluate alike).
    When some rows have one, only the rows of ``split`` are returned: rows without a split
    are then used by neither. ``split=None`` returns every row.

    Parameters
    ----------
    rows : iterable of objects with a ``split`` attribute (str, empty = none)
    split : str or None

    Returns
    -------
    list

    Examples
    --------
    >>> a, b = ManifestRow(Path("a.pcd"), "x"), ManifestRow(Path("b.pcd"), "x", split="test")
    >>> [r.path.name for r in select_split([a, b], "test")]
    ['b.pcd']
    >>> [r.path.name for r in select_split([a], "train")]
    ['a.pcd']
    """
    rows = list(rows)
    if split is None or not any(r.split for r in rows):
        return rows
    return [r for r in rows if r.split == split]
