"""Scenes and background regions: what is stated about every region of a frame."""

from __future__ import annotations

from collections.abc import Callable

from .core import Node, Row, count, fig, paragraphs, pct, table, table_of, text


def _found_false(mode: str) -> Callable[[Node], str]:
    """``found · false sets per frame`` of one rotation in one mode."""
    return lambda rot: (
        f"{pct(rot[mode]['all']['found_share'])} · {fig(rot[mode]['all']['false_per_frame'])}"
    )


def _mean_worst(data: Node, mode: str, source: str, key: str, show: Callable[..., str]) -> str:
    """``mean · worst (rotation)`` of one summary figure."""
    s = data["summary"][mode][source]
    return (
        f"{show(s[key + '_mean'])} · {show(s[key + '_worst'])} ({text(s[key + '_worst_rotation'])})"
    )


BACKGROUND_TESTS = ("max_depth", "max_extent", "min_height", "max_base", "min_extent")
OUTLINE_TESTS = ("max_cut", "min_thickness", "max_attached")


def _marks_by_reason(report: Node) -> str:
    return ", ".join(
        f"{text(k)} {count(n)}" for k, n in report["marked_by_reason"].items() if n.value
    )


def _shares(rule: Node) -> str:
    return ", ".join("–" if rule.get(k) is None else fig(rule[k], None) for k in OUTLINE_TESTS)


def render_scenes(data: Node) -> str:
    rotations = list(data["rotations"])
    filters = list(data["background_rule"]["rotations"])
    kinds = [key for key, _ in rotations[0]["mark"]["all"]["false_kinds"].items()]
    shapes = [key for key, _ in rotations[0]["mark"]["all"]["false_background_geometry"].items()]
    budgets = [key for key, _ in filters[0]["tuning_frontier"].items()]
    return paragraphs(
        "Every region of real frames, recognized by a model that `rgbd-rbf train` (default "
        "preset) trained without the tested frames and their neighbours: the UW desk sweep in "
        "three frame blocks, mOSD learn and test both ways (the mixed and complex frames in "
        "both). *Found*: the labelled object's region's set holds its label; *false*: a "
        "non-empty set on a region that is no labelled object, or a wrong label. Rotations, "
        "scoring, the background rule and its history are the docstring of "
        "`benchmarks/bench_scenes.py`, committed before each run; load average "
        f"{fig(data['load_average'][0], 1)} on two cores. *Background marked* here is by the "
        "hand-set tests (`rgbd_rbf.features.DEFAULT_BACKGROUND_RULE`, each frame by the rule "
        "of the filter rotation that did not tune on it); the shipped background score, the "
        "convexity mode's default when it was chosen, is measured on the same rotations in "
        "the next section.",
        "### Found and false label sets per frame",
        table_of(
            rotations,
            [
                ("rotation", lambda r: text(r["name"])),
                ("frames", lambda r: count(r["keep"]["all"]["frames"])),
                ("regions / frame", lambda r: fig(r["keep"]["all"]["regions_per_frame"], 1)),
                ("classified / frame", lambda r: fig(r["mark"]["all"]["classified_per_frame"], 1)),
                ("labelled objects", lambda r: count(r["keep"]["all"]["objects"])),
                ("every region classified: found · false", _found_false("keep")),
                ("background marked: found · false", _found_false("mark")),
                ("NN sets, marked: found · false", _found_false("nearest_mark")),
            ],
        ),
        table_of(
            [
                (mode, source)
                for mode in ("keep", "mark", "nearest_mark")
                for source in ("desk", "mosd")
            ],
            [
                (
                    "",
                    lambda p: {
                        "keep": "every region classified",
                        "mark": "background marked",
                        "nearest_mark": "NN sets, background marked",
                    }[p[0]],
                ),
                ("frames", lambda p: {"desk": "UW desk", "mosd": "mOSD"}[p[1]]),
                (
                    "found: mean · worst",
                    lambda p: _mean_worst(data, p[0], p[1], "found_share", pct),
                ),
                (
                    "false / frame: mean · worst",
                    lambda p: _mean_worst(data, p[0], p[1], "false_per_frame", fig),
                ),
            ],
        ),
        "NN sets: the baseline on the same regions and training rows (split-conformal "
        "nearest-neighbour sets on the log-shape standardised signature; docstring).",
        "### What the remaining false sets are (background marked)",
        "Kinds: `background` (desk: no labelled object), `part` (another region of a labelled "
        "object: a mug's inside), `wrong` (the object's region, a wrong label), `fragment` "
        "(mOSD: a piece of a split object), `support`. The false sets on no labelled object, "
        "by shape: small, low (close to the support) or object-sized (thresholds: docstring).",
        table_of(
            rotations,
            [
                ("rotation", lambda r: text(r["name"])),
                *[
                    (text(k), lambda r, k=k: count(r["mark"]["all"]["false_kinds"][k.value]))
                    for k in kinds
                ],
                *[
                    (
                        text(k),
                        lambda r, k=k: count(
                            r["mark"]["all"]["false_background_geometry"][k.value]
                        ),
                    )
                    for k in shapes
                ],
            ],
        ),
        "### Background regions before the classifier: the rule's two rotations",
        table_of(
            filters,
            [
                ("rotation", lambda f: text(f["name"])),
                (
                    "chosen: far, large, flat, floating, small (m)",
                    lambda f: ", ".join(fig(f["rule"][k], None) for k in BACKGROUND_TESTS),
                ),
                (
                    "cut, thin, attached (shares)",
                    lambda f: _shares(f["rule"]),
                ),
                ("tuning: objects lost", lambda f: pct(f["tuning"]["objects_lost"])),
                (
                    "report: objects lost (mOSD · desk)",
                    lambda f: (
                        f"{pct(f['report']['objects_lost'])} "
                        f"({pct(f['report']['mosd_objects_lost'])} · "
                        f"{pct(f['report']['desk_objects_lost'])})"
                    ),
                ),
                (
                    "report: mOSD background marked",
                    lambda f: pct(f["report"]["mosd_background_marked"]),
                ),
                (
                    "report: desk regions of no object marked",
                    lambda f: pct(f["report"]["desk_unlabelled_marked"]),
                ),
                (
                    "report: mOSD background left (fragments)",
                    lambda f: count(f["report"]["kept_background_kinds"]["fragment"]),
                ),
                ("report: marked by reason", lambda f: _marks_by_reason(f["report"])),
            ],
        ),
        "The frontier of these tests: the best score (mean of the two marked shares) that any "
        "point of the grid reaches on each tuning side within a budget of objects lost.",
        table_of(
            filters,
            [
                ("rotation", lambda f: text(f["name"])),
                *[
                    (f"lost ≤ {text(b)}", lambda f, b=b: pct(f["tuning_frontier"][b.value]))
                    for b in budgets
                ],
            ],
        ),
        f"Cost of the background tests: {fig(data['cost']['background_ms_median'], 2)} ms median "
        f"per frame beside {fig(data['cost']['frame_ms_median'], 1)} ms for the whole frame, "
        f"same run, {count(data['cost']['frames'])} frames.",
    )


