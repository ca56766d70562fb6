"""Recognized scene frames: every region's label set, geometry and role.

A region's role is what the ground truth makes of it: on a desk frame an ``object`` (the
object region of a labelled box), a ``part`` (another region of a box) or ``unlabelled``
(no box); on an mOSD frame an ``object`` (matches a ground-truth object at IoU ≥ 0.5) or
``background``. `Regions` stacks the regions of many frames for the background selection.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from rgbd_rbf.datasets import match_regions
from rgbd_rbf.evaluation.scenes._frames import Box, SceneFrame, load_frame, mosd_truth
from rgbd_rbf.features import BackgroundRule, RegionGeometry
from rgbd_rbf.models import TrainedModel
from rgbd_rbf.recognition import FrameRecognizer

__all__ = [
    "Recognized",
    "Regions",
    "desk_roles",
    "filter_figures",
    "mosd_roles",
    "recognize_frames",
]

LOG = Callable[[str], None]


@dataclass(frozen=True, eq=False)
class Recognized:
    """One recognized frame: every region classified, with its geometry and role.

    Made by `recognize_frames`; `Regions.of` stacks the regions of many.

    Examples
    --------
    >>> from pathlib import Path
    >>> from rgbd_rbf.evaluation.scenes import desk_frames
    >>> frames = desk_frames(Path("../shared/data"))[:1]  # doctest: +SKIP
    >>> rec = recognize_frames(Path("model.npz"), frames, print)[0]  # doctest: +SKIP
    >>> sorted(set(rec.roles))  # doctest: +SKIP
    ['object', 'part', 'unlabelled']
    """

    frame: SceneFrame
    labels: np.ndarray  # (H, W) int32
    sets: list[tuple[str, ...]]
    signatures: np.ndarray  # (R, 12)
    geometry: RegionGeometry
    roles: np.ndarray  # (R,) str: object, background, unlabelled, part
    owner: np.ndarray  # (R,) int: desk box / mOSD object index, -1 none
    main: np.ndarray  # (R,) bool: the object region of its box / object
    fragment: np.ndarray  # (R,) bool: mOSD, most pixels on ground-truth objects
    n_truth: int  # labelled objects of the frame: desk boxes, mOSD ground-truth objects
    background_seconds: float
    seconds: float


def recognize_frames(model_path: Path, frames: Sequence[SceneFrame], log: LOG) -> list[Recognized]:
    """Recognize every frame with the model file's settings, no region marked.

    Every background test is off, so every region is classified and its geometry measured;
    each region's role comes from the frame's ground truth (desk boxes or mOSD objects).
    ``log`` is called with one line per frame.

    Examples
    --------
    >>> from rgbd_rbf.evaluation.scenes import mosd_frames
    >>> frames = mosd_frames(Path("../shared/data"))[:2]  # doctest: +SKIP
    >>> [len(r.sets) for r in recognize_frames(Path("model.npz"), frames, print)]  # doctest: +SKIP
    """
    model = TrainedModel.load(model_path, predict_only=True)  # its own settings
    # every test off: all regions classified, their geometry measured
    recognizer = FrameRecognizer(model, background_rule=BackgroundRule())
    out = []
    for frame in frames:
        objects = recognizer(load_frame(frame))
        assert recognizer.labels is not None and recognizer.geometry is not None
        labels = recognizer.labels.copy()
        n = len(objects)
        if frame.kind == "desk":
            roles, n_truth = desk_roles(labels, n, frame.boxes), len(frame.boxes)
        else:
            truth = mosd_truth(frame.path)
            roles, n_truth = mosd_roles(labels, n, truth), int(np.unique(truth).size - 1)
        out.append(
            Recognized(
                frame, labels, [o.label_set for o in objects],
                np.array([o.signature for o in objects]).reshape(n, -1),
                recognizer.geometry, *roles,
                n_truth, recognizer.timings["background"], sum(recognizer.timings.values()),
            )
        )  # fmt: skip
        log(f"  {frame.name}: {n} regions")
    return out


Roles = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def desk_roles(labels: np.ndarray, n: int, boxes: Iterable[Box]) -> Roles:
    """Return the roles of a desk frame's regions: (role, owner box, object region, False)."""
    boxes = list(boxes)
    sizes = np.bincount(labels.ravel(), minlength=n + 1)[1:]
    inside = np.zeros((n, len(boxes)), np.int64)
    for j, b in enumerate(boxes):
        window = labels[b.top : b.bottom, b.left : b.right].ravel()
        inside[:, j] = np.bincount(window, minlength=n + 1)[1:]
    owner = np.full(n, -1)
    if boxes:
        best = inside.argmax(axis=1)
        owner = np.where(2 * inside[np.arange(n), best] >= np.maximum(sizes, 1), best, -1)
    main = np.zeros(n, bool)
    for j in range(len(boxes)):
        mine = np.flatnonzero(owner == j)
        if mine.size:
            main[mine[np.argmax(inside[mine, j])]] = True
    roles = np.where(main, "object", np.where(owner >= 0, "part", "unlabelled"))
    return roles, owner, main, np.zeros(n, bool)


