"""Reading the benchmarks' JSON with provenance, the marks, and the table functions."""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
RESULTS = Path("docs/results.md")
#: the selection rules' records: how each default was weighed, beside docs/defaults.md
RULES = Path("docs/rules.md")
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
    #: the generated page the section is on (`RESULTS` or `RULES`)
    page: Path = RESULTS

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


# --- tables of the renderers ----------------------------------------------------------------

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
