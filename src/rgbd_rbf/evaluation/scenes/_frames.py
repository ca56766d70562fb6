"""Scene frames with ground truth: the UW desk_1 sweep and the organized mOSD frames.

Where the frames lie in a data folder, their labelled boxes or per-pixel objects, the filter
side each belongs to (the two filter rotations ``A`` / ``B`` of the background selection),
and the rotations that test them with a model trained on every other labelled object
(``benchmarks/bench_scenes.py`` states the protocol).
"""

from __future__ import annotations

import csv
import itertools
import subprocess
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.datasets import ManifestRow, write_manifest
from rgbd_rbf.io import read_frame, read_pcd

__all__ = [
    "DESK",
    "DESK_FRAMES",
    "MOSD",
    "MOSD_INDEXES",
    "PROBE_LABELS",
    "Box",
    "SceneFrame",
    "SceneRotation",
    "desk_blocks",
    "desk_frames",
    "load_frame",
    "mosd_frames",
    "mosd_truth",
    "rotations",
    "train_model",
]

DESK = "uw-rgbd-scenes-v1-desk1-cv2015"
DESK_FRAMES = "rgbd-dataset/desk/desk_1"
MOSD = "osd-mosd-pcl"
MOSD_INDEXES = (
    "frames_index.csv",
    "frames_index_learn17-32.csv",
    "frames_index_test44-64-even.csv",
)
DESK_BLOCKS = 3
GAP = 5  # frame numbers either side of a tested desk block left out of training
DESK_SIDE_A_LAST = 49  # desk frames 1-49 are on filter rotation A's tuning side
PROBE_LABELS = ("cereal_box",)  # one view: a class no model can learn


@dataclass(frozen=True)
class Box:
    """A labelled box of a desk frame: rows ``top:bottom``, columns ``left:right`` (0-based)."""

    label: str
    top: int
    bottom: int
    left: int
    right: int


@dataclass(frozen=True)
class SceneFrame:
    """One report frame: where it is, its kind, its ground truth and its filter side."""

    name: str
    kind: str  # desk, or the mOSD scene category
    path: Path
    color: Path | None = None
    number: int = 0  # frame number
    split: str = ""  # mOSD learn/test
    label: str = ""  # the class of every object of a classed mOSD frame
    boxes: tuple[Box, ...] = field(default=())
    side: str = ""  # the filter rotation that tunes on it: "A" or "B"

    @property
    def source(self) -> str:
        """``"desk"`` or ``"mosd"``."""
        return "desk" if self.kind == "desk" else "mosd"


def desk_frames(data: Path) -> list[SceneFrame]:
    """Return the desk_1 frames shipped (the odd ones), in order, with their boxes.

    ``data`` is the shared data folder; the boxes come from ``desk_1.mat`` (read with SciPy),
    converted from UW's 1-based inclusive bounds to 0-based exclusive ones. Frames 1–49 are
    on filter side ``A``, the others on ``B``.

    Examples
    --------
    >>> frames = desk_frames(Path("../shared/data"))  # doctest: +SKIP
    >>> len(frames), frames[0].name, frames[0].side, frames[-1].side  # doctest: +SKIP
    (49, 'desk_1_1', 'A', 'B')
    """
    root = data / DESK / DESK_FRAMES
    import scipy.io

    mat = scipy.io.loadmat(root.parent / "desk_1.mat", squeeze_me=True, struct_as_record=False)
    frames = []
    for number, cell in enumerate(mat["bboxes"], start=1):
        depth = root / f"desk_1_{number}_depth.png"
        if not depth.is_file():
            continue  # the folder ships the odd frames
        empty = isinstance(cell, np.ndarray) and cell.size == 0
        structs: Any = [] if empty else np.atleast_1d(cell)
        boxes = tuple(
            Box(str(s.category), int(s.top) - 1, int(s.bottom), int(s.left) - 1, int(s.right))
            for s in structs
        )
        frames.append(
            SceneFrame(
                f"desk_1_{number}", "desk", depth, depth.with_name(f"desk_1_{number}.png"),
                number=number, boxes=boxes, side="A" if number <= DESK_SIDE_A_LAST else "B",
            )
        )  # fmt: skip
    return frames


def mosd_frames(data: Path) -> list[SceneFrame]:
    """Return every organized mOSD frame of the folder's indexes, sorted by split and number.

    Sides: within each (split, scene category) list sorted by frame number, the frames at
    even positions are on filter side ``A``, the others on ``B``.

    Examples
    --------
    >>> frames = mosd_frames(Path("../shared/data"))  # doctest: +SKIP
    >>> sorted({f.split for f in frames})  # doctest: +SKIP
    ['learn', 'test']
    """
    frames = []
    for name in MOSD_INDEXES:
        with (data / MOSD / name).open(newline="", encoding="utf-8") as handle:
            for row in csv.DictReader(handle):
                path = data / MOSD / row["file"]
                frames.append(
                    SceneFrame(
                        path.stem, row["osd_category"], path, split=row["split"],
                        number=int(path.stem.removeprefix(row["split"])),
                        label=row["implied_object_class"],
                    )
                )  # fmt: skip
    frames.sort(key=lambda f: (f.split, f.kind, f.number))
    sided = []
    for _, group in itertools.groupby(frames, key=lambda f: (f.split, f.kind)):
        sided += [replace(f, side="AB"[i % 2]) for i, f in enumerate(group)]
    return sorted(sided, key=lambda f: (f.split, f.number))


