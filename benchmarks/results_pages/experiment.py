"""The paper's experiment and the several-view study."""

from __future__ import annotations

from collections.abc import Callable

from .core import Column, Node, Row, code, col, count, fig, paragraphs, pct, table, table_of, text

# --- the paper's experiment and the multi-view study -------------------------------------------

SPLIT_NAMES = {"default": "honest split", "random": "paper's random split"}
SIGNATURE_NAMES = {"default": "project's signature", "paper": "paper-faithful signature"}


def _run_title(run: Node) -> str:
    """``honest split, project's signature`` for one run of the experiment."""
    split = SPLIT_NAMES[run["split_rule"].value]
    return f"{split}, {SIGNATURE_NAMES[run['features'].value]}"


def _sweep_row(run: Node, coef: Node) -> Node:
    """The sweep row of ``run`` at the coefficient ``coef``."""
    return next(row for row in run["sweep"] if row["sigma_coef"].value == coef.value)


def _worst_of(per_class: Node) -> str:
    """``class (12.3 %)``: the class with the lowest coverage (classes with test objects)."""
    measured = [(key, m) for key, m in per_class.items() if m["coverage"].value is not None]
    key, worst = min(measured, key=lambda pair: pair[1]["coverage"].value)
    return f"{text(key)} ({pct(worst['coverage'])})"


def _worst_at(run: Node, coef: Node) -> str:
    """The worst class of ``run``'s Table IV configuration at the coefficient ``coef``."""
    config = next(c for c in run["table_iv"] if c["sigma_coef"].value == coef.value)
    return _worst_of(config["per_class"])


def _of_n(part: str) -> Callable[[Node], str]:
    """``12 of 45`` from an entry with ``part`` and ``n``."""
    return lambda node: f"{count(node[part])} of {count(node['n'])}"


def _experiment_runs(data: Node) -> str:
    classifier = data["classifier"]
    return table_of(
        data["runs"],
        [
            ("run", _run_title),
            col("train objects", count, "n_train"),
            col("test objects", count, "n_test"),
            col("coverage", pct, "evaluate/overall/coverage"),
            col("labels", fig, "evaluate/overall/mean_labels"),
            col("singleton-correct", pct, "evaluate/overall/singleton_correct_rate"),
            col("known emptied", pct, "evaluate/overall/empty_rate"),
            col("known wrong", pct, "evaluate/overall/wrong_rate"),
            ("worst class", lambda run: _worst_at(run, classifier["sigma_coef"])),
            col("never-trained objects emptied", _of_n("empty"), "evaluate/unknown"),
        ],
    )


def _experiment_sweep(data: Node) -> str:
    coef = data["classifier"]["sigma_coef"]
    at = lambda key, show: lambda run: show(_sweep_row(run, coef)[key])  # noqa: E731
    return table_of(
        data["runs"],
        [
            ("run", _run_title),
            col("most exactly-right sets at", lambda n: fig(n, 2), "best/sigma_coef"),
            col("its coverage", pct, "best/coverage"),
            col("labels", fig, "best/mean_labels"),
            col("singleton-correct", pct, "best/singleton_correct_rate"),
            (f"coverage at {fig(coef, None)}", at("coverage", pct)),
            ("labels", at("mean_labels", fig)),
            ("singleton-correct", at("singleton_correct_rate", pct)),
        ],
    )


def _sweep_curves(data: Node) -> str:
    runs = list(data["runs"])
    rows = [
        [fig(row["sigma_coef"], 2)]
        + [
            f"{pct(run['sweep'][i]['coverage'])} / {fig(run['sweep'][i]['mean_labels'])}"
            for run in runs
        ]
        for i, row in enumerate(runs[0]["sweep"])
    ]
    return table(["coefficient", *(_run_title(run) for run in runs)], rows)


def _table_iv(run: Node) -> str:
    configs = list(run["table_iv"])
    head = ["class", "test objects"]
    for config in configs:
        head += [f"CR at {fig(config['sigma_coef'], 2)}", "FP"]
    rows = []
    for key, first in configs[0]["per_class"].items():
        cells = [text(key), count(first["n"])]
        for config in configs:
            m = config["per_class"][key.value]
            cells += [count(m["correct"]), count(m["multi_labelled"])]
        rows.append(cells)
    total = ["all", count(configs[0]["overall"]["n"])]
    share = ["correct; multi-labelled of those", ""]
    for config in configs:
        total += [count(config["overall"]["correct"]), count(config["overall"]["multi_labelled"])]
        share += [pct(config["overall"]["coverage"]), pct(config["overall"]["multi_label_share"])]
    return table(head, [*rows, total, share])


def _figures(runs: Node) -> str:
    return "\n\n".join(
        f"![The sigma sweep, {_run_title(run)}]({text(run['figure'])})" for run in runs
    )


