"""The shift protocol's sections: label sets on every rotation of the honest split."""

from __future__ import annotations

from .core import (
    Node,
    Row,
    by_key,
    code,
    col,
    count,
    derived,
    fig,
    paragraphs,
    pct,
    share_of,
    table_of,
    text,
    with_share,
    worst_class,
)


def _at_floor(method: Node) -> str:
    """Hidden-class objects rejected on a test curve at the protocol's known-coverage floor."""
    best = next(node for key, node in method.items() if key.value.startswith("best_at_known_"))
    return "unreachable" if best.value is None else pct(best["unknown_rejected"])


def _at_preset(method: Node) -> str:
    """Hidden-class objects rejected at the preset's coverage of the new physical objects."""
    best = method["best_at_preset_coverage"]
    return "unreachable" if best.value is None else pct(best["unknown_rejected"])


def _baseline(methods: Node, kind: str) -> str:
    """The name of the first method of ``kind`` ("1-NN", "SVM conformal", ...) in a row."""
    return next(key.value for key, _ in methods.items() if key.value.startswith(kind))


def render_shift_protocol(data: Node) -> str:
    rotations = data["rotations"]
    first = next(iter(rotations))
    preset = f"rbf {data['preset'].value}"
    nn = _baseline(first["methods"], "1-NN top-1")
    equal = _baseline(first["methods"], "SVM conformal @")
    conformal = _baseline(first["loco"], "SVM conformal")
    nn_distance = _baseline(first["loco"], "1-NN distance")
    held_out = [(name, held) for name, rot in rotations.items() for held in rot["loio"]]
    other = [(key, text(key)) for key, _ in first["other"].items()]
    return paragraphs(
        f"Command: {code(data['command'])} (preset {code(data['preset'])}, commit "
        f"{code(data['commit'])}). Every figure is of a test side, looked at once to report; "
        "the preset and each baseline's transform were chosen on the training sides' inner "
        "folds (`benchmarks/select_robust.py`, `benchmarks/select_robust2.py`, then "
        "`benchmarks/select_robust3.py` for the novelty bound, `benchmarks/select_robust7.py` "
        "for the group weights, `benchmarks/select_robust12.py` for the form cues: "
        "[defaults.md](defaults.md)); earlier "
        "runs of the protocol saw the same test sides, no choice read them. Coverage: the "
        "true label is in the set; "
        "singleton-correct: the set is exactly the true label; known emptied / known wrong: "
        "known objects given the empty set / a non-empty set without their label.",
        "### Every method, mean and worst over the rotations",
        by_key(
            data["summary"],
            "method",
            [
                col("coverage", pct, "mean/coverage"),
                col("labels", fig, "mean/mean_labels"),
                col("singleton-correct", pct, "mean/singleton_correct"),
                col("known emptied", pct, "mean/known_emptied"),
                col("known wrong", pct, "mean/known_wrong"),
                col("worst known wrong", pct, "max_known_wrong"),
                col("top-1", pct, "mean/top1"),
                col("worst rotation", with_share, "worst_rotation"),
                col("worst class", worst_class, "worst_class"),
            ],
        ),
        "### Per rotation: the robust preset beside the best baselines",
        by_key(
            rotations,
            "rotation",
            [
                col("test objects", count, f"methods/{preset}/n"),
                col("coverage", pct, f"methods/{preset}/coverage"),
                col("labels", fig, f"methods/{preset}/mean_labels"),
                col("known emptied", pct, f"methods/{preset}/known_emptied"),
                col("known wrong", pct, f"methods/{preset}/known_wrong"),
                col("top-1", pct, f"methods/{preset}/top1"),
                col(f"{nn}", pct, f"methods/{nn}/top1"),
                col("conformal SVM at equal labels", pct, f"methods/{equal}/coverage"),
                col("worst class", with_share, f"methods/{preset}/worst_class"),
            ],
        ),
        "### Coverage per class, robust preset",
        _per_class(rotations, preset),
        "### Unknown objects: leave-one-class-out, at the preset's own thresholds",
        by_key(
            rotations,
            "rotation",
            [
                col(
                    "hidden classes' objects rejected", pct, "loco/default_threshold/unknown_empty"
                ),
                col("known coverage", pct, "loco/default_threshold/hit"),
                col("known wrong", pct, "loco/default_threshold/wrong"),
                col("AUROC of the max score", fig, f"loco/{preset}/auroc"),
                col("AUROC, nearest-sample distance", fig, "loco/nearest-sample distance/auroc"),
            ],
        ),
        "The baselines on the same hidden classes and their chosen representation: the "
        "split-conformal SVM's sets at their default level (calibrated on the inner folds "
        "without the hidden class) as they are, and the AUROC of the nearest training "
        "sample's distance in the nearest-neighbour baseline's representation; then, read "
        "off each test curve (a frontier, not a default), the most hidden-class objects "
        "rejected while known coverage stays at the protocol's floor, for the preset's max "
        "score and for that distance (a known object counts as covered when the nearest "
        "neighbour's answer is right).",
        by_key(
            rotations,
            "rotation",
            [
                col("conformal SVM: hidden rejected", pct, f"loco/{conformal}/unknown_empty"),
                col("conformal SVM: known coverage", pct, f"loco/{conformal}/known_coverage"),
                col("AUROC, conformal SVM", fig, f"loco/{conformal}/auroc"),
                col("AUROC, 1-NN distance", fig, f"loco/{nn_distance}/auroc"),
                col("at the floor: preset's max score", _at_floor, f"loco/{preset}"),
                col("at the floor: 1-NN distance", _at_floor, f"loco/{nn_distance}"),
            ],
        ),
        "The same hidden classes against the known objects seen on new physical objects "
        "only (the test side's mOSD boxes and cylinders, other objects than the training "
        "scenes'): the AUROC of telling the two apart, and the hidden-class objects each "
        "score rejects, read off the test curve, while as many of those known objects keep "
        "their label as the preset's sets keep (a frontier, not a default; unreachable where "
        "the method covers fewer of them even with nothing rejected).",
        by_key(
            rotations,
            "rotation",
            [
                col("preset's coverage of them", pct, "loco/new_instances/preset_coverage"),
                col("AUROC: preset", fig, f"loco/new_instances/{preset}/auroc"),
                col("AUROC: paper", fig, "loco/new_instances/rbf paper/auroc"),
                col("AUROC: 1-NN distance", fig, f"loco/new_instances/{nn_distance}/auroc"),
                col(
                    "rejected at that coverage: preset", _at_preset, f"loco/new_instances/{preset}"
                ),
                col("paper", _at_preset, "loco/new_instances/rbf paper"),
                col("1-NN distance", _at_preset, f"loco/new_instances/{nn_distance}"),
                col("conformal SVM", _at_preset, f"loco/new_instances/{conformal}"),
            ],
        ),
        "### A physical object never seen: leave-one-instance-out",
        table_of(
            held_out,
            [
                ("rotation", lambda h: text(h[0])),
                ("object (class)", lambda h: f"{text(h[1]['object'])} ({text(h[1]['label'])})"),
                ("method", lambda h: text(h[1]["method"])),
                ("objects", lambda h: count(h[1]["n"])),
                ("coverage", lambda h: pct(h[1]["coverage"])),
                ("wrong singletons", lambda h: pct(h[1]["wrong_singletons"])),
                ("empty set", lambda h: pct(h[1]["empty"])),
            ],
        ),
        "### Objects from other captures",
        by_key(
            rotations,
            "rotation",
            [
                col(f"{other[0][1]}: coverage", share_of("coverage"), f"other/{other[0][0].value}"),
                col(f"{other[1][1]}: empty set", share_of("empty"), f"other/{other[1][0].value}"),
                col(f"{other[2][1]}: empty set", share_of("empty"), f"other/{other[2][0].value}"),
            ],
        ),
    )


