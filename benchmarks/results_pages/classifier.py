"""The classifier's sections: the cascade, prediction speed, segmented regions, old presets."""

from __future__ import annotations

from collections.abc import Callable

from .core import (
    Column,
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
    table_of,
    text,
    with_share,
    worst_class,
)


def render_bench_cascade(data: Node) -> str:
    return paragraphs(
        "Test sides of every rotation, the robust preset; the exact stage is the nearest kept "
        "sample over every class, the cascade the sets first, then that stage among their "
        "labels. Times per object in the same process (a shared machine: ratios only).",
        by_key(
            data["rotations"],
            "rotation",
            [
                col("objects", count, "n"),
                col("cascade top-1", pct, "cascade_top1"),
                col("exact stage top-1", pct, "exact_top1"),
                col("µs per object: sets", lambda n: fig(n, 1), "us_per_object/sets"),
                col("cascade", lambda n: fig(n, 1), "us_per_object/cascade"),
                col("exact stage", lambda n: fig(n, 1), "us_per_object/exact_stage"),
            ],
        ),
    )


def headline_bench_classifier(data: Node) -> list[Row]:
    return [
        Row(
            f"Label sets of the robust preset, one core ({count(data['n_train'])} real objects "
            f"trained, {count(data['n_query'])} queried)",
            f"`predict_set` {count(data['predict_set_per_s'])} objects/s, "
            f"{fig(data['predict_set_over_one_nn'], 2)} × scikit-learn's 1-NN in the same run",
            f"`predict` {fig(data['predict_over_one_nn'], 2)} × 1-NN; training "
            f"{fig(data['train_seconds'], 2)} s, load {fig(data['load_average'][0], 1)}",
        )
    ]


def render_bench_classifier(data: Node) -> str:
    def speed(name: str) -> str:
        return (
            f"`{name}` {count(data[f'{name}_per_s'])} objects/s "
            f"({fig(data[f'{name}_over_one_nn'], 2)} × 1-NN; "
            f"{count(data[f'{name}_cpu_per_s'])} per CPU second)"
        )

    return paragraphs(
        f"The robust preset trained on the whole real benchmark ({count(data['n_train'])} "
        f"objects, {count(data['n_classes'])} classes) on one core: training "
        f"{fig(data['train_seconds'], 2)} s, model file {fig(data['model_bytes'], 0)} bytes.",
        f"On {count(data['n_query'])} objects (the benchmark's rows repeated), each method's "
        f"best of {count(data['rounds'])} interleaved rounds: "
        + "; ".join(speed(name) for name in ("predict_set", "predict", "decision_function"))
        + f"; scikit-learn's 1-NN {count(data['one_nn_predict_per_s'])} objects/s "
        f"({count(data['one_nn_predict_cpu_per_s'])} per CPU second) in the same run. Load "
        f"average {fig(data['load_average'][0], 1)} on a shared two-core machine: compare "
        "the ratios.",
    )


def render_segmented(data: Node) -> str:
    def robust(head: str, show: Callable[[Node], str], key: str) -> Column:
        return col(f"robust: {head}", show, f"rbf robust/{key}")

    def top1(method: str) -> Column:
        return (
            f"{method}: all / mOSD",
            lambda s: f"{pct(s[method]['top1'])} / " + pct(s[method]["mosd_top1"]),
        )

    rows = [
        robust("coverage", pct, "coverage"),
        robust("labels per object", fig, "mean_labels"),
        robust("top-1", pct, "top1"),
        robust("worst rotation", with_share, "worst_rotation"),
        robust("worst class", worst_class, "worst_class"),
        robust("mOSD objects covered", pct, "mosd_coverage"),
        robust("background regions rejected", pct, "background_rejected"),
        robust("background regions", count, "background_n"),
        robust("objects no region matched, all rotations", count, "missed"),
        *(top1(method) for method in ("k-NN top-1", "1-NN log top-1", "SVM top-1")),
    ]
    conditions = data["conditions"]
    return paragraphs(
        f"Command: {code(data['command'])}; the default segmentation of commit "
        f"{code(data['segmentation_commit'])}, code of {code(data['commit'])}. Conditions: both "
        "sides from ground-truth masks, both from segmented regions, trained on masks and tested "
        "on regions. Means over the rotations, test sides.",
        table_of(
            rows,
            [
                ("", lambda row: row[0]),
                *(
                    (text(name), lambda row, c=cond: row[1](c["summary"]))
                    for name, cond in conditions.items()
                ),
            ],
        ),
        "### How the mOSD frames segment",
        by_key(
            data["segmentation"],
            "frames",
            [
                col("count", count, "frames"),
                col("objects", count, "objects"),
                col("matched", count, "matched"),
                col("missed", count, "missed"),
                col("background regions", count, "background"),
                col("mean IoU of the matches", fig, "mean_match_iou"),
            ],
        ),
    )


def render_select_preset(data: Node) -> str:
    def worst(head: str, op: str, key: str) -> Column:
        return head, lambda c: fig(derived(op, (pair[key] for pair in c["pairs"])), 3)

    def chosen(choice: Node) -> Callable[[Node], str]:
        return lambda name: "**chosen**" if name.value == choice.value else ""

    params = ", ".join(
        f"`{text(key)}={text(value) if isinstance(value.value, str) else fig(value, None)}`"
        for key, value in data["chosen_params"].items()
        if value.value is not None
    )
    return paragraphs(
        "Inner folds of the training sides only: no test side was read. Score = the largest "
        "rotation loss (the rule in the script's docstring); the other columns are the worst "
        "over the rotation / inner-fold pairs.",
        table_of(
            data["candidates"],
            [
                col("candidate", text, "name"),
                col("score", lambda n: fig(n, 4), "score"),
                worst("min coverage", "min", "coverage"),
                worst("max labels", "max", "labels"),
                worst("min singleton-correct", "min", "single"),
                worst("max unknown accepted", "max", "accept"),
                col("", chosen(data["chosen"]), "name"),
            ],
        ),
        f"Chosen: {code(data['chosen'])} = {params}.",
        table_of(
            data["fallback_scores"].items(),
            [
                ("fusion fallback", lambda f: text(f[0])),
                ("worst-rotation loss", lambda f: fig(f[1], 4)),
                ("", lambda f: chosen(data["fallback"])(f[0])),
            ],
        ),
    )
