"""Rotations of the honest split: every held-out side in turn, with nested inner folds.

One split, looked at and tuned to, flatters whatever was tuned on it. The
rotations here hold out, in turn, every part of the data that the honest split keeps apart,
and give each training side its own **inner folds** built by the same rule, so that a
default can be chosen by validation inside the training side only (nested validation).

How each row takes part (read from the ``objects`` / ``views`` / ``labels`` / ``splits``
columns of a feature table; nothing else is needed):

elevation rows (UW turntable, view ``<video>_<frame>``, an object seen in ≥ 2 videos)
    Leave-one-elevation-out: rotation *i* tests video ``E[i]`` of the sorted videos ``E``
    (1, 2, 4 = about 30°, 45°, 60°) and trains on the others.
sequence rows (a turntable object seen in one video, e.g. banana_1; a sweep frame
``<name>_<number>``, e.g. UW desk_1)
    Each object's span of frame numbers is cut into ``len(E)`` contiguous blocks (3 on the
    benchmark); rotation *i* tests block *i*. Training frames within ``gap`` frame numbers
    of the tested block are left out (neighbour frames are near-duplicates).
mOSD rows (view ``learn<k>`` / ``test<k>``)
    Both directions: ``learn>test`` (the dataset's own) and ``test>learn``.
probe rows (a label that the table has on its test side only, e.g. the one cereal box)
    On the test side of every rotation: a class no rotation trains on (rejection).
other rows
    Keep the table's own split in every rotation (``""`` rows are on neither side).

The components combine as a product: ``len(E)`` elevation/block positions × the mOSD
directions, 3 × 2 = 6 rotations on the benchmark, named ``video<v>:<direction>``
(``block<b>:…`` when no object has two videos; the direction is omitted without mOSD rows).
Blocks rotate with the elevations, so each block is tested twice, once per mOSD direction.

Inner folds of a training side (:attr:`Rotation.inner`): one fold per *training* position
(2 on the benchmark). Fold *j* validates on the *j*-th training video, the *j*-th training
block of each sequence (fit frames within ``gap`` of it left out), and the *j*-th of as many
contiguous chunks of the training mOSD part's frames, per label. So every inner fold
imitates the outer shift: a new elevation, a new stretch of a sweep, new mOSD scenes. With
three elevations an inner fold fits on one elevation only — a harder shift than the outer
one, which is the price of never looking at the test side.

:func:`~rgbd_rbf.datasets.holdouts.leave_one_class_out` and ``leave_one_instance_out``
(in ``holdouts.py``) derive, from any rotation, the rotations that hide a whole class or a
whole physical object from training.
"""

from __future__ import annotations

import re
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from rgbd_rbf.errors import InputError

__all__ = ["Fold", "ObjectMeta", "Rotation", "shift_rotations"]

_MOSD_VIEW = re.compile(r"^(learn|test)(\d+)$")
_DIRECTIONS = (("learn", "test"), ("test", "learn"))


class ObjectMeta(Protocol):
    """What the rotations read of a table: ``(n,)`` str arrays (a ``FeatureTable`` has them).

    Examples
    --------
    >>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
    >>> table: ObjectMeta = compute_features(load_sample_manifest(), cache=False, progress=False)
    >>> len(table.labels) == len(table.objects) == len(table.views) == len(table.splits)
    True
    """

    labels: np.ndarray
    objects: np.ndarray
    views: np.ndarray
    splits: np.ndarray


@dataclass(frozen=True, eq=False)
class Fold:
    """One inner fold of a training side: indices into the table, ``fit`` ∩ ``validation`` = ∅.

    Attributes
    ----------
    name : str
        ``"fold<j>"``, with what it holds out, e.g. ``"fold0:video1"``.
    fit, validation : (m,) int64
        Sorted row indices into the table (both subsets of the rotation's ``train``).

    Examples
    --------
    >>> fold = Fold("fold0:video1", np.array([0, 1, 4]), np.array([2, 3]))
    >>> np.intersect1d(fold.fit, fold.validation).size
    0
    """

    name: str
    fit: np.ndarray
    validation: np.ndarray