BACKGROUND_CANDIDATES = {
    "hand": "hand-set tests",
    "logistic": "logistic regression",
    "probe": "gradient boosting (probe)",
    "trees": "gradient-boosted trees",
}
LEARNED_BACKGROUND = ("logistic", "probe", "trees")


def _lost_split(f: Node) -> str:
    return (
        f"{pct(f['objects_lost'])} ({pct(f['mosd_objects_lost'])} · {pct(f['desk_objects_lost'])})"
    )


def _marked_pair(f: Node) -> str:
    return f"{pct(f['mosd_background_marked'])} · {pct(f['desk_unlabelled_marked'])}"


def render_select_background(data: Node) -> str:
    rotations = list(data["rotations"])
    rows = [(r, k) for r in rotations for k in BACKGROUND_CANDIDATES]
    budgets = [key for key, _ in rotations[0]["oof"]["logistic"]["frontier"].items()]
    chosen = "; ".join(
        f"{text(r['name'])}: {BACKGROUND_CANDIDATES[r['chosen'].value]}" for r in rotations
    )
    trees = data["trees_parameters"]
    second = "; ".join(
        f"{text(r['name'])}: {BACKGROUND_CANDIDATES[r['chosen_second'].value]}" for r in rotations
    )
    return paragraphs(
        "Can a score learned from a region's geometry and signature tell background regions "
        "from objects better than the hand-set tests (each one threshold, combined by OR), "
        f"losing at most {pct(data['max_lost'])} of the objects? Same frames, region roles "
        "and filter rotations as the scenes benchmark; features: the background tests' "
        "geometry, the signature and the pixel count; on each tuning side, "
        f"{count(data['folds'])} inner folds grouped by frame (desk frames in contiguous "
        "blocks) give out-of-fold (OOF) figures, the learned scores' threshold is the lowest "
        "whose OOF objects lost and every training class's marked share stay within the "
        "budget, and the candidate (hand-set tests or logistic regression) with the higher "
        "OOF score is chosen; the boosting probe is reported only, to show where the frontier "
        "of these features lies. Score: the mean of the mOSD background and desk "
        "unlabelled shares marked. The rule and its history are the docstring of "
        "`benchmarks/select_background.py`, committed before the run (the report sides were "
        "seen by the hand rule's earlier runs). Chosen by that first rule: "
        f"{chosen}. A second rule, committed before this run, adds fixed-parameter "
        f"gradient-boosted trees ({count(trees['n_estimators'])} trees of depth "
        f"{count(trees['max_depth'])}, learning rate {fig(trees['learning_rate'], 1)}; "
        "storable as plain "
        "numbers, `rgbd_rbf.features.BackgroundScore`) and chooses among hand-set tests, "
        "logistic regression and the trees by OOF score (ties to the simpler); by then every "
        "report side had been seen by the learned candidates too. Chosen by the second rule: "
        f"{second}. Run: {fig(data['seconds'], 0)} s, load average "
        f"{fig(data['load_average'][0], 1)} on two cores.",
        table_of(
            rows,
            [
                ("rotation", lambda p: text(p[0]["name"])),
                ("candidate", lambda p: BACKGROUND_CANDIDATES[p[1]]),
                ("OOF: objects lost", lambda p: pct(p[0]["oof"][p[1]]["objects_lost"])),
                (
                    "OOF: mOSD background · desk unlabelled marked",
                    lambda p: _marked_pair(p[0]["oof"][p[1]]),
                ),
                ("OOF score", lambda p: pct(p[0]["oof"][p[1]]["score"])),
                (
                    "report: objects lost (mOSD · desk)",
                    lambda p: _lost_split(p[0]["report"][p[1]]),
                ),
                (
                    "report: mOSD background · desk unlabelled marked",
                    lambda p: _marked_pair(p[0]["report"][p[1]]),
                ),
                ("report score", lambda p: pct(p[0]["report"][p[1]]["score"])),
            ],
        ),
        "The learned scores' OOF frontier: the best OOF score at each budget of objects lost "
        "(every threshold, without the per-class constraint).",
        table_of(
            [(r, k) for r in rotations for k in LEARNED_BACKGROUND],
            [
                ("rotation", lambda p: text(p[0]["name"])),
                ("candidate", lambda p: BACKGROUND_CANDIDATES[p[1]]),
                *[
                    (
                        f"lost ≤ {text(b)}",
                        lambda p, b=b: pct(p[0]["oof"][p[1]]["frontier"][b.value]),
                    )
                    for b in budgets
                ],
            ],
        ),
        "Sensitivity, not the rule's choice: the learned scores refitted with the lowest "
        "threshold that meets the objects' budget alone (no per-class constraint on the "
        "training rows), and the largest share of a training class they then mark.",
        table_of(
            [(r, k) for r in rotations for k in LEARNED_BACKGROUND],
            [
                ("rotation", lambda p: text(p[0]["name"])),
                ("candidate", lambda p: BACKGROUND_CANDIDATES[p[1]]),
                (
                    "OOF: objects lost · score",
                    lambda p: (
                        f"{pct(p[0]['without_class_constraint'][p[1]]['oof']['objects_lost'])}"
                        f" · {pct(p[0]['without_class_constraint'][p[1]]['oof']['score'])}"
                    ),
                ),
                (
                    "report: objects lost (mOSD · desk)",
                    lambda p: _lost_split(p[0]["without_class_constraint"][p[1]]["report"]),
                ),
                (
                    "report: mOSD background · desk unlabelled marked",
                    lambda p: _marked_pair(p[0]["without_class_constraint"][p[1]]["report"]),
                ),
                (
                    "training class most marked",
                    lambda p: _most_marked(p[0]["without_class_constraint"][p[1]]["class_marked"]),
                ),
            ],
        ),
        "Label sets in the scenes' rotations (each rotation's model trained without the tested "
        "frames, as in the scenes benchmark), every region classified or the regions marked by "
        "each candidate, each frame by the candidate refitted on the filter rotation that did "
        "not tune on it: found · false label sets per frame.",
        table_of(
            list(data["scenes"]["rotations"]),
            [
                ("rotation", lambda r: text(r["name"])),
                ("every region classified", _found_false("keep")),
                *[
                    (f"marked by {name}", _found_false(key))
                    for key, name in BACKGROUND_CANDIDATES.items()
                ],
            ],
        ),
        _background_default(data["default"]),
    )


