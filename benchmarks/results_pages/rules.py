"""The selection rules' sections: how each default of the robust preset was chosen."""

from __future__ import annotations

from .core import Key, Node, code, count, derived, fig, paragraphs, pct, table, table_of, text
from .protocol import _each


def render_select_robust(data: Node) -> str:
    stage_a, stage_b = data["stage_A"], data["stage_B"]

    def rows(stage: Node) -> str:
        return table_of(
            list(stage["candidates"]),
            [
                ("candidate", lambda c: text(c["name"])),
                ("score (worst rotation loss)", lambda c: fig(c["score"], 4)),
                ("worst rotation coverage",
                 lambda c: pct(derived("min", _each(c["validation"], "coverage")))),
                ("worst known wrong",
                 lambda c: pct(derived("max", _each(c["validation"], "known_wrong")))),
            ],
        )  # fmt: skip

    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side); the rule and its candidates are the docstring of "
        "`benchmarks/select_robust.py`, committed before the run.",
        f"### Representation and membership (chosen: {code(stage_a['chosen'])})",
        rows(stage_a),
        f"### Abstention (chosen: {code(stage_b['chosen'])})",
        rows(stage_b),
    )


def _selection_table(rows: list[Node]) -> str:
    """A selection's candidates scored by loss_B: score, worst coverage, wrong, accepted."""
    return table_of(
        rows,
        [
            ("candidate", lambda c: text(c["name"])),
            ("score (worst rotation loss)", lambda c: fig(c["score_B"], 4)),
            ("worst rotation coverage",
             lambda c: pct(derived("min", _each(c["validation"], "coverage")))),
            ("worst known wrong",
             lambda c: pct(derived("max", _each(c["validation"], "known_wrong")))),
            ("worst unknown accepted", lambda c: pct(derived("max", _each_value(c)))),
        ],
    )  # fmt: skip


def render_select_robust3(data: Node) -> str:
    part = data["selection"]
    rows = list(part["candidates"])
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side; the test sides were seen by earlier protocol runs and are "
        "not read); the rule and its candidates (the novelty test, nearest exemplar or "
        "nearest node, and its bound `novelty_accept`) are the docstring of "
        "`benchmarks/select_robust3.py`, committed before the run. "
        f"Chosen: {code(part['chosen'])}.",
        _selection_table(rows),
    )


def render_select_robust4(data: Node) -> str:
    part = data["selection"]
    rows = list(part["candidates"])
    frontier = data["frontier"]
    tests = [key for key, _ in next(iter(frontier)).items()]

    def cell(rot: Node, name: Key) -> str:
        best = rot[name.value]["best_at_known_0.95"]
        shown = "–" if best.value is None else pct(best["unknown_rejected"])
        return f"{shown} / {fig(rot[name.value]['auroc'], 3)}"

    front = table(
        ["novelty test", *(text(key) for key, _ in frontier.items())],
        ([text(name), *(cell(rot, name) for rot in frontier)] for name in tests),
    )
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side; the test sides were seen by earlier protocol runs and are "
        "not read by the rule); the rule and its candidates (exemplars kept per class and the "
        "novelty bound `novelty_accept`, after the novelty score study below) are the "
        "docstring of `benchmarks/select_robust4.py`, committed before the run. "
        f"Chosen: {code(part['chosen'])} (the preset unchanged).",
        _selection_table(rows),
        "### Frontier: other novelty tests on the same label sets (test sides, report only)",
        "Leave-one-class-out on every rotation's test side, after the rule's run: the chosen "
        "preset's label sets without its novelty test, then each novelty test at its best "
        "threshold: the share of the hidden class rejected at the best threshold that keeps "
        "known coverage at the protocol's floor (as in its leave-one-class-out table) / AUROC. "
        "OneClassSVM and IsolationForest (scikit-learn) are fitted on every training row in "
        "the preset's model space; the nearest-sample distance is on the standardised columns.",
        front,
    )


def _baseline_rule_table(part: Node) -> str:
    """The candidates of a rule with the baseline term: both scores, coverage, shortfall."""
    rows = list(part["candidates"])
    return table_of(
        rows,
        [
            ("candidate", lambda c: text(c["name"])),
            ("score with the baseline term (worst rotation loss)", lambda c: fig(c["score_C"], 4)),
            ("score without it", lambda c: fig(c["score_B"], 4)),
            ("worst rotation coverage",
             lambda c: pct(derived("min", _each(c["validation"], "coverage")))),
            ("largest shortfall below the best baseline less a point",
             lambda c: pct(derived("max", list(c["below_baseline"])))),
        ],
    )  # fmt: skip


