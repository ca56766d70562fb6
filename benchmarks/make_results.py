"""Render docs/results.md and the README's headline table from the benchmarks' JSON.

Every figure the docs show comes from a JSON file a benchmark committed in ``benchmarks/``;
no number is typed into the text of this script. A renderer reads its JSON through
:class:`Node`, which remembers the file and the path of every value, formats figures only with
:func:`fig` (or :func:`pct`, :func:`count`, ...) and JSON strings only with :func:`text`. Each
such piece is emitted inside an invisible mark (file, JSON path, formatting) that
``tests/test_docs.py`` traces back to the JSON; the marks are stripped from the files written.

Adding a benchmark's section: write ``render_<name>(data: Node) -> str`` (and, if it belongs
in the README's headline table, ``headline_<name>(data: Node) -> list[Row]``), then add one
``Section(...)`` line to ``SECTIONS``. A section whose JSON is not committed yet is shown as
"not yet recorded", with the command that records it.

Usage::

    python benchmarks/make_results.py            # rewrite docs/results.md and the README table
    python benchmarks/make_results.py --check    # exit 1 when either differs from the JSON
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path("docs/results.md")
README = Path("README.md")
HEADLINE_OPEN = "<!-- results:headline -->"
HEADLINE_CLOSE = "<!-- /results:headline -->"

# Private-use characters: they never occur in the docs, so a mark cannot be confused with text.
MARK_OPEN, MARK_SEP, MARK_CLOSE = "\ue000", "\ue001", "\ue002"
MARK_RE = re.compile(f"{MARK_OPEN}([^{MARK_SEP}]*){MARK_SEP}([^{MARK_CLOSE}]*){MARK_CLOSE}")
DERIVED_OPS: dict[str, Callable[[list[float]], float]] = {
    "min": min,
    "max": max,
    "mean": lambda values: sum(values) / len(values),
}
#: words with a digit that are names, not figures (the digit scan of the tests allows them)
LABEL_WORDS = ("top-1", "1-NN", "p90", "p50", "p95", "p99")


# --- reading JSON with provenance -------------------------------------------------------------


class Node:
    """A read-only view of one JSON value that remembers its file and path.

    Read ``.value`` to decide, sort or compare; show it only through :func:`fig` or :func:`text`.
    """

    def __init__(self, value: Any, source: str, path: tuple[str | int, ...] = ()) -> None:
        self.value = value
        self.source = source
        self.path = path

    def __getitem__(self, key: str | int) -> Node:
        try:
            child = self.value[key]
        except (KeyError, IndexError, TypeError) as err:
            where = "/".join(str(part) for part in (*self.path, key))
            raise KeyError(f"benchmarks/{self.source}: no entry {where!r}") from err
        return Node(child, self.source, (*self.path, key))

    def get(self, key: str) -> Node | None:
        """The child ``key`` of an object, or None when it has none."""
        return self[key] if isinstance(self.value, dict) and key in self.value else None

    def items(self) -> Iterator[tuple[Key, Node]]:
        """(key, child) pairs of an object, in the file's order."""
        for key in self.value:
            yield Key(key, self.source, (*self.path, key)), self[key]

    def __iter__(self) -> Iterator[Node]:
        """The elements of an array (the values of an object)."""
        keys = self.value if isinstance(self.value, dict) else range(len(self.value))
        for key in keys:
            yield self[key]

    def __len__(self) -> int:
        return len(self.value)


class Key(Node):
    """An object's key, shown as text (rotation names, class names, ...)."""


@dataclass(frozen=True)
class Derived:
    """A figure computed from several JSON values (``op`` of :data:`DERIVED_OPS`)."""

    op: str
    nodes: tuple[Node, ...]

    @property
    def value(self) -> float:
        return DERIVED_OPS[self.op]([node.value for node in self.nodes])


def derived(op: str, nodes: Iterable[Node]) -> Derived:
    """The minimum, maximum or mean of several figures of one file, traceable like one."""
    nodes = tuple(nodes)
    if op not in DERIVED_OPS or not nodes or len({node.source for node in nodes}) != 1:
        raise ValueError(f"derived figure: op {op!r} over {len(nodes)} nodes of one file")
    return Derived(op, nodes)


# --- formatting: every shown figure is marked -------------------------------------------------


def format_number(value: float, digits: int | None, scale: float) -> str:
    """``value * scale`` with ``digits`` decimals and thousands commas (no ``-0``).

    ``digits=None`` shows the value as JSON wrote it (a parameter such as ``0.97``).
    """
    if digits is None:
        return repr(value * scale if scale != 1.0 else value)
    shown = f"{value * scale:,.{digits}f}"
    return shown[1:] if re.fullmatch(r"-0[.,0]*", shown) else shown


def _mark(payload: dict[str, Any], shown: str) -> str:
    return f"{MARK_OPEN}{json.dumps(payload, sort_keys=True)}{MARK_SEP}{shown}{MARK_CLOSE}"


def fig(item: Node | Derived, digits: int | None = 2, scale: float = 1.0) -> str:
    """One figure, ``digits`` decimals, multiplied by ``scale``; ``–`` for a JSON null."""
    nodes = item.nodes if isinstance(item, Derived) else (item,)
    if any(node.value is None for node in nodes):
        return "–"
    for node in nodes:
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise TypeError(f"benchmarks/{node.source}: {node.path} is not a number")
    payload = {
        "source": nodes[0].source,
        "paths": [list(node.path) for node in nodes],
        "op": item.op if isinstance(item, Derived) else None,
        "digits": digits,
        "scale": scale,
    }
    return _mark(payload, format_number(item.value, digits, scale))


def text(node: Node) -> str:
    """A JSON string (or an object's key) as it is."""
    if not isinstance(node.value, str):
        raise TypeError(f"benchmarks/{node.source}: {node.path} is not a string")
    kind = "key" if isinstance(node, Key) else "string"
    return _mark({"source": node.source, "paths": [list(node.path)], "kind": kind}, node.value)


def pct(item: Node | Derived, digits: int = 1) -> str:
    """A share in [0, 1] as a percentage."""
    shown = fig(item, digits, 100.0)
    return shown if shown == "–" else f"{shown} %"


