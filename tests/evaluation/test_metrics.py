import numpy as np
import pytest

from rgbd_rbf.errors import InputError
from rgbd_rbf.evaluation import set_metrics, top1_accuracy

CLASSES = ["ball", "box", "cup"]
# rows: true label, then the set over (ball, box, cup)
CASES = [
    ("ball", [1, 0, 0]),  # singleton correct
    ("ball", [1, 1, 0]),  # correct, multi-labelled
    ("ball", [0, 0, 0]),  # empty -> false negative
    ("box", [0, 0, 1]),  # wrong singleton -> false negative
    ("box", [1, 1, 1]),  # correct, multi-labelled
    ("cup", [0, 0, 1]),  # singleton correct
    ("plant", [0, 0, 0]),  # unknown, rejected
    ("plant", [0, 1, 1]),  # unknown, two labels
]


@pytest.fixture
def report():
    y = [c for c, _ in CASES]
    sets = np.array([s for _, s in CASES], dtype=bool)
    return set_metrics(sets, y, CLASSES)


def test_overall_counts_exact(report):
    o = report.overall
    assert (o.n, o.correct, o.multi_labelled, o.false_negatives) == (6, 4, 2, 2)
    assert (o.empty, o.singleton_correct) == (1, 2)
    assert o.coverage == pytest.approx(4 / 6)
    assert o.mean_labels == pytest.approx((1 + 2 + 0 + 1 + 3 + 1) / 6)


def test_per_class_counts_exact(report):
    ball, box, cup = (report.per_class[c] for c in CLASSES)
    assert (ball.n, ball.correct, ball.multi_labelled, ball.empty) == (3, 2, 1, 1)
    assert (box.n, box.correct, box.multi_labelled, box.false_negatives) == (2, 1, 1, 1)
    assert (cup.n, cup.singleton_correct, cup.coverage, cup.mean_labels) == (1, 1, 1.0, 1.0)
    assert list(report.per_class) == CLASSES


def test_unknown_reported_apart(report):
    u = report.unknown
    assert (u.n, u.empty, u.mean_labels) == (2, 1, 1.0)


def test_to_dict_keys(report):
    d = report.to_dict()
    assert set(d) == {"overall", "per_class", "unknown"}
    assert set(d["overall"]) == {
        "n",
        "correct",
        "multi_labelled",
        "false_negatives",
        "empty",
        "wrong",
        "singleton_correct",
        "coverage",
        "mean_labels",
    }
    assert set(d["unknown"]) == {"n", "empty", "mean_labels"}
    assert report.overall.multi_label_share == pytest.approx(0.5)


def test_absent_class_left_out_and_empty_group():
    r = set_metrics(np.zeros((1, 2), bool), ["x"], ["x", "y"])
    assert list(r.per_class) == ["x"]
    assert r.unknown.n == 0 and r.unknown.mean_labels is None


def test_integer_labels_match_string_classes():
    r = set_metrics(np.array([[False, True]]), [2], np.array([1, 2]))
    assert r.overall.correct == 1


def test_bad_shape_raises():
    with pytest.raises(InputError, match=r"shape \(n_objects, n_classes\) = \(2, 3\)"):
        set_metrics(np.zeros((2, 2), bool), ["a", "b"], CLASSES)


def test_non_boolean_raises():
    with pytest.raises(InputError, match="boolean array; got dtype"):
        set_metrics(np.zeros((1, 3)), ["a"], CLASSES)


def test_top1_accuracy():
    assert top1_accuracy(["a", "b", "b", "a"], ["a", "b", "a", "a"]) == 0.75
    with pytest.raises(InputError, match="same length"):
        top1_accuracy(["a"], ["a", "b"])


def test_package_serves_sibling_modules_lazily():
    import rgbd_rbf.evaluation as ev

    assert callable(ev.segmentation_quality) and "segmentation_quality" in dir(ev)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = ev.nope


def test_rates_and_worst_class_exact():
    sets = np.array([[True, False], [True, True], [False, False], [False, True], [True, False]])
    r = set_metrics(sets, ["cup", "cup", "cup", "box", "box"], ["cup", "box"])
    cup, box = r.per_class["cup"], r.per_class["box"]
    assert (cup.singleton_rate, cup.empty_rate) == (1 / 3, 1 / 3)
    assert (box.singleton_rate, box.empty_rate) == (0.5, 0.0)
    assert r.worst_class() == ("box", box)  # box 1/2 < cup 2/3
    empty = set_metrics(np.zeros((0, 2), bool), [], ["cup", "box"])
    assert empty.overall.singleton_rate is None and empty.overall.empty_rate is None
    assert empty.worst_class() is None
