"""Every public name has a runnable example: functions, classes and their public methods.

The public names are the ``__all__`` of the package and of every module whose dotted path has
no private part (``rgbd_rbf.cli`` aside: its subcommands are documented by ``--help``). A
callable passes when its docstring has an ``Examples`` section with a ``>>>`` line (the
examples run as doctests with the suite). Properties are attributes, documented in their
class's ``Attributes`` section, and are not enumerated.

``KNOWN_GAPS`` lists what still lacks an example: a new public name without one fails the
test, and so does a listed name that got one (remove it from the list), so the list only
shrinks.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Iterator
from types import ModuleType

import rgbd_rbf

KNOWN_GAPS: frozenset[str] = frozenset()  # none left: keep it so (add examples, not names)


def _public_modules() -> Iterator[ModuleType]:
    yield rgbd_rbf
    for info in pkgutil.walk_packages(rgbd_rbf.__path__, "rgbd_rbf."):
        parts = info.name.split(".")[1:]
        if any(p.startswith("_") for p in parts) or parts[0] == "cli":
            continue
        yield importlib.import_module(info.name)


def _has_example(obj: object) -> bool:
    doc = inspect.getdoc(obj) or ""
    return "Examples" in doc and ">>>" in doc


def _methods(cls: type) -> Iterator[tuple[str, object]]:
    """Public methods of the class: its own and those of the package's bases it inherits.

    Methods from other libraries' bases (scikit-learn's ``get_params``, ``score`` …) are
    theirs to document; properties are not methods.
    """
    resolved: set[str] = set()
    for base in cls.__mro__:
        ours = base is cls or base.__module__.split(".")[0] == "rgbd_rbf"
        for name, value in vars(base).items():
            if name.startswith("_") or name in resolved:
                continue
            resolved.add(name)  # the name resolves here, whoever defines it further down
            func = value.__func__ if isinstance(value, staticmethod | classmethod) else value
            if ours and inspect.isfunction(func):
                yield name, func


def _callables_without_examples() -> set[str]:
    missing: set[str] = set()
    seen: set[int] = set()
    for module in _public_modules():
        for name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
            if not callable(obj) or id(obj) in seen:
                continue  # data (presets, names), or already checked under another module
            seen.add(id(obj))
            where = f"{module.__name__}.{name}"
            if not _has_example(obj):
                missing.add(where)
            if inspect.isclass(obj):
                missing |= {f"{where}.{m}" for m, f in _methods(obj) if not _has_example(f)}
    return missing


def test_every_public_callable_has_an_example_or_is_a_known_gap():
    missing = _callables_without_examples()
    new = sorted(missing - KNOWN_GAPS)
    assert not new, f"public names without an Examples section (add one): {new}"
    fixed = sorted(KNOWN_GAPS - missing)
    assert not fixed, (
        f"these now have an example (or are gone): remove them from KNOWN_GAPS: {fixed}"
    )


def test_the_enumeration_finds_the_public_surface():
    from rgbd_rbf.segmentation import FrameBuffers, segment_points

    checked = {f"{m.__name__}.{n}" for m in _public_modules() for n in getattr(m, "__all__", ())}
    assert {"rgbd_rbf.segmentation.segment_points", "rgbd_rbf.geometry.backproject"} <= checked
    assert _has_example(segment_points) and dict(_methods(FrameBuffers)).keys() == {"segment"}
    from rgbd_rbf.classify import RBFSetClassifier

    methods = dict(_methods(RBFSetClassifier)).keys()  # inherited from the package's own bases
    assert {"fit", "decision_function", "predict_set", "predict"} <= methods
    assert "get_params" not in methods and "score" not in methods  # scikit-learn's
    assert not _has_example(lambda: None)  # a callable without a docstring is reported