def _inner_fold_rule(data: Node, what: str, outcome: str, tops: bool = False) -> str:
    """A rule read on the inner folds only: its command, what it weighed, its choice, table."""
    part = data["selection"]
    best = ""
    if tops:
        listed = ", ".join(f"{text(k)} {pct(v)}" for k, v in data["baseline_top1"].items())
        best = f" Best baseline top-1 on the inner folds: {listed}."
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        f"rotation's training side); {what}. Chosen: {code(part['chosen'])}{outcome}.{best}",
        _baseline_rule_table(part),
    )


def render_select_robust5(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the rule is the third rule's loss plus the coverage shortfall below the best "
        "baseline's inner-fold top-1 (1-NN, k-NN, SVM on `log-var`) minus one point, over"
        " the third rule's bounds; docstring of `benchmarks/select_robust5.py`, committed"
        " before the run (the term was added after the protocol's test sides showed the "
        "sets below 1-NN on three rotations)",
        " (the preset unchanged)",
        tops=True,
    )


def render_select_robust14(data: Node) -> str:
    return _instance_rule(
        data,
        "the thirteenth rule's loss on the inner folds, plus new physical objects hidden "
        "inside each training side: per class with mOSD views there, three pseudo-instances "
        "(k-means on the log of the box sides: a box's views share its size whatever its "
        "pose), each hidden in turn; the term is how far the candidate's coverage of the "
        "hidden views falls below the best baseline's top-1 less a point, plus its wrong "
        "singletons above the leave-one-instance-out target; docstring of "
        "`benchmarks/select_robust14.py`, committed before the run (written after the "
        "protocol's test sides showed the preset emptying new physical boxes)",
    )


def render_select_robust15(data: Node) -> str:
    return _instance_rule(
        data,
        "the fourteenth rule's loss (with the new-object term) over the colour groups' "
        "weights (today's and two lighter) crossed with the size weight (today's and a "
        "lighter one; the grid is the docstring's); "
        "docstring of `benchmarks/select_robust15.py`, committed before the run (written "
        "after the fourteenth rule's training-side figures)",
    )


def render_select_robust20(data: Node) -> str:
    return _scene_rule(
        data,
        "the nineteenth rule's loss (the new-object term and the desk's scene term) over "
        "the thresholds: one for every class with each scene view alone (today's), or, "
        "with the scene views grouped by pseudo-instance, one per class or the pooled one "
        "scaled by each class's spread; docstring of `benchmarks/select_robust20.py`, "
        "committed before the run (written after the nineteenth rule's outcome, from how "
        "the one threshold is made)",
    )


def render_select_robust19(data: Node) -> str:
    return _scene_rule(
        data,
        "the fourteenth rule's loss (with the new-object term) plus a scene term: inside "
        "the training side of each desk rotation of the scene benchmark, each other desk "
        "block is held out in turn, and the term is its shortfall from the desk targets "
        "(labelled objects found, false label sets per frame), the worst block deciding; "
        "over the calibration groups of the scene views, by pseudo-instance (today's) or "
        "each frame alone; docstring of `benchmarks/select_robust19.py`, committed before "
        "the run (written after the previous calibration rule's outcome was looked at on "
        "the protocol's test sides and the scene benchmark's report sides)",
    )


def _scene_rule(data: Node, what: str) -> str:
    """A rule with the new-object and scene terms: the instance rule's text, then the desk."""
    part = data["selection"]
    rows = list(part["candidates"])
    pairs = list(data["scene_pairs"])

    def scene(c: Node, key: str) -> list[Node]:
        return [e[key] for e in c["scene"]]

    return paragraphs(
        _instance_rule(data, what),
        "The desk blocks held out inside the training sides, per candidate:",
        table_of(
            rows,
            [
                ("candidate", lambda c: text(c["name"])),
                ("score with the scene term", lambda c: fig(c["score_E"], 4)),
                ("without it", lambda c: fig(c["score_D"], 4)),
                ("worst block: found", lambda c: pct(derived("min", scene(c, "found_share")))),
                ("most false sets per frame",
                 lambda c: fig(derived("max", scene(c, "false_per_frame")))),
            ],
        ),
        table_of(
            range(len(pairs)),
            [("held-out block", lambda i: text(pairs[i]))]
            + [
                (f"{text(c['name'])}: found / false per frame",
                 lambda i, c=c: f"{pct(c['scene'][i]['found_share'])} / "
                                f"{fig(c['scene'][i]['false_per_frame'])}")
                for c in rows
            ],
        ),
    )  # fmt: skip