@dataclass(frozen=True, eq=False)
class Rotation:
    """One train/test rotation of a table, with the inner folds of its training side.

    Attributes
    ----------
    name : str
        E.g. ``"video1:learn>test"``; derived rotations append ``" -class=<c>"`` or
        ``" -object=<o>"``.
    train, test : (m,) int64
        Sorted row indices into the table; disjoint. Rows on neither side are gap frames
        (or rows the table itself puts on no side).
    inner : tuple of Fold
        Nested-validation folds of ``train`` (see the module docstring).
    test_video : int or None
        The UW video held out (None when no object has two videos).
    test_block : int
        The position held out (index of ``test_video`` in the sorted videos, or block index).
    direction : str
        ``"learn>test"``, ``"test>learn"``, or ``""`` without mOSD rows.
    unknown_labels : tuple of str
        Labels absent from ``train`` on purpose (``holdouts.leave_one_class_out``).
    new_objects : tuple of str
        Objects absent from ``train`` on purpose (``holdouts.leave_one_instance_out``).

    Examples
    --------
    >>> fold = Fold("fold0:video1", np.array([0, 1]), np.array([2, 3]))
    >>> rotation = Rotation("video2", np.arange(4), np.array([5, 6]), (fold,), 2, 1, "")
    >>> rotation.inner_groups().tolist()
    ['fit-only', 'fit-only', 'fold0:video1', 'fold0:video1']
    """

    name: str
    train: np.ndarray
    test: np.ndarray
    inner: tuple[Fold, ...]
    test_video: int | None
    test_block: int
    direction: str
    unknown_labels: tuple[str, ...] = field(default=())
    new_objects: tuple[str, ...] = field(default=())

    def inner_groups(self) -> np.ndarray:
        """Inner fold of each training row, for ``fit(X[train], y[train], groups=...)``.

        Returns
        -------
        (len(train),) str array
            The name of the fold that validates the row; ``"fit-only"`` for a row that no
            fold validates (a row of fixed split). Gap rows cannot be expressed as groups:
            use :attr:`inner` where the gap matters.

        Examples
        --------
        >>> fold = Fold("fold0:video1", np.array([1]), np.array([0]))
        >>> Rotation("video2", np.array([0, 1]), np.array([2]), (fold,), 2, 1, "").inner_groups()
        array(['fold0:video1', 'fit-only'], dtype='<U12')
        """
        out = np.full(len(self.train), "fit-only", dtype=object)
        for fold in self.inner:
            out[np.isin(self.train, fold.validation)] = fold.name
        return out.astype(str)


@dataclass(frozen=True)
class _Design:
    """Per-row roles (``(n,)`` arrays) that every rotation is cut from."""

    labels: np.ndarray
    kind: np.ndarray  # "elevation", "sequence", "mosd", "probe", "fixed"
    position: np.ndarray  # int: video index or block index (-1 where none)
    frame: np.ndarray  # int frame number (sequence rows) or mOSD index; -1 where none
    lows: np.ndarray  # (n, n_positions + 1) int: first frame number of each block, then end
    part: np.ndarray  # "learn"/"test" for mOSD rows, "" elsewhere
    split: np.ndarray
    videos: tuple[int, ...]
    n_positions: int
    directions: tuple[tuple[str, str], ...]


def shift_rotations(
    meta: ObjectMeta, *, gap: int = 5, blocks: int = 3, inner_folds: int | None = None
) -> list[Rotation]:
    """Every rotation of the honest split of a table (see the module docstring for the rule).

    Parameters
    ----------
    meta : FeatureTable or any object with ``labels, objects, views, splits`` (n,) arrays
    gap : int, default 5
        Frame numbers left out of a training side next to a held-out block.
    blocks : int, default 3
        Blocks per sequence when no object has two videos (otherwise one per video).
    inner_folds : int or None
        Inner folds per training side; default one per training position (2 on the
        benchmark).

    Returns
    -------
    list of Rotation
        Positions outer, mOSD directions inner: ``video1:learn>test``, ``video1:test>learn``,
        ``video2:learn>test``, ….

    Raises
    ------
    InputError
        Columns of different lengths, ``gap < 0``, ``blocks < 2`` or ``inner_folds < 1``.

    Examples
    --------
    >>> import numpy as np
    >>> class Meta:
    ...     labels = np.array(["ball"] * 6)
    ...     objects = np.array(["ball_1"] * 6)
    ...     views = np.array(["1_1", "1_2", "2_1", "2_2", "4_1", "4_2"])
    ...     splits = np.array(["train", "train", "test", "test", "train", "train"])
    >>> rotations = shift_rotations(Meta())
    >>> [(r.name, r.test.tolist()) for r in rotations]
    [('video1', [0, 1]), ('video2', [2, 3]), ('video4', [4, 5])]
    >>> [(f.name, f.validation.tolist()) for f in rotations[1].inner]
    [('fold0:video1', [0, 1]), ('fold1:video4', [4, 5])]
    """
    if gap < 0:
        raise InputError(f"gap must be >= 0 frame numbers; got {gap}")
    if blocks < 2:
        raise InputError(f"blocks must be >= 2; got {blocks}")
    if inner_folds is not None and inner_folds < 1:
        raise InputError(f"inner_folds must be >= 1; got {inner_folds}")
    design = _design(meta, blocks)
    n_inner = inner_folds if inner_folds is not None else max(1, design.n_positions - 1)
    return [
        _rotation(design, position, direction, gap, n_inner)
        for position in range(design.n_positions)
        for direction in design.directions
    ]