def count(item: Node | Derived) -> str:
    """A whole number with thousands commas."""
    return fig(item, 0)


def ms(seconds: Node | Derived, digits: int = 1) -> str:
    """Seconds shown in milliseconds."""
    return f"{fig(seconds, digits, 1000.0)} ms"


def code(node: Node) -> str:
    """A JSON string shown as inline code."""
    return f"`{text(node)}`"


def strip_marks(marked: str) -> str:
    """The text as written to the docs: every mark replaced by what it shows."""
    return MARK_RE.sub(lambda match: match.group(2), marked)


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


# --- sections ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Row:
    """One line of the README's headline table."""

    measure: str
    result: str
    worst: str


@dataclass(frozen=True)
class Section:
    """One section of docs/results.md: its JSON files, its renderer, how to record it."""

    title: str
    sources: tuple[str, ...]
    command: str
    render: Callable[..., str] | None = None
    headline: Callable[..., list[Row]] | None = None
    #: whether the README's headline table names the section while it is not yet recorded
    in_headline: bool = False

    @property
    def anchor(self) -> str:
        """GitHub's anchor of the section's heading."""
        slug = re.sub(r"[^\w\- ]", "", self.title.lower())
        return slug.replace(" ", "-")

    def recorded(self, root: Path) -> bool:
        """Whether every JSON file of the section is committed."""
        return all((root / "benchmarks" / name).is_file() for name in self.sources)

    def load(self, root: Path) -> list[Node]:
        """The section's JSON files, one Node each."""
        nodes = []
        for name in self.sources:
            path = root / "benchmarks" / name
            try:
                nodes.append(Node(json.loads(path.read_text(encoding="utf-8")), name))
            except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
                raise SystemExit(f"make_results: {path}: cannot read: {err}") from err
        return nodes


# --- renderers, one per JSON ------------------------------------------------------------------

Column = tuple[str, Callable[[Any], str]]


def col(head: str, show: Callable[[Node], str], path: str = "") -> Column:
    """A table column: ``show`` of the entry at ``path`` ("a/b/c") inside each row's node."""
    keys = [key for key in path.split("/") if key]

    def cell(node: Node) -> str:
        for key in keys:
            node = node[int(key) if isinstance(node.value, list) else key]
        return show(node)

    return head, cell


def table_of(items: Iterable[Any], columns: Sequence[Column]) -> str:
    """A Markdown table with one row per item and one (header, cell function) per column."""
    items = list(items)
    return table([head for head, _ in columns], ([cell(i) for _, cell in columns] for i in items))


def by_key(node: Node, key_head: str, columns: Sequence[Column]) -> str:
    """A table of a JSON object: one row per key (its first cell), columns of its value."""
    first: Column = (key_head, lambda pair: text(pair[0]))
    rest = [(head, lambda pair, cell=cell: cell(pair[1])) for head, cell in columns]
    return table_of(node.items(), [first, *rest])


def paragraphs(*parts: str) -> str:
    """Blocks of Markdown, a blank line apart."""
    return "\n\n".join(parts)


def with_share(pair: Node) -> str:
    """``name (12.3 %)`` from a ``[name, share]`` entry."""
    return f"{text(pair[0])} ({pct(pair[1])})"


def worst_class(triple: Node) -> str:
    """``class, rotation (12.3 %)`` from a ``[class, rotation, share]`` entry."""
    return f"{text(triple[0])}, {text(triple[1])} ({pct(triple[2])})"


def share_of(share: str) -> Callable[[Node], str]:
    """``12.3 % of 45`` from an entry with ``share`` and ``n``."""
    return lambda node: f"{pct(node[share])} of {count(node['n'])}"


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
    return [items[i][key] for i in range(len(items.value))]