def _per_class(rotations: Node, method: str) -> str:
    """Coverage per class (rows) and rotation (columns)."""
    first = next(iter(rotations))
    return table_of(
        [label for label, _ in first["methods"][method]["per_class"].items()],
        [
            ("class", text),
            *(
                (
                    text(name),
                    lambda label, rot=rot: pct(
                        rot["methods"][method]["per_class"][label.value]["coverage"]
                    ),
                )
                for name, rot in rotations.items()
            ),
        ],
    )


def headline_shift_protocol(data: Node) -> list[Row]:
    robust = data["summary"][f"rbf {data['preset'].value}"]
    nn_name = _baseline(data["summary"], "1-NN top-1")
    nn = data["summary"][nn_name]
    return [
        Row(
            "Label sets on viewpoints never trained on (robust preset, every rotation)",
            f"true label in the set: {pct(robust['mean']['coverage'])} (mean), "
            f"{fig(robust['mean']['mean_labels'])} labels per object, wrong non-empty sets "
            f"{pct(robust['mean']['known_wrong'])}",
            f"{pct(robust['worst_rotation'][1])} on {text(robust['worst_rotation'][0])}; "
            f"class {text(robust['worst_class'][0])} {pct(robust['worst_class'][2])}",
        ),
        Row(
            "One nearest neighbour, top-1, same rotations and features (its chosen transform)",
            f"{pct(nn['mean']['top1'])} correct (mean)",
            f"{pct(nn['worst_rotation'][1])} on {text(nn['worst_rotation'][0])}",
        ),
        _headline_unknown(data["rotations"]),
    ]


def _headline_unknown(rotations: Node) -> Row:
    """Leave-one-class-out at the preset's own thresholds: mean and worst rotation."""
    rejected = {
        key: rot["loco"]["default_threshold"]["unknown_empty"] for key, rot in rotations.items()
    }
    worst = min(rejected, key=lambda key: rejected[key].value)
    return Row(
        "Classes never trained (each hidden in turn, every rotation), at the default",
        f"given the empty set: {pct(derived('mean', rejected.values()))} (mean)",
        f"{pct(rejected[worst])} on {text(worst)}",
    )


def _each(items: Node, key: str) -> list[Node]:
    """The entry ``key`` of every element of a JSON list."""
    return [e[key] for e in items]
