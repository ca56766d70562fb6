"""Where an object is in a manifest's file: the ``region`` cell and the kind of file.

A ``region`` cell is empty (the file is the object), raw label values of a labelled organized
PCD frame (``20-29``, ``20;21``, ``20-29;40``) or a box ``box:top,left,bottom,right``
(0-based rows/columns, bottom and right exclusive), or a region of the frame's default
segmentation ``segment:region,pixels`` (written by ``layout_rows(..., regions="segmented")``;
the pixel count lets a reader notice that the segmentation changed since the manifest was
written). :func:`path_kind` tells from the file's
name and its region how a manifest row is read (see :mod:`rgbd_rbf.datasets.manifest`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from rgbd_rbf.errors import InputError

__all__ = ["BoxRegion", "LabelRegion", "Region", "SegmentRegion", "parse_region", "path_kind"]

_CLOUD_SUFFIXES = (".pcd", ".ply")
_IMAGE_SUFFIXES = (".png", ".tif", ".tiff")
_LABEL_ITEM = re.compile(r"^\s*(\d+)\s*(?:-\s*(\d+)\s*)?$")


@dataclass(frozen=True)
class LabelRegion:
    """Raw label values of an object's points in a labelled organized PCD frame.

    Examples
    --------
    >>> parse_region("20-22;40").values
    (20, 21, 22, 40)
    """

    values: tuple[int, ...]


@dataclass(frozen=True)
class BoxRegion:
    """A bounding box: 0-based rows/columns, ``bottom`` and ``right`` exclusive.

    Examples
    --------
    >>> box = parse_region("box:10,20,30,60")
    >>> box.slices
    (slice(10, 30, None), slice(20, 60, None))
    """

    top: int
    left: int
    bottom: int
    right: int

    @property
    def slices(self) -> tuple[slice, slice]:
        """``(rows, cols)`` slices selecting the box in an ``(H, W, ...)`` array."""
        return slice(self.top, self.bottom), slice(self.left, self.right)

    def __str__(self) -> str:
        return f"box:{self.top},{self.left},{self.bottom},{self.right}"


@dataclass(frozen=True)
class SegmentRegion:
    """One region of an organized frame's default segmentation (`rgbd_rbf.segment`).

    Attributes
    ----------
    label : int
        The region's value in the segmentation's ``labels`` (≥ 1).
    pixels : int
        Its size in pixels when the manifest was written (a check, not a selector).

    Examples
    --------
    >>> region = parse_region("segment:3,1523")
    >>> region.label, region.pixels, str(region)
    (3, 1523, 'segment:3,1523')
    """

    label: int
    pixels: int

    def __str__(self) -> str:
        return f"segment:{self.label},{self.pixels}"


Region = LabelRegion | BoxRegion | SegmentRegion


def parse_region(spec: str) -> Region | None:
    """Parse a manifest ``region`` cell.

    Parameters
    ----------
    spec : str
        ``""`` (the file is the object), label values (``"20-29"``, ``"20;21"``) or
        ``"box:top,left,bottom,right"`` (0-based, bottom/right exclusive) or
        ``"segment:region,pixels"`` (a region of the frame's default segmentation).

    Returns
    -------
    LabelRegion, BoxRegion, SegmentRegion or None

    Raises
    ------
    InputError
        For any other syntax, an empty range or an empty box.

    Examples
    --------
    >>> parse_region("") is None
    True
    >>> parse_region("30-31")
    LabelRegion(values=(30, 31))
    >>> parse_region("box:0,0,5,5")
    BoxRegion(top=0, left=0, bottom=5, right=5)
    """
    spec = spec.strip()
    if not spec:
        return None
    if spec.lower().startswith("box:"):
        return _parse_box(spec)
    if spec.lower().startswith("segment:"):
        return _parse_segment(spec)
    return _parse_labels(spec)


def _parse_segment(spec: str) -> SegmentRegion:
    parts = spec[len("segment:") :].split(",")
    try:
        label, pixels = (int(p) for p in parts)
    except ValueError:
        raise InputError(
            f"region {spec!r}: expected segment:region,pixels with two integers"
        ) from None
    if label < 1 or pixels < 1:
        raise InputError(f"region {spec!r}: the region and its pixel count must be >= 1")
    return SegmentRegion(label, pixels)


def _parse_box(spec: str) -> BoxRegion:
    parts = spec[4:].split(",")
    try:
        top, left, bottom, right = (int(p) for p in parts)
    except ValueError:
        raise InputError(
            f"region {spec!r}: expected box:top,left,bottom,right with four integers"
        ) from None
    if min(top, left) < 0 or bottom <= top or right <= left:
        raise InputError(
            f"region {spec!r}: expected 0 <= top < bottom and 0 <= left < right "
            "(0-based, bottom/right exclusive)"
        )
    return BoxRegion(top, left, bottom, right)


def _parse_labels(spec: str) -> LabelRegion:
    values: list[int] = []
    for item in spec.split(";"):
        match = _LABEL_ITEM.match(item)
        if match is None:
            raise InputError(
                f"region {spec!r}: expected label values like '20-29' or '20;21', "
                "or a box 'box:top,left,bottom,right'"
            )
        low = int(match.group(1))
        high = int(match.group(2) or low)
        if high < low:
            raise InputError(f"region {spec!r}: range {low}-{high} is empty")
        values.extend(range(low, high + 1))
    return LabelRegion(tuple(sorted(set(values))))


def path_kind(path: Path, region: Region | None) -> str:
    """Classify a manifest path by its name and region.

    Returns
    -------
    str
        ``"uw-crop"`` (``*_crop.png``), ``"object"`` (a PCD/PLY holding one object),
        ``"labelled-frame"`` (organized PCD + label values), ``"segmented-frame"`` (organized
        PCD + a region of its segmentation), ``"cloud-box"`` (organized PCD + box),
        ``"rgbd-box"`` (depth image + box).

    Raises
    ------
    InputError
        When the combination makes no sense (e.g. a depth image without a box).

    Examples
    --------
    >>> path_kind(Path("apple_1_1_1_crop.png"), None)
    'uw-crop'
    >>> path_kind(Path("learn0.pcd"), LabelRegion((20,)))
    'labelled-frame'
    >>> path_kind(Path("learn0.pcd"), SegmentRegion(1, 8021))
    'segmented-frame'
    """
    name = path.name.lower()
    suffix = path.suffix.lower()
    if name.endswith("_crop.png"):
        if region is not None:
            raise InputError(f"{path.name}: a UW crop is one object; its region must be empty")
        return "uw-crop"
    if suffix in _CLOUD_SUFFIXES:
        if region is None:
            return "object"
        if isinstance(region, SegmentRegion):
            return "segmented-frame"
        return "labelled-frame" if isinstance(region, LabelRegion) else "cloud-box"
    if suffix in _IMAGE_SUFFIXES:
        if not isinstance(region, BoxRegion):
            raise InputError(
                f"{path.name}: a depth image needs a region 'box:top,left,bottom,right'"
            )
        return "rgbd-box"
    raise InputError(
        f"{path.name}: unknown kind of file {suffix!r}; expected .pcd, .ply, *_crop.png "
        "or a depth image (.png/.tif) with a box region"
    )
