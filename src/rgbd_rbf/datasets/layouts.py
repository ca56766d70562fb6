"""Manifests for the known real-data layouts of ``../shared/data`` (and their originals).

Layouts (name → folder under the data root):

``mosd`` → ``osd-mosd-pcl``
    mOSD single-kind scenes. Every object (``label // 10`` group, region ``20-29`` …) of learn
    0–16 and test 0–15 is a ``box``; of learn 33–44 and test 31–42 a ``cylinder``; the other
    scenes are skipped. Split: the dataset's own learn → ``train``, test → ``test``. Object id
    ``<file>#<k>``: mOSD does not say which physical object is which across frames, so every
    object-in-frame is its own object id. With ``regions="segmented"`` the objects are the
    regions of each frame's default segmentation instead, matched to the ground truth at
    IoU ≥ 0.5, the unmatched ones as ``background`` and the ground-truth objects no region
    matches left out (:func:`missed_objects` lists them): see
    :mod:`rgbd_rbf.datasets.segmented`.
``uw-objects`` → ``uw-rgbd-object-cv2015``
    UW turntable crops of apple, ball, bowl, banana (``extras_depth_only`` skipped, and views
    without a mask file: ``apple_1_1_22``). Object = instance (``apple_1``), view =
    ``<video>_<frame>``. Split by video (see :data:`~rgbd_rbf.datasets.splits.SPLIT_RULES`);
    an instance with one video (banana) by contiguous frame blocks: first 70 % train, 5 frames
    left out, last 25 % test.
``uw-pcd`` → ``uw-rgbd-object-pcd-cap1-tp2savi``
    UW cap_1 object clouds (``coords=uw``), split by video like ``uw-objects``; the one
    ``extra/cereal_box_2`` cloud is kept as class ``cereal_box`` in ``test`` only: a class no
    model is trained on, for rejection.
``uw-scenes-v1`` → ``uw-rgbd-scenes-v1-desk1-cv2015``
    UW Scenes v1 desk_1: one row per labelled box (coffee_mug, soda_can, cap) from
    ``objects_index.csv``, path = the depth PNG (colour by sibling name), ``intrinsics=uw``,
    region = the box converted from UW's 1-based inclusive to 0-based exclusive. Object id
    ``<category>_<instance>`` (the same physical object in every frame). Split by contiguous
    frame blocks of the sweep: frames 1–49 train, 51–53 left out, 55–97 test (the cap is seen
    only in frames 25–65, so the cut must fall inside its span).
``all``
    Every layout above under one data root: the real benchmark.
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import same_file

from .cache import row_files
from .counts import format_split_counts, split_counts
from .manifest import ManifestRow, load_manifest, write_manifest
from .segmented import REGION_SOURCES, match_frame, segmented_frame_rows
from .splits import SPLIT_RULES, block_split, random_split, video_split

__all__ = [
    "LAYOUTS",
    "LAYOUT_FOLDERS",
    "combine_manifests",
    "format_split_counts",
    "index_files",
    "layout_files",
    "layout_rows",
    "missed_objects",
    "split_counts",
    "write_manifest_for_layout",
]

LAYOUT_FOLDERS = {
    "mosd": "osd-mosd-pcl",
    "uw-objects": "uw-rgbd-object-cv2015",
    "uw-pcd": "uw-rgbd-object-pcd-cap1-tp2savi",
    "uw-scenes-v1": "uw-rgbd-scenes-v1-desk1-cv2015",
}
"""Layout name → its folder name in ``../shared/data``."""

LAYOUTS = (*LAYOUT_FOLDERS, "all")
"""Names accepted by :func:`layout_rows` (``all`` = every layout under one data root)."""

MOSD_CLASSES = {
    "learn": ((range(0, 17), "box"), (range(33, 45), "cylinder")),
    "test": ((range(0, 16), "box"), (range(31, 43), "cylinder")),
}
"""mOSD split → (frame indices, class) of the single-kind scene categories."""

UW_OBJECT_CATEGORIES = ("apple", "ball", "bowl", "banana")
DESK1_TRAIN_LAST = 49
DESK1_TEST_FIRST = 55
_UW_NAME = re.compile(r"^(?P<instance>(?P<category>.+)_\d+)_(?P<video>\d+)_(?P<frame>\d+)$")


def layout_rows(
    root: str | os.PathLike[str],
    layout: str,
    *,
    split_rule: str = "default",
    seed: int = 0,
    regions: str = "ground-truth",
) -> list[ManifestRow]:
    """Build the manifest rows of a known layout, with absolute paths and the ``split`` column.

    Parameters
    ----------
    root : str or path-like
        The layout's folder (e.g. ``.../osd-mosd-pcl``) or a folder holding it under its usual
        name (:data:`LAYOUT_FOLDERS`) or under the layout's name (the shipped sample's
        ``uw-objects/``); for ``layout="all"``, the data root.
    layout : {"mosd", "uw-objects", "uw-pcd", "uw-scenes-v1", "all"}
    split_rule : {"default", "extrapolate", "random"}
        See :data:`~rgbd_rbf.datasets.splits.SPLIT_RULES`. ``random`` is stratified over all
        the rows returned.
    seed : int
        Seed of the ``random`` rule.
    regions : {"ground-truth", "segmented"}
        Where the mOSD objects come from: their ground-truth label masks (default), or the
        regions of each frame's default segmentation (:func:`rgbd_rbf.segment`), each
        labelled with the ground-truth object it matches at IoU ≥ 0.5, unmatched regions as
        ``background`` (:mod:`rgbd_rbf.datasets.segmented`). The UW layouts have no
        per-pixel ground truth and are the same either way.

    Returns
    -------
    list of ManifestRow

    Raises
    ------
    InputError
        Unknown layout, rule or region source, or a folder that does not hold the layout.

    Examples
    --------
    >>> from rgbd_rbf.datasets import sample_path
    >>> rows = layout_rows(sample_path() / "uw-scenes-v1", "uw-scenes-v1")
    >>> rows[0].region, rows[0].intrinsics, rows[0].split
    ('box:237,0,341,41', 'uw', 'train')

    On the real mOSD frames (``../shared/data``), ``layout_rows(data, "mosd",
    regions="segmented")`` gives rows like ``segment:1,20315`` labelled ``box`` or
    ``background``.
    """
    if layout not in LAYOUTS:
        raise InputError(f"layout {layout!r}: expected one of {', '.join(LAYOUTS)}")
    if split_rule not in SPLIT_RULES:
        raise InputError(f"split rule {split_rule!r}: expected one of {', '.join(SPLIT_RULES)}")
    if regions not in REGION_SOURCES:
        raise InputError(f"regions {regions!r}: expected one of {', '.join(REGION_SOURCES)}")
    names = list(LAYOUT_FOLDERS) if layout == "all" else [layout]
    video_rule = "extrapolate" if split_rule == "extrapolate" else "default"
    rows: list[ManifestRow] = []
    for name in names:
        folder = _layout_root(Path(root), name)
        if name == "mosd":
            rows.extend(_mosd_rows(folder, video_rule, segmented=regions == "segmented"))
        else:
            rows.extend(_WRITERS[name](folder, video_rule))
    if split_rule == "random":
        rows = _random_rows(rows, seed)
    return rows


def index_files(root: str | os.PathLike[str], layout: str) -> list[Path]:
    """Return the files besides its rows' own that listing a layout reads (an index of boxes).

    Examples
    --------
    >>> from rgbd_rbf.datasets import sample_path
    >>> [p.name for p in index_files(sample_path() / "uw-scenes-v1", "uw-scenes-v1")]
    ['objects_index.csv']
    """
    names = list(LAYOUT_FOLDERS) if layout == "all" else [layout]
    found = [_layout_root(Path(root), name) / _MARKERS[name] for name in names]
    return [path for path in found if path.is_file()]


def _layout_root(root: Path, layout: str) -> Path:
    marker = _MARKERS[layout]
    for folder in (root / LAYOUT_FOLDERS[layout], root / layout, root):
        if (folder / marker).exists():
            return folder
    raise InputError(
        f"layout {layout!r}: {root} holds neither {marker} nor {LAYOUT_FOLDERS[layout]}/{marker}; "
        "give the layout's folder or the data root"
    )


def _random_rows(rows: list[ManifestRow], seed: int) -> list[ManifestRow]:
    # A class that the honest rules put in test only (the cereal box kept for rejection)
    # stays in test: it is not part of the training vocabulary.
    # (Also the segmented regions' ``background``: on test or on no side, never trained.)
    test_only = {r.label for r in rows} - {r.label for r in rows if r.split == "train"}
    splits = random_split([r.label for r in rows], seed=seed)
    return [
        replace(r, split="test" if r.label in test_only else s)
        for r, s in zip(rows, splits, strict=True)
    ]


def _mosd_rows(root: Path, _rule: str, *, segmented: bool = False) -> list[ManifestRow]:
    frame_rows = segmented_frame_rows if segmented else _mosd_frame_rows
    return [row for frame in _mosd_frames(root) for row in frame_rows(*frame)]


def _mosd_frames(root: Path) -> list[tuple[Path, str, str]]:
    """(path, class, split) of every mOSD frame of the layout."""
    frames = []
    for part, blocks in MOSD_CLASSES.items():
        for indices, label in blocks:
            for i in indices:
                path = root / part / f"{part}{i}.pcd"
                if not path.is_file():
                    raise InputError(f"mOSD layout: {path} not found")
                frames.append((path, label, "train" if part == "learn" else "test"))
    return frames


def missed_objects(root: str | os.PathLike[str]) -> list[ManifestRow]:
    """List the mOSD objects that ``regions="segmented"`` leaves out: no region matches them.

    Parameters
    ----------
    root : str or path-like
        The mOSD folder or a data root holding it (as :func:`layout_rows`).

    Returns
    -------
    list of ManifestRow
        The ground-truth rows (label-mask regions, as ``regions="ground-truth"`` writes them)
        of the objects no segmented region matches at IoU ≥ 0.5; a benchmark counts them as
        errors of every method.

    Examples
    --------
    On the real frames: ``len(missed_objects("../shared/data"))`` objects are missed; every
    other ground-truth object has exactly one segmented row with its object id.

    >>> missed_objects("/no/such/folder")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: layout 'mosd': /no/such/folder holds neither learn nor ...
    """
    missed: list[ManifestRow] = []
    for path, label, split in _mosd_frames(_layout_root(Path(root), "mosd")):
        lost = {f"{path.name}#{k}" for k in match_frame(path).missed}
        missed.extend(r for r in _mosd_frame_rows(path, label, split) if r.object in lost)
    return missed


def _mosd_frame_rows(path: Path, label: str, split: str) -> list[ManifestRow]:
    from rgbd_rbf.io import read_pcd

    cloud = read_pcd(path)
    if "label" not in cloud.fields:
        raise InputError(f"mOSD layout: {path} has no 'label' field")
    groups = np.unique(np.asarray(cloud.fields["label"]).astype(np.int64) // 10)
    return [
        ManifestRow(
            path,
            label,
            object=f"{path.name}#{k}",
            view=path.stem,
            split=split,
            region=f"{10 * k}-{10 * k + 9}",
        )
        for k in groups
        if k >= 2  # 0 = no point, 1 = table (labels 1–9)
    ]


def _uw_name(stem: str) -> dict[str, str]:
    match = _UW_NAME.match(stem)
    if match is None:
        raise InputError(f"UW file name {stem!r}: expected <category>_<n>_<video>_<frame>")
    return match.groupdict()


def _uw_object_rows(root: Path, rule: str) -> list[ManifestRow]:
    rows = []
    for category in UW_OBJECT_CATEGORIES:
        crops = sorted((root / "rgbd-dataset" / category).rglob("*_crop.png"))
        views = []
        for crop in crops:
            stem = crop.name[: -len("_crop.png")]
            if not crop.with_name(stem + "_maskcrop.png").is_file():
                continue  # apple_1_1_22: the dataset has no mask for it
            views.append((crop, _uw_name(stem)))
        rows.extend(_turntable_rows(views, rule))
    return rows


def _turntable_rows(
    views: Sequence[tuple[Path, dict[str, str]]], rule: str, *, coords: str = ""
) -> list[ManifestRow]:
    by_instance: dict[str, list[tuple[Path, dict[str, str]]]] = {}
    for view in views:
        by_instance.setdefault(view[1]["instance"], []).append(view)
    rows = []
    for instance_views in by_instance.values():
        split_of = _turntable_splitter(instance_views, rule)
        for path, name in instance_views:
            rows.append(
                ManifestRow(
                    path,
                    name["category"],
                    object=name["instance"],
                    view=f"{name['video']}_{name['frame']}",
                    split=split_of(name),
                    coords=coords,
                )
            )
    return rows


def _turntable_splitter(
    views: Sequence[tuple[Path, dict[str, str]]], rule: str
) -> Callable[[dict[str, str]], str]:
    videos = {int(name["video"]) for _, name in views}
    if len(videos) > 1:
        return lambda name: video_split(int(name["video"]), rule)
    # One turntable pass: contiguous blocks of frames, 5 frames left out between them.
    blocks = block_split([int(name["frame"]) for _, name in views], test_fraction=0.25, gap=5)
    return lambda name: blocks[int(name["frame"])]


def _uw_pcd_rows(root: Path, rule: str) -> list[ManifestRow]:
    clouds = sorted((root / "rgbd-dataset").rglob("*.pcd"))
    rows = _turntable_rows([(p, _uw_name(p.stem)) for p in clouds], rule, coords="uw")
    for path in sorted((root / "extra").glob("*.pcd")):
        name = _uw_name(path.stem)
        rows.append(
            ManifestRow(
                path,
                name["category"],
                object=name["instance"],
                view=f"{name['video']}_{name['frame']}",
                split="test",  # a single view of a class no model learns: a rejection probe
                coords="uw",
            )
        )
    return rows


def _desk_split(frame: int) -> str:
    if frame <= DESK1_TRAIN_LAST:
        return "train"
    return "test" if frame >= DESK1_TEST_FIRST else ""


def _uw_scene_rows(root: Path, _rule: str) -> list[ManifestRow]:
    index = root / "objects_index.csv"
    rows = []
    with index.open(newline="", encoding="utf-8") as handle:
        for cells in csv.DictReader(handle):
            if not cells["category"]:
                continue  # frames 1 and 98: no box
            top, bottom = int(cells["top"]), int(cells["bottom"])
            left, right = int(cells["left"]), int(cells["right"])
            depth = root / cells["depth_file"]
            frame = int(cells["view"])
            rows.append(
                ManifestRow(
                    depth,
                    cells["category"],
                    object=f"{cells['category']}_{cells['instance']}",
                    view=f"desk_1_{frame}",
                    split=_desk_split(frame),
                    # UW boxes: 1-based, inclusive → 0-based, bottom/right exclusive.
                    region=f"box:{top - 1},{left - 1},{bottom},{right}",
                    color=root / cells["file"],
                    intrinsics="uw",
                )
            )
    return rows


_WRITERS: dict[str, Callable[[Path, str], list[ManifestRow]]] = {
    "mosd": _mosd_rows,  # layout_rows passes ``segmented`` itself
    "uw-objects": _uw_object_rows,
    "uw-pcd": _uw_pcd_rows,
    "uw-scenes-v1": _uw_scene_rows,
}
_MARKERS = {
    "mosd": "learn",
    "uw-objects": "rgbd-dataset/apple",
    "uw-pcd": "rgbd-dataset/cap",
    "uw-scenes-v1": "objects_index.csv",
}


def write_manifest_for_layout(
    root: str | os.PathLike[str],
    layout: str,
    out_path: str | os.PathLike[str],
    *,
    split_rule: str = "default",
    seed: int = 0,
    regions: str = "ground-truth",
) -> list[ManifestRow]:
    """Write the manifest of a known layout (the ``rgbd-rbf manifest`` command).

    Parameters
    ----------
    root, layout, split_rule, seed, regions
        As :func:`layout_rows`.
    out_path : str or path-like
        The CSV to write (atomically); its paths are relative to its folder. It must not be
        one of the files the layout reads (a frame, a crop, an index).

    Returns
    -------
    list of ManifestRow
        The rows written (for a summary: :func:`format_split_counts`).

    Examples
    --------
    >>> import tempfile
    >>> from rgbd_rbf.datasets import sample_path
    >>> out = Path(tempfile.mkdtemp()) / "m.csv"
    >>> rows = write_manifest_for_layout(sample_path() / "uw-objects", "uw-objects", out)
    >>> sorted({r.label for r in rows})
    ['apple', 'ball', 'banana', 'bowl']
    """
    rows = layout_rows(root, layout, split_rule=split_rule, seed=seed, regions=regions)
    read = same_file(out_path, layout_files(root, layout, rows))
    if read is not None:
        raise InputError(
            f"{out_path}: is a file the {layout} layout reads ({read}); writing the manifest "
            "there would replace it: write to another path"
        )
    write_manifest(rows, out_path)
    return rows


def layout_files(
    root: str | os.PathLike[str], layout: str, rows: Iterable[ManifestRow]
) -> Iterator[Path]:
    """Yield every file a layout's manifest is made from: its index and its rows' files.

    Parameters
    ----------
    root, layout
        As :func:`layout_rows`.
    rows : iterable of ManifestRow
        The layout's rows (their paths relative to ``root`` or absolute).

    Examples
    --------
    >>> from rgbd_rbf.datasets import sample_path
    >>> root = sample_path() / "uw-scenes-v1"
    >>> rows = layout_rows(root, "uw-scenes-v1")
    >>> any(p.name == "objects_index.csv" for p in layout_files(root, "uw-scenes-v1", rows))
    True
    """
    yield from index_files(root, layout)
    for row in rows:
        yield from row_files(row, Path(root))


def combine_manifests(
    paths: Iterable[str | os.PathLike[str]],
    out_path: str | os.PathLike[str],
    *,
    strict: bool = True,
) -> list[ManifestRow]:
    """Concatenate several manifests into one (paths rewritten relative to ``out_path``).

    Parameters
    ----------
    paths : iterable of path-like
        The manifests, in order.
    out_path : str or path-like
        The combined CSV.
    strict : bool
        Passed to :func:`~rgbd_rbf.datasets.load_manifest` (bad rows fatal by default).

    Returns
    -------
    list of ManifestRow

    Examples
    --------
    >>> import tempfile
    >>> from rgbd_rbf.datasets import sample_path
    >>> out = Path(tempfile.mkdtemp()) / "both.csv"
    >>> m = sample_path() / "manifest.csv"
    >>> len(combine_manifests([m, m], out)) == 2 * len(load_manifest(m))
    True
    """
    rows: list[ManifestRow] = []
    for path in paths:
        rows.extend(load_manifest(path, strict=strict).rows)
    write_manifest(rows, out_path)
    return rows
