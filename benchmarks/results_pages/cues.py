"""The surface cues' section: the rule that weighed them, then the test sides it did not read."""

from __future__ import annotations

from .core import Node, code, count, derived, fig, paragraphs, pct, table, text, with_share
from .rules import _baseline_rule_table


def _inner_tops(data: Node) -> str:
    """The baseline term's two 1-NN parts per rotation, on the inner folds."""
    plain, cues = data["baseline_top1"]["plain"], data["baseline_top1"]["nn_with_cues"]
    return table(
        ["rotation", "best baseline without the cues (inner folds)", "1-NN with the cues"],
        ([text(k), pct(v), pct(cues[k.value])] for k, v in plain.items()),
    )


def _test_sides(data: Node) -> str:
    """Coverage of every candidate per rotation's test side, beside 1-NN with and without."""
    sides = data["test_sides"]
    names = [k for k, _ in sides.items()]
    rotations = [k for k, _ in sides[names[0].value].items()]
    nn = data["nn_test_top1"]
    header = ["rotation", *(f"{text(n)}: coverage" for n in names),
              "1-NN top-1", "1-NN top-1 with the cues"]  # fmt: skip
    rows = [
        [text(r), *(pct(sides[n.value][r.value]["coverage"]) for n in names),
         pct(nn[r.value]["plain"]), pct(nn[r.value]["with_cues"])]
        for r in rotations
    ]  # fmt: skip
    return table(header, rows)


def _test_classes(data: Node) -> str:
    """Per candidate over the test sides: the box, the cylinder, the worst class, the errors."""
    rows = []
    for name, sides in data["test_sides"].items():
        each = [side for _, side in sides.items()]
        rows.append([
            text(name),
            pct(derived("min", (s["box"] for s in each))),
            pct(derived("min", (s["cylinder"] for s in each))),
            with_share(min(each, key=lambda s: s["worst_class"][1].value)["worst_class"]),
            pct(derived("max", (s["known_emptied"] for s in each))),
            pct(derived("max", (s["known_wrong"] for s in each))),
        ])  # fmt: skip
    return table(
        ["candidate", "box, worst rotation", "cylinder, worst rotation", "worst class",
         "known emptied, worst", "known wrong, worst"],
        rows,
    )  # fmt: skip


def _inner_worst(data: Node) -> str:
    """Each candidate's worst class per rotation on the inner folds."""
    candidates = list(data["candidates"])
    rotations = [k for k, _ in data["baseline_top1"]["plain"].items()]
    rows = [
        [text(r), *(with_share(c["validation"][i]["worst_class"]) for c in candidates)]
        for i, r in enumerate(rotations)
    ]
    return table(["rotation", *(text(c["name"]) for c in candidates)], rows)


def _desk_blocks(data: Node) -> str:
    """Median of each cue per desk_1 class and sweep block (named by its rotations)."""
    names = list(data["cues"])
    rows = []
    for position, block in data["desk_block_medians"].items():
        for label, medians in block.items():
            if label.value != "frames":
                rows.append([text(position), text(label),
                             *(fig(medians[n.value]) for n in names)])  # fmt: skip
    return table(["desk block held out with", "class", *(text(n) for n in names)], rows)


def _elevations(data: Node) -> str:
    """Median of each cue per turntable class and camera elevation."""
    names = list(data["cues"])
    rows = []
    for label, videos in data["cue_medians"].items():
        for video, medians in videos.items():
            rows.append([text(label), text(video), *(fig(medians[n.value]) for n in names)])
    return table(["class", "elevation", *(text(n) for n in names)], rows)


def _second_rule(data: Node) -> str:
    """The second rule's candidates: the score with the new-instance term, its figures."""
    rows = []
    for c in data["second_rule"]["candidates"]:
        each = list(c["instance"])
        rows.append([
            text(c["name"]), fig(c["score_D"], 4),
            fig(derived("max", list(c["instance_term"])), 3),
            pct(derived("min", (e["coverage"] for e in each))),
            pct(derived("max", (e["wrong_singletons"] for e in each))),
        ])  # fmt: skip
    return table(
        ["candidate", "score with the new-instance term (worst rotation)",
         "largest new-instance term", "hidden pseudo-instances covered, worst rotation",
         "wrong singletons on them, worst rotation"],
        rows,
    )  # fmt: skip


def _second_baselines(data: Node) -> str:
    """The best baseline on the hidden pseudo-instances, without and with the cues."""
    rows = []
    for rotation, f in data["second_rule"]["instance_figures"].items():
        plain, cues = f["baselines_plain"], f["baselines_cues"]
        rows.append([text(rotation), count(f["n"]),
                     pct(derived("max", (v for _, v in plain.items()))),
                     pct(derived("max", (v for _, v in cues.items())))])  # fmt: skip
    return table(
        ["rotation", "hidden views", "best baseline top-1 on them",
         "best baseline top-1 with the cues"],
        rows,
    )  # fmt: skip


def _no_cover(data: Node) -> str:
    """A clause when no method covers any hidden object on any rotation (a frontier)."""
    covered = [
        figures.value["coverage"]
        for _, side in data["instances"].items()
        for _, methods in side.items()
        for name, figures in methods.items()
        if name.value != "n"
    ]
    if covered and max(covered) == 0:
        return (" (no method covers a hidden cap on any rotation, with or without the cues: "
                "a frontier of these features, not of the sets alone)")  # fmt: skip
    return ""