def _columns(meta: ObjectMeta) -> tuple[np.ndarray, ...]:
    columns = tuple(
        np.asarray(getattr(meta, name), dtype=str)
        for name in ("labels", "objects", "views", "splits")
    )
    lengths = {len(c) for c in columns}
    if len(lengths) != 1:
        raise InputError(
            "labels, objects, views and splits must have the same length; got "
            + ", ".join(str(len(c)) for c in columns)
        )
    return columns


def _design(meta: ObjectMeta, blocks: int) -> _Design:
    labels, objects, views, splits = _columns(meta)
    parsed = [_parse_view(v) for v in views]
    kind = _kinds(labels, objects, splits, parsed)
    elevation = [v for (v, _f, _p), k in zip(parsed, kind, strict=True) if k == "elevation"]
    videos = tuple(sorted({int(v) for v in elevation if v is not None}))
    n_positions = len(videos) if videos else blocks
    frames = np.array([-1 if f is None else f for _v, f, _p in parsed], dtype=np.int64)
    position, lows = _positions(kind, objects, frames, parsed, videos, n_positions)
    parts = np.array([p for _v, _f, p in parsed], dtype=str)
    present = {p for p, k in zip(parts, kind, strict=True) if k == "mosd"}
    directions = tuple(d for d in _DIRECTIONS if set(d) <= present) or (("", ""),)
    return _Design(
        labels, kind, position, frames, lows, parts, splits, videos, n_positions, directions
    )


def _kinds(
    labels: np.ndarray,
    objects: np.ndarray,
    splits: np.ndarray,
    parsed: list[tuple[int | None, int | None, str]],
) -> np.ndarray:
    """Return the role of every row (see the module docstring), ``(n,)`` str."""
    trained = set(labels[splits == "train"].tolist())
    probes = set(labels[splits == "test"].tolist()) - trained
    object_videos: dict[str, set[int]] = defaultdict(set)
    for obj, (video, _frame, _part) in zip(objects, parsed, strict=True):
        if video is not None:
            object_videos[str(obj)].add(video)
    kind = []
    for label, obj, (video, frame, part) in zip(labels, objects, parsed, strict=True):
        if label in probes:
            kind.append("probe")
        elif part:
            kind.append("mosd")
        elif video is not None and len(object_videos[str(obj)]) > 1:
            kind.append("elevation")
        else:
            kind.append("fixed" if frame is None else "sequence")
    return np.array(kind, dtype=str).reshape(-1)


def _parse_view(view: str) -> tuple[int | None, int | None, str]:
    """Parse a view into (video, frame, mOSD part).

    ``"2_41"`` → (2, 41, ""), ``"desk_1_33"`` → (None, 33, ""), ``"learn3"`` → (None, 3, "learn").
    """
    mosd = _MOSD_VIEW.match(view)
    if mosd is not None:
        return None, int(mosd.group(2)), mosd.group(1)
    head, _, tail = view.rpartition("_")
    if not tail.isdigit() or not head:
        return None, None, ""
    return (int(head), int(tail), "") if head.isdigit() else (None, int(tail), "")