def render_select_robust18(data: Node) -> str:
    return _instance_rule(
        data,
        "the fourteenth rule's loss (with the new-object term) over the novelty bound, "
        "today's and two tighter ones, with the scene views calibrated by pseudo-instance; "
        "docstring of `benchmarks/select_robust18.py`, committed before the run (written "
        "after the protocol's test sides showed classes never trained emptied less often "
        "under the new calibration groups)",
    )


def render_select_robust17(data: Node) -> str:
    return _instance_rule(
        data,
        "the fourteenth rule's loss (with the new-object term) over the calibration groups "
        "of the scene views, each frame alone (today's) or the views of one pseudo-instance "
        "together (`grouping`), the latter also at a looser novelty bound; "
        "docstring of `benchmarks/select_robust17.py`, committed before the run (written "
        "from how the calibration groups are made, no figure looked at)",
    )


def render_select_robust16(data: Node) -> str:
    return _instance_rule(
        data,
        "the fourteenth rule's loss (with the new-object term) over the novelty test's "
        "distance, the sum of the groups' norms (today's) or one Euclidean norm over every "
        "model-space column (`novelty_metric`), the latter at three novelty bounds; "
        "docstring of `benchmarks/select_robust16.py`, committed before the run (written "
        "after a look at the training sides only: the Euclidean norm told new physical "
        "objects from classes never trained better there, threshold-free)",
    )


def _instance_rule(data: Node, what: str) -> str:
    """A rule with the new-object term: its candidates and today's preset per rotation."""
    part = data["selection"]
    rows = list(part["candidates"])
    figures = list(data["instance_figures"].items())
    today = rows[0]

    def instance(c: Node, key: str) -> list[Node]:
        return [e[key] for e in c["instance"]]

    kept = part["chosen"].value == today["name"].value
    outcome = "the preset unchanged" if kept else "the new default"
    return paragraphs(
        f"Command: {code(data['command'])}. Training sides only: {what}. "
        f"Chosen: {code(part['chosen'])} ({outcome}).",
        table_of(
            rows,
            [
                ("candidate", lambda c: text(c["name"])),
                ("score with the new-object term", lambda c: fig(c["score_D"], 4)),
                ("score without it", lambda c: fig(c["score_C"], 4)),
                ("new objects covered: worst rotation",
                 lambda c: pct(derived("min", instance(c, "coverage")))),
                ("most wrong singletons",
                 lambda c: pct(derived("max", instance(c, "wrong_singletons")))),
                ("most emptied", lambda c: pct(derived("max", instance(c, "empty")))),
            ],
        ),
        "Per rotation, the hidden views and what the best baseline and today's preset (the "
        "first candidate) make of them:",
        table_of(
            range(len(figures)),
            [
                ("rotation", lambda i: text(figures[i][0])),
                ("hidden views", lambda i: count(figures[i][1]["n"])),
                ("best baseline", lambda i: text(figures[i][1]["baseline"])),
                ("its top-1", lambda i: pct(figures[i][1]["baseline_top1"])),
                ("preset: covered", lambda i: pct(today["instance"][i]["coverage"])),
                ("wrong singletons", lambda i: pct(today["instance"][i]["wrong_singletons"])),
                ("emptied", lambda i: pct(today["instance"][i]["empty"])),
            ],
        ),
    )  # fmt: skip


def render_select_robust13(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the twelfth rule's loss and tie over the form group's weight around its choice, "
        "which lay at the edge of its grid; docstring of `benchmarks/select_robust13.py`,"
        " committed before the run",
        ", now the preset",
    )


def render_select_robust12(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the ninth rule's loss and tie over the scale-free form cues as a fifth group at "
        "three weights, beside the preset without them, each with two novelty bounds; "
        "docstring of `benchmarks/select_robust12.py`, committed before the run",
        " (its weight then moved by the next rule)",
    )


def render_select_robust11(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the ninth rule's loss and tie over the exemplars each class keeps crossed with "
        "the novelty bound; docstring of `benchmarks/select_robust11.py`, committed "
        "before the run (written after the protocol's test-side curves against new "
        "physical objects were seen)",
        " (the preset unchanged)",
    )


def render_select_robust10(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the ninth rule's loss and tie over the membership coverage (the split-conformal "
        "level of the class thresholds, fixed since the first rule) crossed with the "
        "novelty bound; docstring of `benchmarks/select_robust10.py`, committed before "
        "the run (written after the protocol's test-side rejection curves were seen)",
        " (the preset unchanged)",
        tops=True,
    )


def render_select_robust9(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the eighth rule with the baseline term measured on the baselines' re-chosen "
        "representation (`log-var-weighted`); docstring of "
        "`benchmarks/select_robust9.py`, committed before the run",
        " (the bound unchanged)",
        tops=True,
    )