def _baselines(runs: Node) -> str:
    rows = []
    for run in runs:
        for row in run["baselines"]:
            rows.append(
                [_run_title(run), text(row["method"]), pct(row["target_coverage"]),
                 pct(row["top1_accuracy"]), pct(row["coverage"]), fig(row["mean_labels"])]
            )  # fmt: skip
    return table(["run", "method", "target coverage", "top-1", "coverage", "labels"], rows)


def render_experiment(data: Node) -> str:
    classifier, paper = data["classifier"], data["paper_table_iv"]
    load = data["load_average"]
    first = next(iter(data["runs"]))
    return paragraphs(
        f"Command: {code(data['command'])} (commit {code(data['commit'])}, {text(data['date'])}"
        f"; {fig(data['seconds'], 0)} s in all, load average {fig(load[0], 1)}). It runs "
        "`benchmarks/run_experiment.sh`: `rgbd-rbf manifest … --layout all`, `train --preset "
        f"{text(classifier['preset'])} --sigma-coef {fig(classifier['sigma_coef'], None)}`, "
        "`evaluate --json` and `sweep`, once per split and signature. These are the paper's "
        f"classifier (preset {code(classifier['preset'])}: Table III's second configuration, "
        "Bugmann's training, uncalibrated sets), not the project's default robust preset.",
        "Two splits of the same objects. The honest split (`--split-rule default`) tests a "
        "camera elevation of the UW turntable that no training view had (the middle one; the "
        "two others train), keeps mOSD's own learn/test sides and cuts single-video sequences "
        "and the desk sweep into contiguous blocks of frames. The paper's random split "
        "(`--split-rule random`, the protocol of its Table I) draws a stratified share of "
        "each class's views at random: neighbouring frames of the same physical objects, "
        "nearly the same view, land on both sides, so a test view has a near-twin in training "
        "and every method looks better there than on a new viewpoint. Two signatures: the "
        "project's (cleaned points, SI units, hue as a Cartesian pair) and the "
        "paper-faithful one (`--paper-features`: no cleaning, millimetres, hue in degrees). "
        "Coverage: the true label is in the set (the paper's correct recognition, CR); "
        "singleton-correct: the set is exactly the true label; known emptied / known wrong: "
        "a known object given the empty set / a set without its label; never-trained "
        "objects: test objects of a class with no training view, which should get the "
        "empty set.",
        f"### The paper's classifier at coefficient {fig(classifier['sigma_coef'], None)}",
        _experiment_runs(data),
        f"The paper's own Table IV, on its random split ({count(paper['items'])} test "
        f"objects): {fig(paper['correct_pct'][1])} % "
        f"correct at this coefficient, {fig(paper['multi_labelled_pct'][1], 0)} % of those with "
        f"several labels; {fig(paper['correct_pct'][0])} % and "
        f"{fig(paper['multi_labelled_pct'][0], 0)} % at its first configuration, whose "
        "coefficient the paper does not give (below, the sweep's coefficient whose coverage "
        "is nearest that figure stands in for it).",
        "### The sigma sweep",
        f"One classifier per coefficient, {fig(first['sweep'][0]['sigma_coef'], 1)} to "
        f"{fig(first['sweep'][-1]['sigma_coef'], 0)} log-spaced (the paper's range) plus the "
        "paper's, every other parameter the paper's. The best coefficient below is "
        f"{text(data['best_rule'])}: a reading of the test side, not a default. Each cell of "
        "the second table: coverage / mean labels per object.",
        _experiment_sweep(data),
        _sweep_curves(data),
        _figures(data["runs"]),
        *(
            part
            for run in data["runs"]
            for part in (f"### Table IV per class: {_run_title(run)}", _table_iv(run))
        ),
        "### Baselines on the same splits",
        "k-NN and SVM top-1, and their split-conformal sets at the RBF sets' coverage and at "
        "a fixed target, calibrated on the training side.",
        _baselines(data["runs"]),
    )


def headline_experiment(data: Node) -> list[Row]:
    runs = {(run["split_rule"].value, run["features"].value): run for run in data["runs"]}
    honest, random = runs["default", "default"], runs["random", "default"]
    classifier = data["classifier"]
    coef = classifier["sigma_coef"]
    return [
        Row(
            f"The paper's classifier (preset {code(classifier['preset'])}, coefficient "
            f"{fig(coef, None)}, the project's signature): its random split against the "
            "honest split",
            f"true label in the set: {pct(random['evaluate']['overall']['coverage'])} on the "
            f"random split, {pct(honest['evaluate']['overall']['coverage'])} on the honest split "
            f"({fig(random['evaluate']['overall']['mean_labels'])} / "
            f"{fig(honest['evaluate']['overall']['mean_labels'])} labels per object)",
            f"class {_worst_at(honest, coef)} on the honest split",
        )
    ]


FUSION_COLUMNS: list[Column] = [
    col("rule", text, "rule"),
    col("K views", count, "k"),
    col("groups", count, "n_groups"),
    col("coverage", pct, "coverage"),
    col("labels", fig, "mean_labels"),
    col("singleton-correct", pct, "singleton_correct_rate"),
    col("empty", pct, "empty_rate"),
]