def mosd_roles(labels: np.ndarray, n: int, truth: np.ndarray) -> Roles:
    """Roles of an mOSD frame's regions: matched objects and background."""
    match = match_regions(labels, truth)
    index = {int(o): k for k, o in enumerate(match.objects)}
    owner = np.array([index.get(int(o), -1) if o else -1 for o in match.matched], dtype=int)
    on_objects = np.bincount(labels.ravel(), weights=(truth > 0).ravel(), minlength=n + 1)[1:]
    fragment = (owner < 0) & (2 * on_objects >= match.region_pixels)
    roles = np.where(owner >= 0, "object", "background")
    return roles, owner, owner >= 0, fragment


@dataclass(frozen=True, eq=False)
class Regions:
    """The regions of a set of frames, stacked: geometry, source and role, ``(N,)`` each.

    Attributes
    ----------
    geometry : RegionGeometry
        Every region's geometry.
    source : (N,) str
        ``"desk"`` or ``"mosd"``.
    role : (N,) str
        ``object``, ``part``, ``unlabelled`` (desk) or ``background`` (mOSD).
    fragment : (N,) bool
        mOSD background whose pixels lie mostly on ground-truth objects.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.features import RegionGeometry
    >>> g = RegionGeometry(*(np.array(v) for v in ([1.0, 1.2], [0.1, 0.9], [0.1, 0.3],
    ...                                            [0.0, 0.0])))
    >>> regions = Regions(g, np.array(["mosd", "mosd"]), np.array(["object", "background"]),
    ...                   np.zeros(2, bool))
    >>> regions.role.tolist()
    ['object', 'background']
    """

    geometry: RegionGeometry
    source: np.ndarray
    role: np.ndarray
    fragment: np.ndarray

    @classmethod
    def of(cls, recs: Sequence[Recognized]) -> Regions:
        """Stack the regions of ``recs``, frame after frame.

        Examples
        --------
        >>> recs = recognize_frames(Path("model.npz"), [], print)  # doctest: +SKIP
        >>> Regions.of(recs).source  # doctest: +SKIP
        """

        def stack(name: str) -> np.ndarray:
            return np.concatenate([getattr(r.geometry, name) for r in recs])

        geometry = RegionGeometry(**{f.name: stack(f.name) for f in fields(RegionGeometry)})
        source = np.concatenate([np.full(len(r.sets), r.frame.source) for r in recs])
        return cls(
            geometry,
            source,
            np.concatenate([r.roles for r in recs]),
            np.concatenate([r.fragment for r in recs]),
        )


def filter_figures(regions: Regions, marked: np.ndarray) -> dict[str, Any]:
    """Return objects lost and background marked: the selection's and the report's figures.

    ``marked``: ``(N,)`` bool, the regions a rule marks. Shares are rounded to 4 digits and
    None where no region has that role.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.features import RegionGeometry
    >>> g = RegionGeometry(*(np.ones(3) for _ in range(4)))
    >>> regions = Regions(g, np.array(["mosd"] * 3),
    ...                   np.array(["object", "background", "background"]), np.zeros(3, bool))
    >>> f = filter_figures(regions, np.array([False, True, False]))
    >>> f["objects_lost"], f["mosd_background_marked"], f["desk_unlabelled_marked"]
    (0.0, 0.5, None)
    """
    obj = regions.role == "object"
    mosd, desk = regions.source == "mosd", regions.source == "desk"
    bg, unl = regions.role == "background", regions.role == "unlabelled"

    def share(mask: np.ndarray) -> float | None:
        return None if not mask.any() else round(float(marked[mask].mean()), 4)

    kept_bg = bg & ~marked
    return {
        "objects": int(obj.sum()),
        "objects_lost": share(obj),
        "mosd_objects_lost": share(obj & mosd),
        "desk_objects_lost": share(obj & desk),
        "mosd_background": int(bg.sum()),
        "mosd_background_marked": share(bg),
        "desk_unlabelled": int(unl.sum()),
        "desk_unlabelled_marked": share(unl),
        "desk_parts_marked": share(regions.role == "part"),
        "kept_background_kinds": {
            "fragment": int((kept_bg & regions.fragment).sum()),
            "support": int((kept_bg & ~regions.fragment).sum()),
        },
    }