def render_select_robust8(data: Node) -> str:
    return _inner_fold_rule(
        data,
        "the fifth rule's loss, tie and bounds, unchanged, once the feature groups are "
        "weighed; docstring of `benchmarks/select_robust8.py`, committed before the run",
        " (the bound unchanged)",
    )


def render_select_robust6(data: Node) -> str:
    part = data["selection"]
    rows = list(part["candidates"])
    scored = table_of(
        rows,
        [
            ("candidate", lambda c: text(c["name"])),
            ("score with the baseline term (worst rotation loss)", lambda c: fig(c["score_C"], 4)),
            ("worst rotation coverage",
             lambda c: pct(derived("min", _each(c["validation"], "coverage")))),
            ("most unknown objects accepted", lambda c: pct(derived("max", list(c["accepted"])))),
            ("largest shortfall below the best baseline less a point",
             lambda c: pct(derived("max", list(c["below_baseline"])))),
        ],
    )  # fmt: skip
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side); the fifth rule's loss and tie, unchanged, over the "
        "novelty test with one distance for every class (today) and in each class's own "
        'spread (`novelty_scale="class"`, with several bounds, and with the class thresholds '
        "in each class's units too); docstring of `benchmarks/select_robust6.py`, committed "
        "before the run. "
        f"Chosen: {code(part['chosen'])} (the preset unchanged). In an inner fold a turntable "
        "object is fitted on one elevation only, its calibration groups are blocks of one "
        "video, and its own spread comes out small: scaled by it, the new elevation's views "
        "of those classes are emptied.",
        scored,
    )


def render_select_robust7(data: Node) -> str:
    part = data["selection"]
    rows = sorted(
        iter(part["candidates"]),
        key=lambda c: float(c["score_C"].value),
    )[:10]
    scored = table_of(
        rows,
        [
            ("weights: size / mass / mean colour / colour variance",
             lambda c: text(c["name"])),
            ("score with the baseline term (worst rotation loss)", lambda c: fig(c["score_C"], 4)),
            ("worst rotation coverage",
             lambda c: pct(derived("min", _each(c["validation"], "coverage")))),
            ("most wrong non-empty sets",
             lambda c: pct(derived("max", _each(c["validation"], "known_wrong")))),
            ("most unknown objects accepted", lambda c: pct(derived("max", list(c["accepted"])))),
        ],
    )  # fmt: skip
    today = next(c for c in part["candidates"] if c["name"].value == "weights 1 / 1 / 1 / 1")
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side); the fifth rule's loss and tie, unchanged, over the "
        "distinct weight vectors of the feature groups its docstring lists; docstring of "
        "`benchmarks/select_robust7.py`, committed before the run. "
        f"Chosen: {code(part['chosen'])}; equal weights (the preset before) scored "
        f"{fig(today['score_C'], 4)}. The best candidates:",
        scored,
    )


def render_study_novelty(data: Node) -> str:
    rotations = data["rotations"]
    names = [key for key, _ in next(iter(rotations)).items()]

    def cell(rot: Node, name: Key) -> str:
        score = rot[name.value]
        return f"{pct(score['rejected@0.95'])} / {fig(score['auroc'], 3)}"

    rows = (
        [text(name), *(cell(rot, name) for rot in rotations),
         pct(derived("min", [rot[name.value]["rejected@0.95"] for rot in rotations]))]
        for name in names
    )  # fmt: skip
    return paragraphs(
        "Command: `benchmarks/study_novelty.py --data ../shared/data`. Inner folds of every "
        "rotation's training side only (no test side read); a study, it chooses nothing. "
        "Each class of a fold is left out in turn, the robust preset fitted on the others; "
        "per candidate score, the share of the hidden class's validation objects above the "
        f"threshold that keeps {pct(data['keep'], 0)} of the known validation objects (the "
        "novelty test alone, "
        "the best threshold) / AUROC, the mean over the hidden classes. The candidates are "
        "listed in the script's docstring.",
        table(["score", *(text(key) for key, _ in rotations.items()), "worst"], rows),
    )


def render_select_robust2(data: Node) -> str:
    part = data["selection"]
    rows = list(part["candidates"])
    rows += list(part["novelty"])
    return paragraphs(
        f"Command: {code(data['command'])}. Validation figures only (the inner folds of every "
        "rotation's training side; the test sides were seen by earlier protocol runs and are "
        "not read); the rule and its candidates (exemplar bound, representation, form "
        "cues; then the novelty level) are the docstring of `benchmarks/select_robust2.py`, "
        f"committed before the run. Chosen: {code(part['chosen'])}.",
        _selection_table(rows),
    )


def _each_value(row: Node) -> list[Node]:
    """The leave-one-class-out acceptance of every rotation of a candidate row."""
    return list(row["accepted"])
