"""The docs' figures come from the benchmarks' JSON, and the project's text speaks of the project.

``benchmarks/make_results.py`` writes docs/results.md and the README's headline table; every
figure it shows is emitted inside a mark naming its JSON file and path. These tests trace every
mark back to the JSON with their own reading of the files, refuse any digit outside a mark, and
check that the committed files are what the JSON gives.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
GENERATOR = ROOT / "benchmarks" / "make_results.py"


@pytest.fixture(scope="module")
def make_results() -> Iterator[ModuleType]:
    spec = importlib.util.spec_from_file_location("make_results", GENERATOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_results"] = module  # dataclasses look their module up while defining
    # the script's folder, as Python puts it first on the path of a script it runs
    sys.path.insert(0, str(GENERATOR.parent))
    try:
        spec.loader.exec_module(module)
        yield module
    finally:
        del sys.modules["make_results"]
        sys.path.remove(str(GENERATOR.parent))


# --- independent checks of a marked rendering ------------------------------------------------


def _marks(module: ModuleType, marked: str) -> list[tuple[dict[str, Any], str]]:
    return [(json.loads(m.group(1)), m.group(2)) for m in module.MARK_RE.finditer(marked)]


def _lookup(document: Any, path: list[Any]) -> Any:
    for part in path:
        document = document[part]
    return document


def _expected_number(values: list[float], op: str | None, digits: int | None, scale: float) -> str:
    ops = {None: lambda v: v[0], "min": min, "max": max, "mean": lambda v: sum(v) / len(v)}
    value = ops[op](values)
    if digits is None:
        return repr(value * scale if scale != 1.0 else value)
    shown = f"{value * scale:,.{digits}f}"
    return shown.lstrip("-") if set(shown) <= set("-0.,") else shown


def wrong_marks(module: ModuleType, marked: str, root: Path) -> list[str]:
    """Marks whose shown text is not what their JSON path holds."""
    documents: dict[str, Any] = {}
    wrong = []
    for payload, shown in _marks(module, marked):
        source = payload["source"]
        if source not in documents:
            documents[source] = json.loads((root / "benchmarks" / source).read_text("utf-8"))
        document = documents[source]
        if payload.get("kind") == "key":
            *parent, key = payload["paths"][0]
            ok = key in _lookup(document, parent) and shown == key
        elif payload.get("kind") == "string":
            ok = _lookup(document, payload["paths"][0]) == shown
        else:
            values = [_lookup(document, path) for path in payload["paths"]]
            expected = _expected_number(values, payload["op"], payload["digits"], payload["scale"])
            ok = shown == expected
        if not ok:
            wrong.append(f"{source} {payload['paths']}: shows {shown!r}")
    return wrong


def untraced_figures(module: ModuleType, marked: str) -> list[str]:
    """Words with a digit outside every mark (a figure typed into the template)."""
    rest = module.MARK_RE.sub(" ", marked)
    rest = re.sub(r"<!--.*?-->", " ", rest)
    rest = re.sub(r"`[^`]*benchmarks/[^`]*`", " ", rest)  # a command that records a figure
    words = re.findall(r"[^\s|()`,;]*\d[^\s|()`,;]*", rest)
    return [word for word in words if word.rstrip(":.") not in module.LABEL_WORDS]


# --- the committed docs ------------------------------------------------------------------------


def test_committed_docs_are_what_the_json_gives() -> None:
    run = subprocess.run(
        [sys.executable, str(GENERATOR), "--check"], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stderr


@pytest.mark.parametrize("part", ["results", "rules", "headline"])
def test_every_shown_figure_is_its_json_value(make_results: ModuleType, part: str) -> None:
    marked = getattr(make_results, f"render_{part}")(ROOT)
    assert len(_marks(make_results, marked)) > 20
    assert wrong_marks(make_results, marked, ROOT) == []


@pytest.mark.parametrize("part", ["results", "rules", "headline"])
def test_no_figure_is_typed_into_the_text(make_results: ModuleType, part: str) -> None:
    marked = getattr(make_results, f"render_{part}")(ROOT)
    assert untraced_figures(make_results, marked) == []


def test_headline_table_links_to_the_results_page(make_results: ModuleType) -> None:
    headline = make_results.strip_marks(make_results.render_headline(ROOT))
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert headline in readme
    for section in make_results.SECTIONS:
        if section.headline is not None or section.in_headline:
            assert f"(docs/results.md#{section.anchor})" in headline


def test_every_section_is_on_one_page_and_the_rules_are_apart(make_results: ModuleType) -> None:
    results = make_results.strip_marks(make_results.render_results(ROOT))
    rules = make_results.strip_marks(make_results.render_rules(ROOT))
    for section in make_results.SECTIONS:
        heading = f"\n## {section.title}\n"
        on_results, on_rules = heading in results, heading in rules
        assert on_results != on_rules, section.title
        assert on_rules == (section.page == make_results.RULES)
    assert "## How the robust preset was chosen" in rules
    assert "## Label sets on every rotation of the honest split" in results


# --- the checks themselves can fail -------------------------------------------------------------


@pytest.fixture
def copy_of_docs(tmp_path: Path) -> Path:
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "docs").mkdir()
    for path in (ROOT / "benchmarks").glob("*.json"):
        shutil.copy(path, tmp_path / "benchmarks" / path.name)
    for page in ("results.md", "rules.md"):
        shutil.copy(ROOT / "docs" / page, tmp_path / "docs" / page)
    shutil.copy(ROOT / "README.md", tmp_path / "README.md")
    return tmp_path


@pytest.mark.parametrize("name", ["docs/results.md", "docs/rules.md", "README.md"])
def test_a_hand_edited_figure_fails_the_check(
    make_results: ModuleType, copy_of_docs: Path, name: str
) -> None:
    assert make_results.differences(copy_of_docs) == []
    path = copy_of_docs / name
    content = path.read_text(encoding="utf-8")
    edited = re.sub(r"\d+\.\d %", "99.9 %", content, count=1)
    assert edited != content
    path.write_text(edited, encoding="utf-8")
    assert [m.split(":")[0] for m in make_results.differences(copy_of_docs)] == [name]


def test_a_changed_json_value_fails_the_check(make_results: ModuleType, copy_of_docs: Path) -> None:
    path = copy_of_docs / "benchmarks" / "bench_startup.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    data["cases"]["classify frame"]["median_s"] += 0.1
    path.write_text(json.dumps(data), encoding="utf-8")
    assert {m.split(":")[0] for m in make_results.differences(copy_of_docs)} == {
        "docs/results.md",
        "README.md",
    }


def test_a_typed_figure_and_a_wrong_mark_are_found(make_results: ModuleType) -> None:
    startup = make_results.Node(
        json.loads((ROOT / "benchmarks" / "bench_startup.json").read_text("utf-8")),
        "bench_startup.json",
    )
    shown = make_results.fig(startup["runs"], 0)
    assert wrong_marks(make_results, shown, ROOT) == []
    assert untraced_figures(make_results, f"{shown} runs at 97 % load") == ["97"]
    forged = shown.replace(f"{make_results.MARK_SEP}{startup['runs'].value}", "\ue00112")
    assert wrong_marks(make_results, forged, ROOT) != []


def test_a_section_without_its_json_says_not_yet_recorded(
    make_results: ModuleType, tmp_path: Path
) -> None:
    section = make_results.Section("Something", ("absent.json",), "python benchmarks/x.py")
    rendered = make_results.render_section(section, tmp_path)
    assert "Not yet recorded" in rendered
    assert "`python benchmarks/x.py`" in rendered


# --- the project's words ------------------------------------------------------------------------

TEXT_PLACES = [
    "README.md",
    "CHANGELOG.md",
    "RELIABILITY.md",
    "docs",
    "src",
    "benchmarks",
    "examples",
]
FORBIDDEN = re.compile(
    r"\bsessions?\b|\bhelpers?\b|\bround\s+\d+|\bissues?[\s-]+#?\d+|\bissue\s+#\d+", re.IGNORECASE
)


def _project_text_files() -> Iterator[Path]:
    for place in TEXT_PLACES:
        path = ROOT / place
        if path.is_file():
            yield path
        else:
            for suffix in ("*.py", "*.md"):
                yield from sorted(path.rglob(suffix))


def _forbidden_words(path: Path) -> list[str]:
    lines = path.read_text(encoding="utf-8").splitlines()
    return [
        f"{path.relative_to(ROOT)}:{number}: {match.group(0)!r}"
        for number, line in enumerate(lines, 1)
        for match in FORBIDDEN.finditer(line)
    ]


def test_the_project_text_speaks_of_the_project() -> None:
    found = [hit for path in _project_text_files() for hit in _forbidden_words(path)]
    assert found == []


def test_the_word_check_finds_the_words_and_spares_code() -> None:
    for line in [
        "in this Session",
        "a helper",
        "round 2 of the",
        "issue 14",
        "Issue #3",
        "the issue-13 target",
    ]:
        assert FORBIDDEN.search(line), line
    for line in ["start_new_session=True", "rounds of timing", "the issues are", "aroundabout"]:
        assert not FORBIDDEN.search(line), line


# --- the README and the pages it links to -------------------------------------------------------

PAGES = [
    "README.md",
    "CHANGELOG.md",
    "RELIABILITY.md",
    *(f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")),
]
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _anchors(page: Path) -> set[str]:
    headings = re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), re.MULTILINE)
    return {re.sub(r"[^\w\- ]", "", h.strip().lower()).replace(" ", "-") for h in headings}


def test_the_readme_is_one_page_with_the_two_commands() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(readme.splitlines()) <= 250
    quick = readme.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert re.findall(r"```bash\n(.*?)\n```", quick, re.DOTALL) == ["make demo", "make test"]


@pytest.mark.parametrize("name", PAGES)
def test_links_between_pages_resolve(name: str) -> None:
    page = ROOT / name
    broken = []
    for target in LINK.findall(page.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target):
            continue  # a web address
        path, _, anchor = target.partition("#")
        linked = (page.parent / path).resolve() if path else page
        if not linked.exists() or (anchor and anchor not in _anchors(linked)):
            broken.append(target)
    assert broken == []
