"""Rotations derived from a rotation: a whole class, or a whole physical object, held out.

`leave_one_class_out` hides each trained class from training (its rows become unknowns on the
test side); `leave_one_instance_out` hides each object instance of a class that has another
(a new instance of a known class). Both start from a `rgbd_rbf.datasets.rotations.Rotation`.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import replace

import numpy as np

from .rotations import _MOSD_VIEW, Fold, ObjectMeta, Rotation, _columns

__all__ = ["leave_one_class_out", "leave_one_instance_out"]


def leave_one_class_out(meta: ObjectMeta, rotation: Rotation) -> list[Rotation]:
    """Derive from ``rotation`` one rotation per trained class, that class hidden from training.

    The hidden class's rows all go to the test side (none of them was seen in training): they
    measure rejection (their empty-set rate), the other test rows known coverage.

    Parameters
    ----------
    meta : FeatureTable or ObjectMeta
        The table ``rotation`` was cut from.
    rotation : Rotation

    Returns
    -------
    list of Rotation
        One per class of ``rotation.train`` (sorted), named ``"<name> -class=<c>"``, with
        ``unknown_labels=(c,)``; inner folds without the class.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.datasets import shift_rotations
    >>> class Meta:
    ...     labels = np.array(["a", "a", "b", "b"])
    ...     objects = np.array(["a_1", "a_1", "b_1", "b_1"])
    ...     views = np.array(["1_1", "2_1", "1_1", "2_1"])
    ...     splits = np.array(["train", "test", "train", "test"])
    >>> hide_a = leave_one_class_out(Meta(), shift_rotations(Meta())[0])[0]
    >>> hide_a.name, hide_a.train.tolist(), hide_a.test.tolist()
    ('video1 -class=a', [3], [0, 1, 2])
    """
    labels = _columns(meta)[0]
    out = []
    for label in sorted(set(labels[rotation.train])):
        hidden = np.flatnonzero(labels == label)
        out.append(
            _without(rotation, hidden, f"{rotation.name} -class={label}", unknown_labels=(label,))
        )
    return out


def leave_one_instance_out(meta: ObjectMeta, rotation: Rotation) -> list[Rotation]:
    """Derive from ``rotation`` one rotation per physical object of a many-object class, hidden.

    A class takes part when the table holds two or more of its objects and another of them
    stays in training (the cap: UW ``cap_1`` turntable clouds and the desk_1 ``cap_4``). mOSD
    objects do not: the dataset has no instance ids across frames (every object-in-frame is
    its own id), so its learn/test direction is the scene-level shift already rotated.

    Parameters
    ----------
    meta : FeatureTable or ObjectMeta
        The table ``rotation`` was cut from.
    rotation : Rotation

    Returns
    -------
    list of Rotation
        One per (class, object), sorted, named ``"<name> -object=<o>"``, with
        ``new_objects=(o,)``: every row of the object on the test side, none in training.

    Examples
    --------
    >>> import numpy as np
    >>> from rgbd_rbf.datasets import shift_rotations
    >>> class Meta:
    ...     labels = np.array(["cap"] * 4)
    ...     objects = np.array(["cap_1", "cap_1", "cap_4", "cap_4"])
    ...     views = np.array(["1_1", "2_1", "desk_1_3", "desk_1_9"])
    ...     splits = np.array(["train", "test", "train", "test"])
    >>> base = shift_rotations(Meta(), gap=0)[0]
    >>> [(r.name, r.train.tolist()) for r in leave_one_instance_out(Meta(), base)]
    [('video1 -object=cap_1', [3]), ('video1 -object=cap_4', [1])]
    """
    labels, objects, views, _splits = _columns(meta)
    instances: dict[str, set[str]] = defaultdict(set)
    for label, obj, view in zip(labels, objects, views, strict=True):
        if _MOSD_VIEW.match(view) is None:
            instances[str(label)].add(str(obj))
    out = []
    for label in sorted(instances):
        for obj in sorted(instances[label]) if len(instances[label]) > 1 else ():
            hidden = np.flatnonzero(objects == obj)
            others = np.setdiff1d(rotation.train, hidden)
            if not np.any(labels[others] == label):
                continue  # no other instance of the class left to train on
            out.append(
                _without(rotation, hidden, f"{rotation.name} -object={obj}", new_objects=(obj,))
            )
    return out


def _without(
    rotation: Rotation,
    hidden: np.ndarray,
    name: str,
    *,
    unknown_labels: tuple[str, ...] = (),
    new_objects: tuple[str, ...] = (),
) -> Rotation:
    inner = tuple(
        Fold(f.name, np.setdiff1d(f.fit, hidden), np.setdiff1d(f.validation, hidden))
        for f in rotation.inner
    )
    return replace(
        rotation,
        name=name,
        train=np.setdiff1d(rotation.train, hidden),
        test=np.union1d(rotation.test, hidden),
        inner=inner,
        unknown_labels=unknown_labels,
        new_objects=new_objects,
    )