def _yes_no(node: Node) -> str:
    return "–" if node.value is None else ("yes" if node.value else "no")


def render_fusion_rejection(data: Node) -> str:
    params, classifier = data["parameters"], data["classifier"]
    point, pooled = data["rejection"]["at_80pct_rejection"], data["rejection"]["pooled"]
    association = data["association_desk_1"]
    parts = [(key, rows) for key, rows in data["fusion"].items()]
    single_part, single_rows = parts[0]
    single = next(row for row in single_rows if row["k"].value == 1)
    figures = data["figures"]
    return paragraphs(
        f"Command: {code(data['command'])} (commit {code(data['commit'])}, {text(data['date'])}"
        f"; {fig(data['seconds'], 0)} s, load average {fig(data['load_average'][0], 1)}). The "
        f"paper's classifier (preset {code(params['preset'])}, coefficient "
        f"{fig(classifier['sigma_coef'], None)}) trained on the training side of the "
        f"{code(params['split_rule'])} split rule ({count(data['n_train'])} objects; the "
        f"{code(params['features'])} signature) and measured on its {count(data['n_test'])} "
        "test objects. Nothing is tuned on the test side. On this split the paper's "
        f"classifier holds the true label in {pct(single['coverage'])} of the single test "
        f"views of {text(single_part)} (every test object: [the paper's "
        "experiment](#the-papers-experiment-on-the-honest-and-the-random-split)); the "
        "project's default, the robust preset, is measured on the same questions in [Label "
        "sets on every rotation](#label-sets-on-every-rotation-of-the-honest-split).",
        "### Several views of one object",
        "Groups of K test views of one physical object (seeded, non-overlapping), their sets "
        f"fused by each rule; the intersection answers by {code(params['fallback'])} when the "
        "views share no label. The smallest K is a single view: nothing fused.",
        *(
            part
            for key, rows in parts
            for part in (
                f"Test views of {text(key)}:",
                table_of((r for r in rows if r["n_groups"].value), FUSION_COLUMNS),
                f"![Fusion of K views, {text(key)}]({text(figures['fusion_' + key.value])})",
            )
        ),
        "Association on the desk sweep, which ships no camera poses: its camera frame used "
        f"as if it were shared (gate {fig(association['gate_m'], None)} m) shows how far "
        "grouping views gets without poses; the fusion above groups views by their "
        "ground-truth object instead.",
        table_of(
            [association["camera_frame_no_pose"]],
            [
                col("groups", count, "n_groups"),
                col("objects", count, "n_objects"),
                col("purity", lambda n: fig(n, 3), "purity"),
                col("homogeneity", lambda n: fig(n, 3), "homogeneity"),
                col("completeness", lambda n: fig(n, 3), "completeness"),
                col("adjusted Rand index", lambda n: fig(n, 3), "adjusted_rand"),
            ],
        ),
        "### Unknown objects: leave-one-class-out",
        "Each training class left out in turn; its test objects should get the empty set "
        "(the acceptance threshold stays the paper's), the other classes' test objects their "
        "label.",
        table_of(
            [*data["rejection"]["folds"], pooled],
            [
                ("left out", lambda r: "pooled" if r.get("class") is None else text(r["class"])),
                ("unknown objects", _optional_count("n_unknown")),
                col("unknown rejected", pct, "unknown_rejected"),
                ("known objects", _optional_count("n_known")),
                col("known coverage", pct, "known_coverage"),
                col("known rejected", pct, "known_rejected"),
                col("AUROC of the max score", lambda n: fig(n, 3), "auc"),
            ],
        ),
        f"To reject at least {pct(point['target'], 0)} of the unknown objects the max-score "
        f"threshold must be {fig(point['threshold'], 3)}, read off the test scores (a "
        f"frontier, not a default): it rejects {pct(point['unknown_rejected'])} of them, keeps "
        f"{pct(point['known_coverage'])} of the known objects covered and rejects "
        f"{pct(point['known_rejected'])} of them.",
        f"![Rejection by the max analog score]({text(figures['rejection_roc'])})",
        "### Adding a class afterwards",
        "Each class in turn left out of training, then added with `partial_fit`; the other "
        "classes' networks, sets and scores compared before and after on the test side.",
        table_of(
            data["add_class"],
            [
                col("added", text, "new_class"),
                col("networks identical", _yes_no, "networks_identical"),
                col("sets identical", _yes_no, "sets_identical"),
                col("scores bit-identical", _yes_no, "scores_identical"),
                col("largest score change", lambda n: fig(n, None), "max_abs_score_change"),
                col("new class's coverage", pct, "new_class_coverage"),
                ("other objects gaining it", _of_other),
            ],
        ),
    )


def _optional_count(key: str) -> Callable[[Node], str]:
    """The count ``key`` of a row, blank where the row has none (the pooled row)."""
    return lambda row: "" if row.get(key) is None else count(row[key])


def _of_other(row: Node) -> str:
    return f"{count(row['gained_new_label'])} of {count(row['n_other'])}"