def _instances(data: Node) -> str:
    """Per hidden cap and method, over the rotations: coverage, wrong singletons, empty sets."""
    per_rotation = [side for _, side in data["instances"].items()]
    objects = [k for k, _ in per_rotation[0].items()]
    rows = []
    for obj in objects:
        methods = [k for k, _ in per_rotation[0][obj.value].items() if k.value != "n"]
        for method in methods:
            each = [
                side[obj.value][method.value] for side in per_rotation if obj.value in side.value
            ]
            rows.append([
                text(obj), text(method),
                pct(derived("min", (e["coverage"] for e in each))),
                pct(derived("max", (e["wrong_singletons"] for e in each))),
                pct(derived("max", (e["empty"] for e in each))),
            ])  # fmt: skip
    return table(
        ["hidden object", "method", "coverage, worst rotation", "wrong singletons, worst",
         "empty, worst"],
        rows,
    )  # fmt: skip


def _third_rule(data: Node) -> str:
    """The third rule's candidates: the score with the desk's scene term, its figures."""
    second = {c["name"].value: c for c in data["second_rule"]["candidates"]}
    rows = []
    for c in data["third_rule"]["candidates"]:
        each = list(c["scene"])
        rows.append([
            text(c["name"]), fig(second[c["name"].value]["score_D"], 4), fig(c["score_E"], 4),
            pct(derived("min", (e["found_share"] for e in each))),
            fig(derived("max", (e["false_per_frame"] for e in each)), 2),
        ])  # fmt: skip
    return table(
        ["candidate", "score with the new-instance term", "score with the scene term too",
         "held-out desk block: worst found", "most false sets per frame"],
        rows,
    )  # fmt: skip


def _frame_cost(data: Node) -> str:
    """The cues' cost per desk frame beside the preset's, measured in the rule's run."""
    cost = data["frame_cost"]
    ms = cost["median_cpu_ms"]
    return (
        f"Cost, measured in the same run: {count(cost['frames'])} desk frames recognized with "
        f"the defaults, alternating, three times each; median CPU per frame {fig(ms['robust'], 1)} "
        f"ms with today's preset and {fig(ms['robust-surface'], 1)} ms with "
        f"`robust-surface`, a ratio of {fig(cost['ratio'], 3)}."
    )


def render_study_surface_cues(data: Node) -> str:
    chosen = data["chosen"]
    return paragraphs(
        f"Command: {code(data['command'])}. The five surface cues of a region's points "
        "(`rgbd_rbf.features.surface_cues`: how its normals gather into faces or spread "
        "along an arc or a dome, free of its size and colour) weighed as a sixth feature "
        "group of the robust preset, by the twelfth rule's loss and tie with the baseline "
        "term, a 1-NN given the cues being one of the baselines. The choice reads the inner "
        f"folds only (docstring, committed before the run). The first rule's choice: "
        f"{code(chosen)}.",
        _baseline_rule_table(data),
        "The cues lose on the inner folds for the RBF sets, and the 1-NN given them is below "
        "the best baseline without them on every rotation's inner folds:",
        _inner_tops(data),
        "An inner fold fits one half of a training side (one turntable elevation, one block "
        "of the desk sweep) and validates on the other. With the cues, the inner folds' "
        "worst classes are the desk sweep's can and mug and the mOSD cylinder:",
        _inner_worst(data),
        "How far the cues move between the blocks of the desk sweep, whose viewpoint changes "
        "along it (medians per class; the can's third normal eigenvalue, the spread of the "
        "normals over its side and its top as the camera sees them, moves the most):",
        _desk_blocks(data),
        "And between the turntable elevations:",
        _elevations(data),
        "**The test sides, read once after the choice** (a frontier, not a default; the "
        "cues were looked at there before the rule was written, docstring). With two "
        "elevations trained, the 1-NN given the cues gains on every test side and is above "
        "every candidate on each: a baseline the sets do not reach.",
        _test_sides(data),
        _test_classes(data),
        "**The second rule** (docstring; written after the figures above were seen) scores "
        "the same candidates with the fourteenth rule's new-instance term: pseudo-instances "
        "of the mOSD classes (views grouped by their box sides) hidden from each training "
        "side in turn. It reads the training sides only. Chosen: "
        f"{code(data['chosen_second'])}; it left out the scene term, which needed the "
        "recognizer to compute the cues.",
        _second_rule(data),
        _second_baselines(data),
        "**The third rule** (docstring; written after the second rule's figures were seen, "
        "once the pipeline computes the cues: `FeatureSettings(surface=True)`, the "
        "`robust-surface` preset) adds the nineteenth rule's scene term: desk blocks held "
        "out inside each desk rotation's training side, the same regions asked of every "
        f"candidate. Chosen: {code(data['chosen_third'])}.",
        _third_rule(data),
        _frame_cost(data),
        "A physical object never trained (leave-one-instance-out: each cap hidden from "
        "training in turn, every view of it queried), the worst over the rotations"
        + _no_cover(data)
        + ":",
        _instances(data),
    )
