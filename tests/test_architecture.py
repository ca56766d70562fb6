"""The package's layer rules, checked against its import graph (every import statement, parsed).

``docs/ARCHITECTURE.md`` states the layers in a table between ``<!-- layers -->`` markers: one
row per layer, lowest first, naming the subpackages (and root modules) on it. The rules:

- a module imports the project's modules of its own package, or of a *lower* layer, never of
  its own layer's other packages nor of a higher one (imports inside functions and under
  ``TYPE_CHECKING`` count: they are dependencies too);
- no module imports another subpackage's private module (a dotted part starting with ``_``),
  except the documented ``_runtime`` that every stage shares;
- every subpackage and root module is on exactly one layer;
- the package root holds only ``__init__``, ``__main__``, ``_version`` and ``errors``;
- no two public modules outside ``cli`` share a basename.
"""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from pathlib import Path

import rgbd_rbf

PACKAGE = Path(rgbd_rbf.__file__).resolve().parent
DOC = PACKAGE.parents[1] / "docs" / "ARCHITECTURE.md"
SHARED_PRIVATE = "_runtime"  # the one private subpackage every stage may import
ROOT_MODULES = {"__init__", "__main__", "_version", "errors"}


def layer_table() -> dict[str, int]:
    """``{top-level name: layer}`` from the table between ``<!-- layers -->`` markers."""
    text = DOC.read_text(encoding="utf-8")
    table = text.split("<!-- layers -->")[1]
    layers: dict[str, int] = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 2 or not cells[0].isdigit():
            continue
        for name in re.findall(r"`([\w.]+)`", cells[1]):
            assert name not in layers, f"{name} is on two layers"
            layers[name] = int(cells[0])
    return layers


def modules() -> Iterator[tuple[str, Path]]:
    """``(dotted name, path)`` of every module of the package."""
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def imported(module: str, path: Path) -> Iterator[str]:
    """Every ``rgbd_rbf`` module (or name in one) that the source file imports, anywhere."""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                source = ".".join([*base, *([node.module] if node.module else [])])
            else:
                source = node.module or ""
            names = [source, *(f"{source}.{a.name}" for a in node.names)]
        else:
            continue
        yield from (n for n in names if n.split(".")[0] == "rgbd_rbf")


def top(dotted: str) -> str:
    """The subpackage or root module a dotted name belongs to (``__init__`` for the root)."""
    parts = dotted.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def is_module(dotted: str) -> bool:
    relative = PACKAGE.joinpath(*dotted.split(".")[1:])
    return relative.with_suffix(".py").is_file() or (relative / "__init__.py").is_file()


def test_every_subpackage_and_root_module_is_on_one_layer():
    layers = layer_table()
    present = {top(m) for m, _ in modules()}
    assert present - set(layers) == set(), "not in the layer table of docs/ARCHITECTURE.md"
    assert set(layers) - present == set(), "in the layer table but not in the package"


def layer_violations(layers: dict[str, int], edges: list[tuple[str, str]]) -> list[str]:
    """The ``(importer, imported)`` module pairs that break the layer rule."""
    wrong = []
    for module, name in edges:
        here, there = top(module), top(name)
        if there != here and layers[there] >= layers[here]:
            wrong.append(f"{module} (layer {layers[here]}) imports {name} ({layers[there]})")
    return wrong


def all_edges() -> list[tuple[str, str]]:
    return [(module, name) for module, path in modules() for name in imported(module, path)]


def test_no_module_imports_its_own_layer_or_a_higher_one():
    assert layer_violations(layer_table(), all_edges()) == []


def test_no_module_imports_another_subpackages_private_module():
    wrong = []
    for module, path in modules():
        for name in imported(module, path):
            parts = name.split(".")
            private = any(p.startswith("_") for p in parts[2:]) or (
                len(parts) > 1 and parts[1].startswith("_")
            )
            if (
                private
                and top(name) not in (top(module), SHARED_PRIVATE, "_version")
                and is_module(name)
            ):
                wrong.append(f"{module} imports {name}")
    assert wrong == []


def test_the_root_holds_only_the_four_modules():
    root = {p.stem for p in PACKAGE.glob("*.py")}
    assert root == ROOT_MODULES


def test_no_two_public_modules_outside_cli_share_a_basename():
    seen: dict[str, list[str]] = {}
    for module, path in modules():
        parts = module.split(".")[1:]
        if path.name == "__init__.py" or not parts or parts[0] == "cli":
            continue
        if any(p.startswith("_") for p in parts):
            continue
        seen.setdefault(parts[-1], []).append(module)
    assert {name: found for name, found in seen.items() if len(found) > 1} == {}


def test_the_parser_sees_deferred_relative_and_type_checking_imports(tmp_path):
    source = tmp_path / "pipeline.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "from .. import errors\n"
        "from ._scratch import buffers\n"
        "if TYPE_CHECKING:\n"
        "    from rgbd_rbf.models import TrainedModel\n"
        "def run():\n"
        "    import rgbd_rbf.cli.main\n"
    )
    found = set(imported("rgbd_rbf.recognition.pipeline", source))
    assert {
        "rgbd_rbf.errors",
        "rgbd_rbf.recognition._scratch",
        "rgbd_rbf.models.TrainedModel",
        "rgbd_rbf.cli.main",
    } <= found


def test_the_layer_rule_refuses_upward_and_sideways_imports():
    layers = {"io": 3, "geometry": 2, "segmentation": 4, "plots": 13, "viewer": 13}
    edges = [
        ("rgbd_rbf.io.tf", "rgbd_rbf.geometry.quaternions"),  # down: fine
        ("rgbd_rbf.io.tf", "rgbd_rbf.io._bagfile"),  # own package: fine
        ("rgbd_rbf.geometry", "rgbd_rbf.segmentation.planes"),  # up
        ("rgbd_rbf.plots.overlay", "rgbd_rbf.viewer"),  # same layer
    ]
    assert len(layer_violations(layers, edges)) == 2
    assert layer_table()["cli"] > layer_table()["io"] > layer_table()["geometry"]
