"""Manifest rows → labelled objects: the object's points and colours, read from its file.

How each kind of ``path`` (see :func:`~rgbd_rbf.datasets.path_kind`) becomes one object:

``object`` (PCD/PLY)
    Every finite point of the cloud (``coords=uw`` clouds are turned into the camera frame:
    ``(x, y, z)_camera = (x, −z, y)_uw``).
``uw-crop``
    :func:`rgbd_rbf.io.uw.read_uw_crop`; with ``clean=True`` the largest depth-connected part
    of the mask (:func:`rgbd_rbf.features.clean_object_points`), which drops the flying pixels
    and background that UW's automatic masks hold.
``labelled-frame`` (organized PCD)
    The finite points whose ``label`` field is one of the region's values. Ground-truth masks:
    no cleaning (mOSD objects are made of several disjoint labelled parts).
``segmented-frame`` (organized PCD, region ``segment:<region>,<pixels>``)
    The points of one region of the frame's default segmentation
    (:func:`rgbd_rbf.datasets.segmented.frame_segmentation`); a region whose size is not the
    row's (the segmentation changed since the manifest was written) is refused.
``rgbd-box`` / ``cloud-box``
    The frame is back-projected (depth+colour) or read (organized PCD); every support surface
    of the whole frame is removed as the default pipeline removes them
    (:func:`rgbd_rbf.segmentation.remove_support_planes`, default parameters; nothing is
    removed when no dominant plane is found); the box is segmented
    (:func:`rgbd_rbf.segmentation.segment_points`,
    ``max_gap`` = :data:`BOX_SEGMENTATION`), and the object is the largest region. Chosen by
    the rule of ``benchmarks/select_box_crops.py`` over the dominant plane alone (whose
    leftover bands of a desk joined a can or a mug to the desk behind it: training views
    0.3–0.5 m long) and the frame's default segmentation.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.errors import InputError
from rgbd_rbf.io import CameraIntrinsics, PointCloud, resolve_intrinsics

from .manifest import BoxRegion, LabelRegion, Manifest, ManifestReport, ManifestRow, RowProblem
from .manifest import parse_region as _parse_region
from .region_cells import SegmentRegion
from .segmented import frame_segmentation

__all__ = [
    "BOX_SEGMENTATION",
    "LabelledObject",
    "largest_region_in_box",
    "load_object",
    "load_samples",
    "row_intrinsics",
]

BOX_SEGMENTATION: dict[str, Any] = {
    "max_gap": 0.01,
    "min_size": 50,
    "supports": "remove_support_planes",
}
"""Parameters for ``box:`` regions (metres, pixels): the gap of
:func:`rgbd_rbf.segmentation.segment_points`, as ``segment_frame``'s default (tuned on mOSD
learn frames); ``min_size`` is lower because a box holds one object; the supports removed
first (:func:`~rgbd_rbf.segmentation.remove_support_planes` with its defaults)."""


@dataclass(frozen=True, eq=False)
class LabelledObject:
    """One labelled object of a manifest, with its points.

    Attributes
    ----------
    label, object, view, split : str
        From the manifest row (``object`` = physical object id, ``view`` = view id).
    path : Path
        The file it was read from.
    region : str
        The row's region spec (empty when the file is the object).
    points : (N, 3) float64
        Metres, camera frame (x right, y down, z forward).
    colors : (N, 3) uint8
        RGB of the points.
    line : int
        The manifest line (0 when built in code).

    Examples
    --------
    >>> import numpy as np
    >>> obj = LabelledObject("cup", "cup_1", "1_1", "train", Path("x.pcd"), "",
    ...                      np.zeros((3, 3)), np.zeros((3, 3), np.uint8))
    >>> obj.n_points, obj.signature.shape
    (3, (12,))
    """

    label: str
    object: str
    view: str
    split: str
    path: Path
    region: str
    points: np.ndarray = field(repr=False)
    colors: np.ndarray = field(repr=False)
    line: int = 0

    @property
    def n_points(self) -> int:
        """Number of points."""
        return len(self.points)

    @functools.cached_property
    def signature(self) -> np.ndarray:
        """``(12,)`` float64: the signature with the default settings (computed once)."""
        from rgbd_rbf.features import compute_signature

        return compute_signature(self.points, self.colors)


def row_intrinsics(row: ManifestRow, base: Path | None = None) -> CameraIntrinsics:
    """Return the :class:`~rgbd_rbf.io.CameraIntrinsics` of a depth+colour row.

    The row's ``intrinsics`` cell through :func:`rgbd_rbf.io.resolve_intrinsics`: ``kinect_v1``
    (or empty) → :data:`rgbd_rbf.io.KINECT_V1`; ``uw`` → :data:`rgbd_rbf.io.UW_KINECT`; else a
    JSON file, relative to ``base`` (the manifest's folder).

    Examples
    --------
    >>> row_intrinsics(ManifestRow(Path("d.png"), "cup", intrinsics="uw")).fx
    570.3
    """
    return resolve_intrinsics(row.intrinsics, base)


def load_object(
    row: ManifestRow, *, clean: bool = True, base: Path | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Read the points and colours of one manifest row's object.

    Parameters
    ----------
    row : ManifestRow
    clean : bool
        Drop flying pixels and background from UW crops (see the module docstring).
    base : Path, optional
        Folder that relative ``intrinsics`` JSON paths are relative to.

    Returns
    -------
    points : (N, 3) float64
        Metres, camera frame.
    colors : (N, 3) uint8

    Raises
    ------
    InputError
        The object is empty or the region does not fit the file.
    FileFormatError
        A file cannot be read.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> row = load_sample_manifest().rows[0]
    >>> points, colors = load_object(row)
    >>> points.shape[1], colors.dtype.name
    (3, 'uint8')
    """
    region = _parse_region(row.region)
    points, colors = _READERS[row.kind](row, region, clean, base)
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    colors = np.asarray(colors, dtype=np.uint8).reshape(-1, 3)
    if len(points) == 0:
        raise InputError(f"{row.path.name}: the object is empty (no point with depth)")
    return points, colors


def _read_cloud(path: Path) -> PointCloud:
    from rgbd_rbf.io import read_pcd, read_ply

    return read_ply(path) if path.suffix.lower() == ".ply" else read_pcd(path)


def _cloud_colour(cloud: PointCloud, path: Path) -> np.ndarray:
    if cloud.rgb is None:
        raise InputError(f"{path.name}: the cloud has no colour (rgb/rgba field)")
    return np.asarray(cloud.rgb)


def _object_points(
    row: ManifestRow, _region: object, _clean: bool, _base: Path | None
) -> tuple[np.ndarray, np.ndarray]:
    cloud = _read_cloud(row.path)
    xyz = np.asarray(cloud.xyz, dtype=np.float64).reshape(-1, 3)
    rgb = _cloud_colour(cloud, row.path).reshape(-1, 3)
    keep = np.isfinite(xyz).all(axis=1)
    xyz = xyz[keep]
    if row.coords.lower() == "uw":  # UW PCDs: x right, y forward (depth), z up
        xyz = np.stack([xyz[:, 0], -xyz[:, 2], xyz[:, 1]], axis=1)
    return xyz, rgb[keep]


def _crop_points(
    row: ManifestRow, _region: object, clean: bool, _base: Path | None
) -> tuple[np.ndarray, np.ndarray]:
    from rgbd_rbf.features import cleaned_points
    from rgbd_rbf.io.uw import read_uw_crop

    crop = read_uw_crop(row.path)
    if not clean:
        return crop.points, crop.colors
    return cleaned_points(crop.organized_points, crop.color, crop.mask)


def _labelled_points(
    row: ManifestRow, region: LabelRegion, _clean: bool, _base: Path | None
) -> tuple[np.ndarray, np.ndarray]:
    cloud = _frame_cloud(row.path)
    if "label" not in cloud.fields:
        raise InputError(f"{row.path.name}: region {row.region!r} needs a 'label' field")
    labels = np.asarray(cloud.fields["label"]).astype(np.int64)
    xyz = np.asarray(cloud.xyz, dtype=np.float64)
    keep = np.isin(labels, region.values) & np.isfinite(xyz).all(axis=-1)
    return xyz[keep], _cloud_colour(cloud, row.path)[keep]


def _segment_points(
    row: ManifestRow, region: SegmentRegion, _clean: bool, _base: Path | None
) -> tuple[np.ndarray, np.ndarray]:
    labels = frame_segmentation(row.path)
    keep = labels == region.label
    found = int(keep.sum())
    if found != region.pixels:
        raise InputError(
            f"{row.path.name}: region {row.region!r}: the frame's segmentation now gives region "
            f"{region.label} {found} pixels, not {region.pixels}; the segmentation changed since "
            "the manifest was written: write it again (rgbd-rbf manifest --regions segmented)"
        )
    cloud = _frame_cloud(row.path)
    xyz = np.asarray(cloud.xyz, dtype=np.float64)
    keep &= np.isfinite(xyz).all(axis=-1)
    return xyz[keep], _cloud_colour(cloud, row.path)[keep]


def _box_points(
    row: ManifestRow, region: BoxRegion, _clean: bool, base: Path | None
) -> tuple[np.ndarray, np.ndarray]:
    if row.kind == "rgbd-box":
        xyz, rgb, valid = _rgbd_frame(
            row.path, row.color, row_intrinsics(row, base), row.depth_encoding or "mm"
        )
    else:
        xyz, rgb, valid = _organized_frame(row.path)
    keep = _main_region_in_box(xyz, valid, region, row)
    return np.asarray(xyz, dtype=np.float64)[keep], rgb[keep]


def _main_region_in_box(
    xyz: np.ndarray, valid: np.ndarray, box: BoxRegion, row: ManifestRow
) -> np.ndarray:
    height, width = xyz.shape[:2]
    if box.bottom > height or box.right > width:
        raise InputError(f"{row.path.name}: {box} outside the {height}×{width} frame")
    return largest_region_in_box(xyz, valid, box)


def largest_region_in_box(xyz: np.ndarray, valid: np.ndarray, box: BoxRegion) -> np.ndarray:
    """Return the largest depth-gap region of a box's valid pixels, as a frame mask.

    Parameters
    ----------
    xyz : (H, W, 3) float array
        Organized cloud, metres.
    valid : (H, W) bool
        The pixels that may belong to an object (finite, on no support).
    box : BoxRegion
        Inside the frame.

    Returns
    -------
    (H, W) bool
        The region (:func:`rgbd_rbf.segmentation.segment_points` with
        :data:`BOX_SEGMENTATION`'s gap and least size, inside the box), all False if none.

    Examples
    --------
    Two surfaces a metre apart; inside the box the nearer one (12 of its 16 columns) is larger:

    >>> from rgbd_rbf.datasets import parse_region
    >>> rows, cols = np.mgrid[0:12, 0:20].astype(np.float32)
    >>> xyz = np.stack([cols * 0.002, rows * 0.002, np.ones_like(rows)], axis=-1)
    >>> xyz[:, 12:, 2] = 2.0
    >>> mask = largest_region_in_box(xyz, np.ones((12, 20), bool), parse_region("box:0,0,12,16"))
    >>> int(mask.sum()), bool(mask[:, :12].all())
    (144, True)
    """
    from rgbd_rbf.segmentation import segment_points

    rows, cols = box.slices
    labels = segment_points(
        np.ascontiguousarray(xyz[rows, cols]),
        valid=np.ascontiguousarray(valid[rows, cols]),
        max_gap=BOX_SEGMENTATION["max_gap"],
        min_size=int(BOX_SEGMENTATION["min_size"]),
    )
    counts = np.bincount(labels.ravel())
    counts[0] = 0
    keep = np.zeros(xyz.shape[:2], dtype=bool)
    if counts.max() > 0:
        keep[rows, cols] = labels == counts.argmax()
    return keep


# a frame's (xyz (H, W, 3) float32, rgb (H, W, 3) uint8, valid (H, W) bool)
_Arrays = tuple[np.ndarray, np.ndarray, np.ndarray]


def _stamp(path: Path | None) -> tuple[int, int]:
    """(mtime, size) so that the frame memo below never serves a file that changed."""
    if path is None:
        return (0, 0)
    stat = path.stat()
    return (stat.st_mtime_ns, stat.st_size)


def _frame_cloud(path: Path) -> PointCloud:
    return _frame_cloud_memo(path, _stamp(path))


def _organized_frame(path: Path) -> _Arrays:
    cloud = _frame_cloud(path)
    if not cloud.is_organized:
        raise InputError(f"{path.name}: a box region needs an organized cloud")
    return _with_supports_removed(path, _stamp(path), None, (0, 0))


def _rgbd_frame(
    depth: Path, color: Path | None, intrinsics: CameraIntrinsics, encoding: str
) -> _Arrays:
    return _with_supports_removed(
        depth, _stamp(depth), (color, intrinsics, encoding), _stamp(color)
    )


# One frame often holds several objects (mOSD: 2–4, desk_1: up to 3): read it once.
@functools.lru_cache(maxsize=2)
def _frame_cloud_memo(path: Path, _stamp: tuple[int, int]) -> PointCloud:
    return _read_cloud(path)


@functools.lru_cache(maxsize=2)
def _with_supports_removed(
    path: Path,
    _stamp: tuple[int, int],
    rgbd: tuple[Path | None, CameraIntrinsics, str] | None,
    _color_stamp: tuple[int, int],
) -> _Arrays:
    """``(xyz (H, W, 3) float32, rgb (H, W, 3) uint8, valid (H, W) bool)`` of a frame."""
    from rgbd_rbf.segmentation import remove_support_planes

    if rgbd is None:
        cloud = _frame_cloud(path)
        xyz, rgb = np.asarray(cloud.xyz, dtype=np.float32), _cloud_colour(cloud, path)
    else:
        xyz, rgb = _read_rgbd_frame(path, *rgbd)
    return xyz, rgb, remove_support_planes(xyz).valid


def _read_rgbd_frame(
    depth: Path, color: Path | None, intrinsics: CameraIntrinsics, encoding: str
) -> tuple[np.ndarray, np.ndarray]:
    from rgbd_rbf.geometry import backproject
    from rgbd_rbf.io import read_rgbd

    frame = read_rgbd(depth, color, intrinsics=intrinsics, depth_encoding=encoding)
    if frame.color is None:
        raise InputError(f"{depth.name}: a box region needs the colour image")
    assert frame.depth is not None and frame.intrinsics is not None  # a depth frame has both
    return backproject(frame.depth, frame.intrinsics), frame.color


_READERS: dict[str, Callable[..., tuple[np.ndarray, np.ndarray]]] = {
    "object": _object_points,
    "uw-crop": _crop_points,
    "labelled-frame": _labelled_points,
    "segmented-frame": _segment_points,
    "rgbd-box": _box_points,
    "cloud-box": _box_points,
}


def load_samples(
    manifest: Manifest,
    *,
    clean: bool = True,
    strict: bool = False,
    rows: Iterable[ManifestRow] | None = None,
) -> tuple[list[LabelledObject], ManifestReport]:
    """Read every object of a manifest.

    Parameters
    ----------
    manifest : Manifest
        From :func:`~rgbd_rbf.datasets.load_manifest`.
    clean : bool
        As :func:`load_object`.
    strict : bool
        Raise on the first row whose object cannot be read (empty, unreadable file), naming the
        manifest and line; otherwise skip it and record it in the report.
    rows : iterable of ManifestRow, optional
        A subset of ``manifest.rows`` (e.g. :func:`~rgbd_rbf.datasets.select_split`'s).

    Returns
    -------
    objects : list of LabelledObject
    report : ManifestReport
        The manifest's report plus the rows skipped here.

    Examples
    --------
    >>> from rgbd_rbf.datasets import load_sample_manifest
    >>> objects, report = load_samples(load_sample_manifest())
    >>> report.n_skipped, objects[0].points.dtype.name
    (0, 'float64')
    """
    report = ManifestReport(
        manifest.report.path, manifest.report.n_rows, list(manifest.report.problems)
    )
    objects = []
    for row in manifest.rows if rows is None else rows:
        try:
            points, colors = load_object(row, clean=clean, base=manifest.path.parent)
        except (InputError, OSError) as err:
            if strict:
                raise InputError(f"{manifest.path}: line {row.line}: {err}") from err
            report.problems.append(RowProblem(row.line, str(err)))
            continue
        objects.append(
            LabelledObject(
                row.label, row.object, row.view, row.split, row.path, row.region,
                points, colors, row.line,
            )
        )  # fmt: skip
    return objects, report