def render_select_robust(data: Node) -> str:
    stage_a, stage_b = data["stage_A"], data["stage_B"]

    def rows(stage: Node) -> str:
        return table_of(
            [stage["candidates"][i] for i in range(len(stage["candidates"].value))],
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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
    pairs = [data["scene_pairs"][i] for i in range(len(data["scene_pairs"].value))]

    def scene(c: Node, key: str) -> list[Node]:
        return [c["scene"][i][key] for i in range(len(c["scene"].value))]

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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
    figures = list(data["instance_figures"].items())
    today = rows[0]

    def instance(c: Node, key: str) -> list[Node]:
        return [c["instance"][i][key] for i in range(len(c["instance"].value))]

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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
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
        (part["candidates"][i] for i in range(len(part["candidates"].value))),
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
    today = next(
        part["candidates"][i]
        for i in range(len(part["candidates"].value))
        if part["candidates"][i]["name"].value == "weights 1 / 1 / 1 / 1"
    )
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
    rows = [part["candidates"][i] for i in range(len(part["candidates"].value))]
    rows += [part["novelty"][i] for i in range(len(part["novelty"].value))]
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
    return [row["accepted"][i] for i in range(len(row["accepted"].value))]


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


def seconds(digits: int) -> Callable[[Node], str]:
    """Seconds with ``digits`` decimals and the unit."""
    return lambda node: f"{fig(node, digits)} s"


def render_startup(data: Node) -> str:
    return paragraphs(
        f"Each case a fresh process, {count(data['runs'])} interleaved rounds after a warm-up; "
        f"load average {fig(data['load_average'], 1)}; `rgbd-rbf compile` took "
        f"{fig(data['compile_s'], 1)} s in that run. CPU time is the process's user + system "
        "time; the `(jit)` cases are the same commands with `RGBD_RBF_KERNELS=jit`.",
        by_key(
            data["cases"],
            "case",
            [
                col("median wall", seconds(3), "median_s"),
                col("p90", seconds(3), "p90_s"),
                col("× `python -c pass`", lambda n: fig(n, 1), "ratio_to_python"),
                col("median CPU", seconds(3), "median_cpu_s"),
            ],
        ),
    )


def headline_startup(data: Node) -> list[Row]:
    frame, jit = data["cases"]["classify frame"], data["cases"]["classify frame (jit)"]
    return [
        Row(
            "`rgbd-rbf classify` of one RGB-D frame, start to finish (compiled kernels)",
            f"{fig(frame['median_s'], 2)} s median ({fig(jit['median_s'], 2)} s just in time)",
            f"p90 {fig(frame['p90_s'], 2)} s at load {fig(data['load_average'], 1)}",
        )
    ]


def milliseconds(node: Node) -> str:
    """Milliseconds (already in ms) with one decimal and the unit."""
    return f"{fig(node, 1)} ms"


def render_kernels(data: Node) -> str:
    return paragraphs(
        f"CPU time per frame of the frame recogniser, compiled and just-in-time kernels in "
        f"alternating child processes, {count(data['rounds'])} rounds of "
        f"{count(data['repeats'])} repeats, answers checked equal; load average "
        f"{fig(data['load_average'], 1)}.",
        by_key(
            data["frames_ms"],
            "frame",
            [
                col("compiled", milliseconds, "compiled"),
                col("just in time", milliseconds, "jit"),
                col("compiled / just in time", fig, "ratio"),
            ],
        ),
    )


def times_c(node: Node) -> str:
    """A ratio to the C single pass, ``2.5×``."""
    return f"{fig(node, 2)}×"


def render_speed(data: Node, previous: Node) -> str:
    frames = data["frames"]
    rows = [
        col("C single pass", milliseconds, "c_single_pass_ms"),
        col("default", milliseconds, "default/cpu_ms/median"),
        col("default / C", times_c, "default/over_c"),
        col("depth-gap", milliseconds, "depth_gap/cpu_ms/median"),
        col("depth-gap / C", times_c, "depth_gap/over_c"),
        col("regions", count, "default/regions"),
    ]
    stages = [
        col(head, milliseconds, f"default/stages_cpu_ms/{key}")
        for head, key in (
            ("back-projection", "backprojection"),
            ("supports", "supports"),
            ("regions", "regions"),
            ("signatures", "signatures"),
            ("classifier", "classification"),
        )
    ]
    parts = [
        "CPU time on one core (the process pinned to the first CPU), median of "
        f"{count(data['rounds'])} rounds × {count(data['repeats'])} calls per frame; the C "
        "program (back-projection, four-connected depth-gap components, per-region PCA box, "
        "optimised by the system C compiler without fast-math) and ours alternate round by "
        "round on the same depth images. Load average "
        f"{fig(data['load_before']['1min'], 1)} at the start, "
        f"{fig(data['load_after']['1min'], 1)} at the end. Whole `FrameRecognizer` call, "
        "depth image to classified regions, a fresh support fit every frame:",
        by_key(frames, "frame", rows),
        "The default mode's stages, each called alone (CPU ms, median):",
        by_key(frames, "frame", stages),
    ]
    if data["lccp"].value:
        parts += [
            "Segmentation (supports + regions) against PCL supervoxels + LCCP on the points "
            "our supports leave (LCCP: the minimum of its repeats):",
            by_key(
                frames,
                "frame",
                [
                    col("ours", milliseconds, "segmentation_cpu_ms/with_supports"),
                    col("regions alone", milliseconds, "segmentation_cpu_ms/regions"),
                    col("PCL LCCP", milliseconds, "lccp_cpu_ms"),
                    col("ours / LCCP", fig, "segmentation_over_lccp"),
                ],
            ),
        ]
    parts += [
        f"The same benchmark on the previous code (`bench_speed_previous.json`: the same "
        f"command in a checkout of commit {text(previous['commit'])} with `--output`), run "
        "minutes apart on the same machine, load average "
        f"{fig(previous['load_before']['1min'], 1)}: the C pass's own time moves with the "
        "machine's state from run to run, so the ratios of one code are compared only within "
        "such a pair of runs.",
        table_of(
            [(key, node, previous["frames"][key.value]) for key, node in frames.items()],
            [
                ("frame", lambda r: text(r[0])),
                ("previous: C", lambda r: milliseconds(r[2]["c_single_pass_ms"])),
                ("previous: default / C", lambda r: times_c(r[2]["default"]["over_c"])),
                ("now: C", lambda r: milliseconds(r[1]["c_single_pass_ms"])),
                ("now: default / C", lambda r: times_c(r[1]["default"]["over_c"])),
            ],
        ),
    ]
    return paragraphs(*parts)


def headline_speed(data: Node, previous: Node) -> list[Row]:
    pcl = data["frames"]["pcl-kinect"]
    target = data["targets"]["default_over_c"]
    return [
        Row(
            "Default recognition of a frame against a single-pass C program, same run, one core "
            "(PCL Kinect scene)",
            f"{times_c(pcl['default']['over_c'])} the C program's CPU time "
            f"({milliseconds(pcl['default']['cpu_ms']['median'])}); target "
            f"{times_c(target['target'])}",
            f"worst frame {times_c(target['worst_frame'])}, load "
            f"{fig(data['load_before']['1min'], 1)}; the previous code minutes apart "
            f"{times_c(previous['frames']['pcl-kinect']['default']['over_c'])} (C pass "
            f"{milliseconds(previous['frames']['pcl-kinect']['c_single_pass_ms'])})",
        )
    ]


def start_end(start: str, end: str, digits: int = 1) -> Callable[[Node], str]:
    """``a → b`` of two entries of one object."""
    return lambda node: f"{fig(node[start], digits)} → {fig(node[end], digits)}"


WATCH_SOAK_ROWS: list[Column] = [
    ("frames", lambda d: count(d["frames"])),
    ("median ms per frame, start → end", start_end("start_p50_ms", "end_p50_ms")),
    ("p99 ms per frame, start → end", start_end("start_p99_ms", "end_p99_ms")),
    ("CPU ms per frame, start → end", start_end("start_cpu_ms_per_frame", "end_cpu_ms_per_frame")),
    ("resident MiB, after warm-up → end", start_end("rss_after_warmup_mib", "rss_end_mib")),
    ("tracks closed", lambda d: count(d["tracks_closed"])),
    ("tracks open at the end", lambda d: count(d["open_at_end"])),
]


def render_soak(watch_jit: Node, watch_compiled: Node, library: Node) -> str:
    library_rows: list[Column] = [
        ("frames", lambda d: count(d["frames"])),
        ("objects", lambda d: count(d["objects"])),
        (
            "median / p99 / max per frame",
            lambda d: " / ".join(ms(d[key]) for key in ("p50_s", "p99_s", "max_s")),
        ),
        (
            "median, first tenth → last tenth",
            lambda d: f"{ms(d['first_tenth_p50_s'])} → {ms(d['last_tenth_p50_s'])}",
        ),
        ("resident MB, after warm-up → end", start_end("rss_after_warmup_mb", "rss_end_mb")),
    ]
    return paragraphs(
        "One process each; memory and time per frame must stay flat (bounded state). `watch`: a "
        "folder of real Kinect PCD frames (the PCL scene and mOSD test frames, in blocks so that "
        "tracks close); start = frames "
        f"{count(watch_compiled['start_frames'][0])}–{count(watch_compiled['start_frames'][1])}, "
        f"end = frames {count(watch_compiled['end_frames'][0])}–"
        f"{count(watch_compiled['end_frames'][1])}. The library run: `recognize` on real frames "
        "with sensor-like noise, holes and empty frames.",
        table_of(
            WATCH_SOAK_ROWS,
            [
                ("`rgbd-rbf watch` on real Kinect frames", lambda row: row[0]),
                ("just in time", lambda row: row[1](watch_jit)),
                ("compiled", lambda row: row[1](watch_compiled)),
            ],
        ),
        *filter(None, [render_watch_trend(watch_compiled)]),
        table_of(
            library_rows,
            [
                ("frame recogniser on noisy real frames (library)", lambda row: row[0]),
                ("", lambda row: row[1](library)),
            ],
        ),
    )


def _block_row(data: Node, name: str, i: int) -> list[str]:
    """One block of a watch soak: where it starts, CPU ms and p50 per frame, load average."""
    keys = ("block_cpu_ms_per_frame", "block_p50_ms", "block_load_avg_1min")
    first = count(data["block_first_frames"][i])
    return [name, first, *(fig(data[key][i], 1 if key != keys[2] else 2) for key in keys)]


def _block_extremes(data: Node, op: str) -> list[str]:
    """The lowest or highest block figures of a watch soak (each column on its own)."""
    keys = ("block_cpu_ms_per_frame", "block_p50_ms", "block_load_avg_1min")
    name = "lowest block" if op == "min" else "highest block"
    cells = [fig(derived(op, _each_list(data[key])), 1 if key != keys[2] else 2) for key in keys]
    return [name, "–", *cells]


def _each_list(node: Node) -> list[Node]:
    return [node[i] for i in range(len(node.value))]


def render_watch_trend(data: Node) -> str:
    """The trend of a watch soak over its blocks and the fresh process beside its end."""
    if data.get("block_cpu_ms_per_frame") is None:
        return ""
    n = len(data["block_first_frames"].value)
    rows = [_block_row(data, "first block (the start window)", 0)]
    rows += [_block_row(data, "middle block", n // 2), _block_row(data, "last block", n - 1)]
    rows += [_block_extremes(data, "min"), _block_extremes(data, "max")]
    head = ["block", "from frame", "CPU ms per frame", "p50 ms", "load average, one minute"]
    trend = (
        f"The compiled run block by block ({count(data['block_frames'])} frames each after the "
        "warm-up, the same scene mix in each; the load average is the machine's, this run "
        "included, when the block ends). Least-squares slope over the blocks: CPU "
        f"{fig(data['cpu_slope_ms_per_10k_frames'], 2)} ms per frame, p50 "
        f"{fig(data['p50_slope_ms_per_10k_frames'], 2)} ms, per ten thousand frames."
    )
    parts = [trend, table(head, rows)]
    if data.get("fresh_start_cpu_ms_per_frame") is not None:
        parts.append(
            "The start window again in a fresh process, right after the run "
            f"({fig(data['fresh_minutes_after_end'], 1)} min after the end window): CPU "
            f"{fig(data['fresh_start_cpu_ms_per_frame'], 1)} ms per frame, p50 "
            f"{fig(data['fresh_start_p50_ms'], 1)} ms, load average "
            f"{fig(data['fresh_load_avg_1min'], 2)}; the long run's end window: CPU "
            f"{fig(data['end_cpu_ms_per_frame'], 1)} ms, p50 {fig(data['end_p50_ms'], 1)} ms, "
            f"load average {fig(data['end_load_avg_1min'], 2)}; its own start window: "
            f"CPU {fig(data['start_cpu_ms_per_frame'], 1)} ms, p50 "
            f"{fig(data['start_p50_ms'], 1)} ms."
        )
    return paragraphs(*parts)


def headline_soak(watch_jit: Node, watch_compiled: Node, library: Node) -> list[Row]:
    data = watch_compiled
    return [
        Row(
            f"`rgbd-rbf watch`, {count(data['frames'])} real frames in one process",
            f"median {start_end('start_p50_ms', 'end_p50_ms')(data)} ms per frame, "
            f"{start_end('rss_after_warmup_mib', 'rss_end_mib', 0)(data)} MiB",
            f"p99 {fig(data['end_p99_ms'], 1)} ms at the end",
        )
    ]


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


CLUTTER_METHODS = (
    ("depth-gap", "depth gap"),
    ("convexity", "default (convexity)"),
    ("pcl-lccp", "PCL supervoxels + LCCP"),
)


def _matched(cell: Node) -> str:
    return f"{pct(cell['rate_80'], 0)} ({count(cell['matched_80'])} of {count(cell['objects'])})"


def _failures(kinds: Node) -> str:
    return ", ".join(f"{text(kind)} {count(n)}" for kind, n in kinds.items()) or "none"


def render_clutter(data: Node) -> str:
    rotations = list(data["rotations"].items())
    heads = [f"rotation {text(key)}: report side" for key, _ in rotations]
    rows, failures = [], []
    for kind, _ in rotations[0][1]["kinds"].items():
        cells = [rotation["kinds"][kind.value] for _, rotation in rotations]
        for method, name in CLUTTER_METHODS:
            if any(cell.get(method) is None for cell in cells):
                continue
            worst = derived("min", (cell[method]["rate_80"] for cell in cells))
            rows.append([text(kind), name, *(_matched(c[method]) for c in cells), pct(worst, 0)])
        failures.append([text(kind), *(_failures(c["convexity_failures"]) for c in cells)])
    chosen = [
        [f"rotation {text(key)}", ", ".join(f"`{text(k)}` {fig(v, None)}"
                                            for k, v in rotation["convexity_options"].items())]
        for key, rotation in rotations
    ]  # fmt: skip
    speed = data["speed"]
    return paragraphs(
        *([_clutter_default(data["containers"])] if data.get("containers") else []),
        "Every mOSD frame (boxes, stacked boxes, occluded objects, cylinders, mixed and complex "
        "scenes) falls in one of two halves, both holding mixed and complex scenes; each "
        "rotation tunes every method on one half by the rule in `benchmarks/bench_clutter.py` "
        "and reports on the other. Share of the ground-truth objects whose best region reaches "
        "the benchmark's match (IoU of four fifths or more; the convexity rows are the "
        "defaults of that run, before the container join was turned on: the join's figures on "
        "the same report sides are the container rule's, below):",
        table(["scene kind", "method", *heads, "worst"], rows),
        "Objects the default misses, by failure kind (merge: its best region holds another "
        "object too; split: two or more regions hold a tenth of it each; other: one region, "
        "too small or too large):",
        table(["scene kind", *heads], failures),
        "The options each rotation chose on its tuning half (the package defaults are the "
        "first rotation's):",
        table(["rotation", "options"], chosen),
        f"CPU time per frame on one core, median over the first rotation's report frames "
        f"(load average {fig(speed['load_average'], 1)}): supports "
        f"{fig(speed['supports_ms'], 1)} ms + regions {fig(speed['regions_ms'], 1)} ms; the "
        f"depth gap {fig(speed['depth_gap_ms'], 1)} ms; PCL supervoxels + LCCP "
        f"{fig(speed['lccp_ms'], 1)} ms on the same points (ours over PCL's, both with our "
        f"supports: {fig(speed['ratio_with_supports'], 2)}×; regions alone: "
        f"{fig(speed['ratio_without_supports'], 2)}×).",
        *([_container_rule(data["containers_third"])] if data.get("containers_third") else []),
        *([_container_rule(data["containers"])] if data.get("containers") else []),
    )


def _clutter_default(containers: Node) -> str:
    """The default segmentation on each rotation's report side (the container rule's run)."""
    rotations = list(containers["rotations"].items())
    heads = [f"rotation {text(key)}: report side" for key, _ in rotations]
    rows = []
    for kind, _ in rotations[0][1]["report"].items():
        cells = [rotation["report"][kind.value] for _, rotation in rotations]
        for method, name in CLUTTER_METHODS:
            worst = derived("min", (cell[method]["rate_80"] for cell in cells))
            rows.append([text(kind), name, *(_matched(c[method]) for c in cells), pct(worst, 0)])
    return paragraphs(
        "### The default segmentation on the unseen half of each rotation",
        "The package's default (convexity with its container join, each rotation at its own "
        "choice of the container rule below) beside the depth gap and PCL supervoxels + "
        "LCCP, each tuned on the other half: share of the ground-truth objects whose best "
        "region reaches an IoU of four fifths or more.",
        table(["scene kind", "method", *heads, "worst"], rows),
        "### How the stages were tuned",
    )


def headline_clutter(data: Node) -> list[Row]:
    # the default segmentation is the container rule's choice: its report sides are the
    # default's (each rotation at its own choice, as every method in the main table)
    rotations = [rotation["report"] for _, rotation in data["containers"]["rotations"].items()]
    kinds = [kind.value for kind, _ in rotations[0].items() if kind.value != "all"]
    worst = derived("min", (r[k]["convexity"]["rate_80"] for r in rotations for k in kinds))
    every = derived("min", (r["all"]["convexity"]["rate_80"] for r in rotations))
    lccp = derived("min", (r["all"]["pcl-lccp"]["rate_80"] for r in rotations))
    return [
        Row(
            "Segmentation in clutter (mOSD, unseen half of each rotation, the default with its "
            "container join), objects matched",
            f"{pct(every, 0)} of all objects on the worse rotation (PCL LCCP {pct(lccp, 0)})",
            f"worst scene kind {pct(worst, 0)}",
        )
    ]


def render_containers(data: Node) -> str:
    desk, off = data["desk_mug"], data["desk_mug_off"]
    rows = [
        [f"YCB {text(frame)}", text(obj), count(n),
         count(data["ycb_off"][frame.value]["pieces"][obj.value])]
        for frame, entry in data["ycb"].items()
        for obj, n in entry["pieces"].items()
    ]  # fmt: skip
    heads = ["frame", "object", "regions (default)", "regions (container join off)"]
    return paragraphs(
        f"The UW desk mug is one region in {count(desk['one_region'])} of "
        f"{count(desk['frames'])} desk frames with the default segmentation (its container "
        "join chosen by the container rule under [segmentation in clutter]"
        f"(#segmentation-in-clutter)), in {count(off['one_region'])} with the join off. "
        "Regions per container or multi-part object on the YCB frames "
        "(boxes drawn by hand, see `benchmarks/bench_containers.py` and "
        "[the overlays](segmentation.md)):",
        table(heads, rows),
    )


def _point(point: Node) -> str:
    return ", ".join(f"`{text(k)}` {fig(v, None)}" for k, v in point.items())


def _container_rule(rule: Node) -> str:
    rows = []
    for key, rotation in rule["rotations"].items():
        stage = list(rotation["stage"])
        off, best = stage[0], min(stage[1:], key=lambda r: (-r["matched_80"].value,
                                                           -r["mean_best_iou"].value))  # fmt: skip
        lost = ", ".join(
            f"{text(kind)} {count(off['per_kind'][kind.value])} → {count(n)}"
            for kind, n in best["per_kind"].items()
            if n.value < off["per_kind"][kind.value].value
        )
        clean = [r for r in stage[1:] if r["admissible"].value]
        listed = "; ".join(_point(r["point"]) for r in clean) or "none"
        if len(clean) > 3:  # the count, and the best of them
            top = min(clean, key=lambda r: (-r["matched_80"].value, -r["mean_best_iou"].value))
            listed = (
                f"more than three; the best: {_point(top['point'])} ({count(top['matched_80'])})"
            )
        rows.append([
            f"rotation {text(key)}", count(off["matched_80"]), count(best["matched_80"]),
            lost or "none", listed,
            "off" if rotation["choice"]["container_depth"].value == 0 else "on",
        ])  # fmt: skip
    heads = ["rotation", "off", "best point", "lost at the best point",
             "points without a loss", "chosen"]  # fmt: skip
    version = rule["version"].value if rule.get("version") is not None else None
    parts = [
        "The fourth version of the container rule, on the same tuning halves (per rotation: "
        "the join off, the third version's choice with the bend test, and without it):"
        if version == 4 else
        "The container join (a region seen over another's rim joins it: a mug's inside) was "
        "put to the container rule of `benchmarks/bench_clutter.py`: each rotation may turn "
        "it on only at a grid point that loses no object at an IoU of four fifths on any scene "
        "kind of its tuning half. Tuning-half objects matched with it off and at its best grid "
        "point, what that point loses, and the points of the grid that lose nothing:",
        table(heads, rows),
    ]  # fmt: skip
    if version is not None:  # the versions with a report side
        report = [
            [f"rotation {text(key)}", text(kind),
             *(f"{count(m[k]['matched_80'])}/{count(m[k]['objects'])}"
               for k in ("convexity-before", "convexity"))]
            for key, rotation in rule["rotations"].items()
            for kind, m in rotation["report"].items()
        ]  # fmt: skip
        lead = (
            "Its third version recorded its choice only (the package default stayed off). "
            if version == 3 else
            "Its fourth version puts the bend test (`container_bend`, "
            f"{fig(rule['bend'], None)}: seen from above the support, the rim's region bows "
            "towards the camera and the inside away from it) on the third version's choice "
            "of each rotation, and both rotations chose the join with it: the package "
            "defaults are the first rotation's choice. "
        )  # fmt: skip
        parts += [
            lead + "Each rotation's choice on its report side (the other half), objects at an "
            "IoU of four fifths, the join off and at the choice:",
            table(["rotation", "scene kind", "join off", "join at the choice"], report),
        ]
    return paragraphs(*parts)


def _p50_p95(node: Node) -> str:
    return f"{fig(node['p50'], 1)} / {fig(node['p95'], 1)}"


ROS_NODE_BLOCKS: list[Column] = [
    ("input frames from", lambda b: count(b["first_frame"])),
    ("answers / s", lambda b: fig(b["output_hz"], 2)),
    ("latency p50 / p95, ms", lambda b: _p50_p95(b["latency_ms"])),
    ("node's own time p50 / p95, ms", lambda b: _p50_p95(b["node_pipeline_ms"])),
    ("target: p95 latency ≤, ms", lambda b: fig(b["target_latency_p95_ms"], 1)),
    ("met", lambda b: "yes" if b["target_met"].value else "no"),
    ("node resident MiB", lambda b: fig(b["rss_mib"], 1)),
]


def render_ros_node(data: Node) -> str:
    return paragraphs(
        f"`rgbd-rbf node` pinned to one core, fed {count(data['frames_in'])} real frames (the "
        f"shipped desk frames in turn) at {fig(data['input_hz'], 0)} Hz over DDS on the "
        f"loopback: {count(data['answers'])} answered in {fig(data['seconds'], 0)} s "
        f"({fig(data['output_hz'], 2)} per second), {count(data['dropped'])} dropped, none "
        "queued. Latency is the arrival of `detections` at a subscriber minus the input's "
        "stamp; the node's own time per frame (decoding, recognition, tracking, messages) is "
        "what it reports on `/diagnostics` (over its latest answers). Target, per block of input "
        f"frames: p95 latency ≤ the node's own p95 + {fig(data['target_margin_ms'], 0)} ms — "
        f"met in {count(data['blocks_meeting_target'])} of {count(data['n_blocks'])} blocks; "
        "the median over the blocks of (latency − own time) at p50 is "
        f"{fig(data['latency_minus_own_time_p50_ms_median'], 1)} ms. Resident memory "
        f"{fig(data['rss_mib_first_last'][0], 1)} → {fig(data['rss_mib_first_last'][1], 1)} MiB "
        f"over the run; load average at the end {fig(data['load_average_at_end'][0], 1)} on "
        f"{count(data['cpus'])} cores (the machine was shared: the rate follows the load).",
        table_of(data["blocks"], ROS_NODE_BLOCKS),
    )


NODE_STOP_RUNS: list[Column] = [
    ("signal", lambda r: text(r["signal"])),
    ("signal → exit, s", lambda r: fig(r["seconds"], 3)),
    ("exit code", lambda r: count(r["exit_code"])),
]


def render_node_stop(data: Node) -> str:
    return paragraphs(
        "`rgbd-rbf node` stopped by a signal while a camera streams the shipped desk frame "
        "into it over DDS on the loopback (rate and protocol: the benchmark's docstring; a "
        "row per run): at most "
        f"{fig(data['max_seconds'], 3)} s from the signal to the process's exit (median "
        f"{fig(data['median_seconds'], 3)} s; target {fig(data['target_seconds'], 0)} s), "
        f"every run exited cleanly: {'yes' if data['all_exit_0'].value else 'no'}. Load "
        f"average {fig(data['load_average_before'][0], 1)} on {count(data['cpus'])} cores.",
        table_of(data["runs"], NODE_STOP_RUNS),
    )


def headline_ros_node(data: Node) -> list[Row]:
    return [
        Row(
            f"`rgbd-rbf node` on one core, {fig(data['input_hz'], 0)} Hz camera, "
            f"{count(data['frames_in'])} frames",
            f"{fig(data['output_hz'], 2)} answers/s, the rest dropped; latency − own time "
            f"{fig(data['latency_minus_own_time_p50_ms_median'], 1)} ms at p50",
            f"memory {fig(data['rss_mib_first_last'][0], 0)} → "
            f"{fig(data['rss_mib_first_last'][1], 0)} MiB; p95 target met in "
            f"{count(data['blocks_meeting_target'])} of {count(data['n_blocks'])} blocks",
        )
    ]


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


SECTIONS: list[Section] = [
    Section(
        "Label sets on every rotation of the honest split",
        ("shift_protocol.json",),
        "nice .venv/bin/python benchmarks/shift_protocol.py --data ../shared/data",
        render_shift_protocol,
        headline_shift_protocol,
    ),
    Section(
        "Recognition on segmented regions",
        ("shift_protocol_segmented.json",),
        "nice .venv/bin/python benchmarks/shift_protocol_segmented.py",
        render_segmented,
    ),
    Section(
        "Scenes: what is stated about every region",
        ("bench_scenes.json",),
        "nice .venv/bin/python benchmarks/bench_scenes.py --data ../shared/data",
        render_scenes,
    ),
    Section(
        "Background regions: a learned score beside the hand-set tests",
        ("select_background.json",),
        "nice .venv/bin/python benchmarks/select_background.py --data ../shared/data",
        render_select_background,
        headline_background,
    ),
    Section(
        "Segmentation in clutter",
        ("bench_clutter.json",),
        "nice .venv/bin/python benchmarks/bench_clutter.py",
        render_clutter,
        headline_clutter,
        in_headline=True,
    ),
    Section(
        "Containers and objects of several parts",
        ("bench_containers.json",),
        "python benchmarks/bench_containers.py",
        render_containers,
    ),
    Section(
        "Speed against a C baseline",
        ("bench_speed.json", "bench_speed_previous.json"),
        "nice .venv/bin/python benchmarks/bench_speed.py",
        render_speed,
        headline_speed,
    ),
    Section(
        "Start-up of a command",
        ("bench_startup.json",),
        "python benchmarks/bench_startup.py --importtime",
        render_startup,
        headline_startup,
    ),
    Section(
        "Compiled and just-in-time kernels per frame",
        ("bench_kernels.json",),
        "python benchmarks/bench_kernels.py",
        render_kernels,
    ),
    Section(
        "Long runs",
        ("soak_watch.json", "soak_watch_compiled.json", "soak_100k.json"),
        "python benchmarks/soak_watch.py --frames 100000 --kernels compiled; "
        "python benchmarks/soak.py --frames 100000 --source shared",
        render_soak,
        headline_soak,
    ),
    Section(
        "The live node under a camera stream",
        ("bench_ros_node.json",),
        "nice -n 10 .venv-ros/bin/python benchmarks/bench_ros_node.py",
        render_ros_node,
        headline_ros_node,
    ),
    Section(
        "Stopping the live node",
        ("bench_node_stop.json",),
        "nice -n 10 .venv-ros/bin/python benchmarks/bench_node_stop.py",
        render_node_stop,
    ),
    Section(
        "Several views and unknown objects",
        ("fusion_rejection.json",),
        "nice .venv/bin/python benchmarks/fusion_rejection.py --data ../shared/data",
        render_fusion_rejection,
    ),
    Section(
        "Prediction speed of the classifier",
        ("bench_classifier.json",),
        "NUMBA_NUM_THREADS=1 nice python benchmarks/bench_classifier.py --threads 1 "
        "--data ../shared/data --real-only",
        render_bench_classifier,
        headline_bench_classifier,
    ),
    Section(
        "The cascade against the exact stage",
        ("bench_cascade.json",),
        "nice .venv/bin/python benchmarks/bench_cascade.py --data ../shared/data",
        render_bench_cascade,
    ),
    Section(
        "The paper's experiment on the honest and the random split",
        ("experiment.json",),
        "nice .venv/bin/python benchmarks/experiment.py --data ../shared/data",
        render_experiment,
        headline_experiment,
    ),
    Section(
        "Thresholds per class under the pseudo-instance groups",
        ("select_robust20.json",),
        "nice .venv/bin/python benchmarks/select_robust20.py --data ../shared/data",
        render_select_robust20,
    ),
    Section(
        "Calibration groups with the desk in the loss",
        ("select_robust19.json",),
        "nice .venv/bin/python benchmarks/select_robust19.py --data ../shared/data",
        render_select_robust19,
    ),
    Section(
        "The novelty bound under the new calibration groups",
        ("select_robust18.json",),
        "nice .venv/bin/python benchmarks/select_robust18.py --data ../shared/data",
        render_select_robust18,
    ),
    Section(
        "Calibration groups of the scene views",
        ("select_robust17.json",),
        "nice .venv/bin/python benchmarks/select_robust17.py --data ../shared/data",
        render_select_robust17,
    ),
    Section(
        "The novelty test's distance",
        ("select_robust16.json",),
        "nice .venv/bin/python benchmarks/select_robust16.py --data ../shared/data",
        render_select_robust16,
    ),
    Section(
        "Colour and size weights with new physical objects",
        ("select_robust15.json",),
        "nice .venv/bin/python benchmarks/select_robust15.py --data ../shared/data",
        render_select_robust15,
    ),
    Section(
        "New physical objects hidden inside the training sides",
        ("select_robust14.json",),
        "nice .venv/bin/python benchmarks/select_robust14.py --data ../shared/data",
        render_select_robust14,
    ),
    Section(
        "How the form group's weight was set",
        ("select_robust13.json",),
        "nice .venv/bin/python benchmarks/select_robust13.py --data ../shared/data",
        render_select_robust13,
    ),
    Section(
        "How the form cues were weighed as a fifth group",
        ("select_robust12.json",),
        "nice .venv/bin/python benchmarks/select_robust12.py --data ../shared/data",
        render_select_robust12,
    ),
    Section(
        "How the exemplars kept were weighed again",
        ("select_robust11.json",),
        "nice .venv/bin/python benchmarks/select_robust11.py --data ../shared/data",
        render_select_robust11,
    ),
    Section(
        "How the membership coverage was weighed beside the novelty bound",
        ("select_robust10.json",),
        "nice .venv/bin/python benchmarks/select_robust10.py --data ../shared/data",
        render_select_robust10,
    ),
    Section(
        "How the novelty bound was weighed against the baselines on their own representation",
        ("select_robust9.json",),
        "nice .venv/bin/python benchmarks/select_robust9.py --data ../shared/data",
        render_select_robust9,
    ),
    Section(
        "How the novelty bound was checked again with the weighed groups",
        ("select_robust8.json",),
        "nice .venv/bin/python benchmarks/select_robust8.py --data ../shared/data",
        render_select_robust8,
    ),
    Section(
        "How the feature groups were weighed",
        ("select_robust7.json",),
        "nice .venv/bin/python benchmarks/select_robust7.py --data ../shared/data",
        render_select_robust7,
    ),
    Section(
        "How the novelty test in each class's own spread was weighed",
        ("select_robust6.json",),
        "nice .venv/bin/python benchmarks/select_robust6.py --data ../shared/data",
        render_select_robust6,
    ),
    Section(
        "How the robust preset's novelty bound was checked against the baselines",
        ("select_robust5.json",),
        "nice .venv/bin/python benchmarks/select_robust5.py --data ../shared/data",
        render_select_robust5,
    ),
    Section(
        "How the robust preset's exemplars and novelty bound were checked again",
        ("select_robust4.json",),
        "nice .venv/bin/python benchmarks/select_robust4.py --data ../shared/data",
        render_select_robust4,
    ),
    Section(
        "Novelty scores on the inner folds",
        ("study_novelty.json",),
        "nice .venv/bin/python benchmarks/study_novelty.py --data ../shared/data",
        render_study_novelty,
    ),
    Section(
        "How the robust preset's novelty bound was chosen",
        ("select_robust3.json",),
        "nice .venv/bin/python benchmarks/select_robust3.py --data ../shared/data",
        render_select_robust3,
    ),
    Section(
        "How the robust preset was re-chosen: exemplars, representation, form cues",
        ("select_robust2.json",),
        "nice .venv/bin/python benchmarks/select_robust2.py --data ../shared/data",
        render_select_robust2,
    ),
    Section(
        "How the robust preset was chosen",
        ("select_robust.json",),
        "nice .venv/bin/python benchmarks/select_robust.py --data ../shared/data",
        render_select_robust,
    ),
    Section(
        "How the previous robust preset was chosen",
        ("select_preset.json",),
        "nice .venv/bin/python benchmarks/select_preset.py --data ../shared/data",
        render_select_preset,
    ),
]


# --- the page, the README's table, --check ----------------------------------------------------


def render_section(section: Section, root: Path) -> str:
    """One section of docs/results.md, marks included."""
    files = ", ".join(f"`benchmarks/{name}`" for name in section.sources)
    head = f"## {section.title}\n\n"
    if not section.recorded(root):
        missing = f"no committed {files} holds these figures. Command: `{section.command}`"
        return f"{head}*Not yet recorded: {missing}.*"
    if section.render is None:
        raise SystemExit(f"make_results: {files} committed but no renderer registered")
    body = section.render(*section.load(root))
    return f"{head}Record: {files}. Reproduce: `{section.command}`.\n\n{body}"


def render_results(root: Path = ROOT) -> str:
    """docs/results.md, marks included (:func:`strip_marks` gives the file's text)."""
    contents = "\n".join(f"- [{s.title}](#{s.anchor})" for s in SECTIONS)
    intro = (
        "# Results\n\n"
        "<!-- generated by benchmarks/make_results.py from benchmarks/*.json: edit the "
        "benchmarks or the script, not this file -->\n\n"
        "Every figure on this page is read from a JSON file a benchmark wrote and committed in "
        "`benchmarks/`; `python benchmarks/make_results.py` writes the page again, and the test "
        "suite fails when the page and the files disagree. How each default was chosen is in "
        "[defaults.md](defaults.md).\n\n" + contents
    )
    return "\n\n".join([intro, *(render_section(s, root) for s in SECTIONS)]) + "\n"


def render_headline(root: Path = ROOT) -> str:
    """The README's headline table (between the markers), marks included."""
    rows: list[Row] = []
    for section in SECTIONS:
        link = f"docs/results.md#{section.anchor}"
        if not section.recorded(root):
            if section.in_headline or section.headline is not None:
                rows.append(Row(f"[{section.title}]({link})", "not yet recorded", ""))
        elif section.headline is not None:
            for row in section.headline(*section.load(root)):
                rows.append(Row(f"[{row.measure}]({link})", row.result, row.worst))
    return table(["", "result", "worst case"], ([r.measure, r.result, r.worst] for r in rows))


def replace_headline(readme: str, headline: str) -> str:
    """The README's text with the table between the markers replaced."""
    start, end = readme.find(HEADLINE_OPEN), readme.find(HEADLINE_CLOSE)
    if start < 0 or end < start:
        raise SystemExit(f"make_results: {README}: no {HEADLINE_OPEN} … {HEADLINE_CLOSE} markers")
    return f"{readme[: start + len(HEADLINE_OPEN)]}\n{headline}\n{readme[end:]}"


def expected_files(root: Path = ROOT) -> dict[Path, str]:
    """What docs/results.md and README.md should hold, marks stripped."""
    readme = (root / README).read_text(encoding="utf-8")
    return {
        RESULTS: strip_marks(render_results(root)),
        README: replace_headline(readme, strip_marks(render_headline(root))),
    }


def differences(root: Path = ROOT) -> list[str]:
    """One line per file that differs from what the JSON gives (empty: all current)."""
    messages = []
    for name, expected in expected_files(root).items():
        path = root / name
        actual = path.read_text(encoding="utf-8") if path.is_file() else None
        if actual == expected:
            continue
        if actual is None:
            messages.append(f"{name}: missing")
            continue
        lines, wanted = actual.splitlines(), expected.splitlines()
        line = next(
            (n for n, (a, b) in enumerate(zip(lines, wanted, strict=False), 1) if a != b),
            min(len(lines), len(wanted)) + 1,
        )
        messages.append(f"{name}: differs from the benchmarks' JSON from line {line}")
    return messages


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when a file is stale")
    args = parser.parse_args(argv)
    if args.check:
        messages = differences(ROOT)
        for message in messages:
            print(
                f"make_results: {message}; run python benchmarks/make_results.py", file=sys.stderr
            )
        return 1 if messages else 0
    for name, content in expected_files(ROOT).items():
        path = ROOT / name
        if not path.is_file() or path.read_text(encoding="utf-8") != content:
            temporary = path.with_suffix(path.suffix + ".tmp")
            temporary.write_text(content, encoding="utf-8")
            temporary.replace(path)
            print(f"wrote {name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
