"""Joining the states of disjoint classes trained apart."""

from __future__ import annotations

import pytest

from rgbd_rbf.classify import ClassifierState, RBFSetClassifier
from rgbd_rbf.errors import InputError


def test_merge_joins_disjoint_classes_and_refuses_the_rest():
    a = RBFSetClassifier().fit([[0.0], [0.1]], ["cup", "cup"]).state_
    b = RBFSetClassifier().fit([[5.0], [5.1]], ["box", "box"]).state_
    merged = ClassifierState.merge([a, b])
    assert merged.classes.tolist() == ["box", "cup"]
    assert merged.models[1].networks[0] is not a.models[0].networks[0]  # copies
    with pytest.raises(InputError, match=r"a class is in several states"):
        ClassifierState.merge([a, a])
    wide = RBFSetClassifier().fit([[0.0, 1.0], [0.1, 1.0]], ["mug", "mug"]).state_
    assert a.shared_differences(wide) == ["groups", "input_shift", "input_scale"]
    with pytest.raises(InputError, match=r"differ in their shared values \['groups'"):
        ClassifierState.merge([a, wide])