def _background_default(d: Node) -> str:
    """The second rule's package-default clause and the all-frames fit it names."""
    fired = d["clause_fired"].value
    what = (
        "the trees were chosen on both rotations, so the convexity mode's default background "
        "score is this fit, shipped as `rgbd_rbf/features/data/background_score.npz`"
        if fired
        else "the trees were not chosen on both rotations, so the default is unchanged"
    )
    return (
        f"Package default: {what}. The trees fitted on all {count(d['frames'])} frames "
        f"({count(d['regions'])} regions): OOF threshold {fig(d['oof_threshold'], 4)}, "
        f"threshold {fig(d['threshold'], 4)} (raised for the training classes: "
        f"{'yes' if d['raised_for_classes'].value else 'no'}); OOF over all frames "
        f"{pct(d['oof']['objects_lost'])} of objects lost, "
        f"{_marked_pair(d['oof'])} of mOSD background · desk unlabelled marked; in-sample "
        f"{pct(d['in_sample']['objects_lost'])} lost, {_marked_pair(d['in_sample'])} marked. "
        "These have no report side of their own (every frame tuned them)."
    )


def _most_marked(shares: Node) -> str:
    """``class (12.3 %)``: the training class with the largest share marked."""
    label, share = max(shares.items(), key=lambda pair: pair[1].value)
    return f"{text(label)} ({pct(share)})"