def _positions(
    kind: np.ndarray,
    objects: np.ndarray,
    frame: np.ndarray,
    parsed: list[tuple[int | None, int | None, str]],
    videos: tuple[int, ...],
    n_positions: int,
) -> tuple[np.ndarray, np.ndarray]:
    """Position (video index or block index) of every row, and each sequence's block starts."""
    n = len(kind)
    position = np.full(n, -1, dtype=np.int64)
    lows = np.zeros((n, n_positions + 1), dtype=np.int64)
    spans: dict[str, list[int]] = defaultdict(list)
    for i in range(n):
        if kind[i] == "elevation":
            position[i] = videos.index(int(parsed[i][0] or 0))
        elif kind[i] == "sequence":
            spans[str(objects[i])].append(int(frame[i]))
    for obj, frames in spans.items():
        first, span = min(frames), max(frames) - min(frames) + 1
        # block b starts at the smallest frame f with (f - first) * n // span >= b
        starts = [first + -(-b * span // n_positions) for b in range(n_positions + 1)]
        rows = np.flatnonzero((kind == "sequence") & (objects == obj))
        lows[rows] = starts
        position[rows] = (frame[rows] - first) * n_positions // span
    return position, lows


def _rotation(
    design: _Design, position: int, direction: tuple[str, str], gap: int, n_inner: int
) -> Rotation:
    held = _held_out(design, position, direction[1])
    train = _drop_neighbours(design, ~held & _trainable(design), [position], gap)
    test = held | (design.kind == "probe") | ((design.kind == "fixed") & (design.split == "test"))
    video = design.videos[position] if design.videos else None
    head = f"video{video}" if video is not None else f"block{position}"
    name = f"{head}:{direction[0]}>{direction[1]}" if direction[0] else head
    train_index = np.flatnonzero(train)
    return Rotation(
        name,
        train_index,
        np.flatnonzero(test),
        _inner(design, train_index, position, direction[0], gap, n_inner),
        video,
        position,
        f"{direction[0]}>{direction[1]}" if direction[0] else "",
    )


def _held_out(design: _Design, position: int, mosd_part: str) -> np.ndarray:
    """Rows held out at ``position`` (elevation/sequence) or in the mOSD part ``mosd_part``."""
    rotating = np.isin(design.kind, ("elevation", "sequence"))
    held: np.ndarray = (rotating & (design.position == position)) | (
        (design.kind == "mosd") & (design.part == mosd_part)
    )
    return held


def _trainable(design: _Design) -> np.ndarray:
    fixed_test = (design.kind == "fixed") & (design.split != "train")
    trainable: np.ndarray = (design.kind != "probe") & ~fixed_test
    return trainable


def _drop_neighbours(
    design: _Design, keep: np.ndarray, held_positions: Sequence[int], gap: int
) -> np.ndarray:
    """``keep`` without the sequence frames within ``gap`` frame numbers of a held block."""
    out: np.ndarray = keep.copy()
    rows = np.flatnonzero(keep & (design.kind == "sequence"))
    for h in held_positions:
        before = design.lows[rows, h] - design.frame[rows]  # > 0: frame is before block h
        after = design.frame[rows] - (design.lows[rows, h + 1] - 1)  # > 0: after block h
        near = ((before > 0) & (before <= gap)) | ((after > 0) & (after <= gap))
        out[rows[near]] = False
    return out


def _inner(
    design: _Design,
    train_index: np.ndarray,
    test_position: int,
    mosd_part: str,
    gap: int,
    n_inner: int,
) -> tuple[Fold, ...]:
    in_train = np.zeros(len(design.kind), dtype=bool)
    in_train[train_index] = True
    positions = [p for p in range(design.n_positions) if p != test_position]
    chunks = _mosd_chunks(design, in_train, mosd_part, n_inner)
    folds = []
    for j in range(n_inner):
        held_positions = positions[j::n_inner]
        validation = in_train & (
            (
                np.isin(design.kind, ("elevation", "sequence"))
                & np.isin(design.position, held_positions)
            )
            | (chunks == j)
        )
        fit = _drop_neighbours(design, in_train & ~validation, held_positions, gap)
        what = [
            f"video{design.videos[p]}" if design.videos else f"block{p}" for p in held_positions
        ]
        if mosd_part:
            what.append(f"{mosd_part}-chunk{j}")
        folds.append(
            Fold(":".join([f"fold{j}", *what]), np.flatnonzero(fit), np.flatnonzero(validation))
        )
    return tuple(folds)


def _mosd_chunks(
    design: _Design, in_train: np.ndarray, mosd_part: str, n_chunks: int
) -> np.ndarray:
    """Chunk (0 … n_chunks − 1) of each training mOSD row: contiguous frames, per label."""
    chunk = np.full(len(design.kind), -1, dtype=np.int64)
    rows = np.flatnonzero(in_train & (design.kind == "mosd") & (design.part == mosd_part))
    for label in sorted(set(design.labels[rows])):
        mine = rows[design.labels[rows] == label]
        frames = np.unique(design.frame[mine])
        for j, block in enumerate(np.array_split(frames, n_chunks)):
            chunk[mine[np.isin(design.frame[mine], block)]] = j
    return chunk