def load_frame(frame: SceneFrame) -> Any:
    """Read the frame: a UW depth and colour pair, or an mOSD point cloud."""
    if frame.kind == "desk":
        return read_frame(frame.path, frame.color, "uw", depth_encoding="mm")
    return read_pcd(frame.path)


def mosd_truth(path: Path) -> np.ndarray:
    """``(H, W) int64``: the ground-truth object of every pixel of an mOSD frame, 0 = none."""
    cloud = read_pcd(path)
    label = np.asarray(cloud.fields["label"]).astype(np.int64).reshape(cloud.xyz.shape[:2])
    return np.where(label >= 20, label // 10, 0)


@dataclass(frozen=True)
class SceneRotation:
    """Frames tested together, and which rows of the ``all`` layout train their model."""

    name: str
    frames: tuple[SceneFrame, ...]
    train: Callable[[ManifestRow], bool]


def desk_blocks(frames: Sequence[SceneFrame]) -> list[list[SceneFrame]]:
    """Return the desk frames in ``DESK_BLOCKS`` contiguous blocks (the first one longer)."""
    return [list(b) for b in np.array_split(np.array(frames, dtype=object), DESK_BLOCKS)]


def _desk_number(row: ManifestRow) -> int | None:
    view = row.view
    return int(view.rsplit("_", 1)[1]) if view.startswith("desk_1_") else None


def _mosd_split(row: ManifestRow) -> str | None:
    stem = Path(row.path).stem
    for split in ("learn", "test"):
        if stem.startswith(split) and stem.removeprefix(split).isdigit():
            return split
    return None


def rotations(data: Path) -> list[SceneRotation]:
    """Return the desk blocks' rotations, then both mOSD directions (learn>test, test>learn).

    A desk block is tested with a model trained without the desk rows of that block and of
    the frames within ``GAP`` frame numbers of it; an mOSD direction trains on one split's
    objects and tests the other split's frames and every mixed and complex frame.

    Examples
    --------
    >>> [r.name for r in rotations(Path("../shared/data"))]  # doctest: +SKIP
    ['desk:block1', 'desk:block2', 'desk:block3', 'mosd:learn>test', 'mosd:test>learn']
    """
    out = []
    for b, block in enumerate(desk_blocks(desk_frames(data)), start=1):
        lo, hi = block[0].number - GAP, block[-1].number + GAP

        def desk_train(row: ManifestRow, lo: int = lo, hi: int = hi) -> bool:
            number = _desk_number(row)
            return number is None or not lo <= number <= hi

        out.append(SceneRotation(f"desk:block{b}", tuple(block), desk_train))
    mosd = mosd_frames(data)
    classless = [f for f in mosd if f.kind in ("mixed", "complex")]
    for learn, test in (("learn", "test"), ("test", "learn")):
        report = [f for f in mosd if f.split == test and f not in classless] + classless

        def mosd_train(row: ManifestRow, learn: str = learn) -> bool:
            split = _mosd_split(row)
            return split is None or split == learn

        out.append(SceneRotation(f"mosd:{learn}>{test}", tuple(report), mosd_train))
    return out


def train_model(
    rows: Sequence[ManifestRow], rotation: SceneRotation, work: Path, preset: str | None = None
) -> tuple[Path, Path]:
    """Write the rotation's manifest and train it with ``rgbd-rbf train``: (manifest, model).

    Every row the rotation trains on, except :data:`PROBE_LABELS`, is marked ``train``; the
    command runs with its defaults (the package's preset, or ``--preset preset``) in a
    subprocess.

    Examples
    --------
    >>> from rgbd_rbf.datasets import layout_rows
    >>> data, work = Path("../shared/data"), Path("/tmp")
    >>> rotation = rotations(data)[0]  # doctest: +SKIP
    >>> manifest, model = train_model(layout_rows(data, "all"), rotation, work)  # doctest: +SKIP
    """
    chosen = [
        replace(r, split="train" if rotation.train(r) and r.label not in PROBE_LABELS else "")
        for r in rows
    ]
    slug = rotation.name.replace(":", "_").replace(">", "-")
    manifest, model = work / f"{slug}.csv", work / f"{slug}.npz"
    write_manifest(chosen, manifest)
    command = [sys.executable, "-m", "rgbd_rbf", "train", str(manifest), "-o", str(model), "-q"]
    command += ["--preset", preset] if preset is not None else []
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return manifest, model