def _desk_row(desk: Node, marks: str) -> Row:
    return Row(
        "Cluttered desk frames never trained on: labelled objects found, false label sets "
        f"({marks})",
        f"found {pct(desk['found_share_mean'])}, {fig(desk['false_per_frame_mean'])} false "
        "sets per frame (mean)",
        f"{fig(desk['false_per_frame_worst'])} per frame on "
        f"{text(desk['false_per_frame_worst_rotation'])}",
    )


def headline_background(data: Node) -> list[Row]:
    """The desk's label sets with the default background test: the shipped score when the
    selection's clause put it in, each frame marked by the fit that did not tune on it."""
    if data["default"]["clause_fired"].value:
        desk, marks = data["scenes"]["summary"]["trees"]["desk"], "the shipped background score"
    else:
        desk, marks = data["scenes"]["summary"]["hand"]["desk"], "the hand-set background tests"
    return [_desk_row(desk, marks)]


def render_scenes_surface(surface: Node, default: Node) -> str:
    """The scene benchmark with the ``robust-surface`` preset beside the default's run."""
    theirs = {r["name"].value: r for r in default["rotations"]}
    rows = [
        [text(r["name"]), count(r["mark"]["all"]["frames"]),
         _found_false("mark")(theirs[r["name"].value]), _found_false("mark")(r),
         _found_false("keep")(theirs[r["name"].value]), _found_false("keep")(r)]
        for r in surface["rotations"]
    ]  # fmt: skip
    summary = [
        [{"desk": "UW desk", "mosd": "mOSD"}[source],
         _mean_worst(default, "mark", source, "found_share", pct),
         _mean_worst(surface, "mark", source, "found_share", pct),
         _mean_worst(default, "mark", source, "false_per_frame", fig),
         _mean_worst(surface, "mark", source, "false_per_frame", fig)]
        for source in ("desk", "mosd")
    ]  # fmt: skip
    return paragraphs(
        "The scene benchmark run again with `rgbd-rbf train --preset robust-surface` (the "
        "five surface cues of each region as a sixth group, `FeatureSettings(surface=True)`), "
        "the same rotations, frames and scoring, beside the default preset's run of the "
        "section above. A report: no choice reads it (the third surface-cue rule, on the "
        "training sides, chose the cues; their cost kept them out of the default; "
        f"[rules.md](rules.md#surface-cues-of-the-regions-points)). Load average "
        f"{fig(surface['load_average'][0], 1)}.",
        table(
            ["rotation", "frames", "default, background marked: found · false",
             "robust-surface, background marked: found · false",
             "default, every region classified", "robust-surface, every region classified"],
            rows,
        ),
        table(
            ["frames", "default: found, mean · worst", "robust-surface: found, mean · worst",
             "default: false / frame, mean · worst",
             "robust-surface: false / frame, mean · worst"],
            summary,
        ),
    )  # fmt: skip


def headline_scenes_surface(surface: Node, default: Node) -> list[Row]:
    """The desk with the ``robust-surface`` preset beside the default's, the same marks."""
    mine, theirs = surface["summary"]["mark"]["desk"], default["summary"]["mark"]["desk"]
    return [
        Row(
            "Cluttered desk frames never trained on, `--preset robust-surface` (surface cues; "
            "the hand-set background tests; a report)",
            f"found {pct(mine['found_share_mean'])}, {fig(mine['false_per_frame_mean'])} false "
            f"sets per frame (mean); the default preset, same tests: "
            f"{pct(theirs['found_share_mean'])}, {fig(theirs['false_per_frame_mean'])}",
            f"found {pct(mine['found_share_worst'])} on "
            f"{text(mine['found_share_worst_rotation'])}; "
            f"{fig(mine['false_per_frame_worst'])} per frame on "
            f"{text(mine['false_per_frame_worst_rotation'])}",
        )
    ]
