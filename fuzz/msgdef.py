"""The ``rosbags-msgdef`` target: rosbags turning an embedded definition into code.

Every generated source is checked: can a crafted bag make rosbags run code?
"""

from __future__ import annotations

import re
from typing import Any, cast

from .bags import _written_bags

# ------------------------------------------------------------- rosbags' definitions → code


class InjectedCode(BaseException):
    """rosbags was about to ``exec`` generated source that does more than define types."""


class ReboundName(Exception):
    """rosbags' generated source binds a name its own module uses (``T``, ``dataclass``...)."""


# the names rosbags' generated type module itself binds or uses (typesys/codegen.py)
_MODULE_NAMES = {"annotations", "dataclass", "TYPE_CHECKING", "T", "ClassVar", "np", "Typesdict",
                 "FIELDDEFS", "base"}  # fmt: skip


# what rosbags' generated type modules and (de)serializers call: every call in the code it
# generates for all its built-in ROS 1 Noetic and ROS 2 Humble types (collected by running it)
_CALLS = {
    "SerdeError", "append", "bytes", "byteswap", "check_sequence", "check_string", "cls",
    "decode", "deserialize_cdr_be", "deserialize_cdr_le", "deserialize_ros1", "encode",
    "frombuffer", "func", "get_msgdef", "len", "memoryview", "range", "view",
}  # fmt: skip
_PACK_CALL = re.compile(r"(un)?pack_[a-z0-9]+_(le|be)")


def _check_generated(code: str) -> None:
    """Raise :class:`InjectedCode` unless ``code`` only defines types and functions.

    Module level: imports, ``if TYPE_CHECKING:`` blocks, ``@dataclass`` classes without
    bases whose bodies are a docstring and annotated fields with constant values, plain
    function definitions, assignments of literals. Anywhere: only the calls rosbags' code
    generators write (``_CALLS``), and no name a bag could have smuggled in.
    """
    import ast

    try:
        tree = ast.parse(code)
    except SyntaxError as err:
        raise InjectedCode(f"generated source does not parse: {err}") from err
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name in _MODULE_NAMES:
            raise ReboundName(f"class {node.name} rebinds a name of the generated module")
        if isinstance(node, ast.ClassDef):
            decorators = [ast.unparse(d) for d in node.decorator_list]
            if node.bases or node.keywords or decorators != ["dataclass"]:
                raise InjectedCode(f"class {node.name}: bases/decorators {decorators}")
            for item in node.body:
                ok = isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name)
                ok = ok or (isinstance(item, ast.Expr) and isinstance(item.value, ast.Constant))
                if not ok:
                    raise InjectedCode(f"class {node.name} body: {ast.unparse(item)[:80]}")
        elif not isinstance(
            node, ast.Import | ast.ImportFrom | ast.If | ast.FunctionDef | ast.Assign
            | ast.AnnAssign | ast.Expr,
        ):  # fmt: skip
            raise InjectedCode(f"module statement {ast.unparse(node)[:80]}")
    for each in ast.walk(tree):
        if isinstance(each, ast.Call):
            func = each.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if name not in _CALLS and not _PACK_CALL.fullmatch(str(name)):
                raise InjectedCode(f"call of {ast.unparse(func)[:80]}")


class _RosbagsDefinition:
    """rosbags' path from an embedded message definition to ``exec``-ed Python, examined.

    Not a reader target: it calls rosbags' own functions as ``AnyReader.open`` does on a
    bag's definitions (``get_types_from_msg`` / ``get_types_from_idl``, then
    ``Typestore.register``, then each type's serializers), the payload being the definition
    text (first byte: ``ros2msg`` or ``ros2idl``). Every source rosbags ``exec``s is checked
    by :func:`_check_generated` first: code beyond type and function definitions
    (:class:`InjectedCode`) is always a crash. A TypesysError is rosbags refusing the text; any
    other error while rosbags generates code (a :class:`ReboundName` too) is a crash only if
    every type name passed ``io._bagfile``'s check, which refuses the others before rosbags
    sees them.
    """

    def __call__(self, data: bytes) -> None:
        """Examine one definition with rosbags' ``exec`` checked (restored afterwards)."""
        import builtins
        import importlib

        # patched from outside: untyped here (rosbags' modules, not ours)
        serde_utils: Any = importlib.import_module("rosbags.serde.utils")
        store: Any = importlib.import_module("rosbags.typesys.store")

        real_exec = builtins.exec

        def checked_exec(code: object, namespace: dict[str, object] | None = None) -> None:
            if isinstance(code, str):
                _check_generated(code)
            real_exec(code, namespace)  # type: ignore[arg-type]

        saved = {m: m.__dict__.get("exec") for m in (serde_utils, store)}
        for module in saved:
            module.exec = checked_exec
        try:
            self._examine(data)
        finally:
            for module, value in saved.items():
                if value is None:
                    del module.exec
                else:
                    module.exec = value

    def _examine(self, data: bytes) -> None:
        from rosbags.typesys import (
            Stores,
            TypesysError,
            get_types_from_idl,
            get_types_from_msg,
            get_typestore,
        )

        from rgbd_rbf.io._bagfile import _TYPE_NAME, _reader_errors, _referenced

        if not data:
            return
        try:
            text = data[1:].decode()
        except UnicodeDecodeError:
            return  # rosbags' storages hand it str: MCAP and sqlite3 decode first
        try:
            if data[0] & 1:
                typs = get_types_from_idl(text)
            else:
                typs = get_types_from_msg(text, "sensor_msgs/msg/Image")
        except TypesysError:
            return
        except RecursionError:
            return  # rosbags' recursive-descent parser on deeply nested text (a DoS, noted)
        names = set(typs)
        for _, (_, fields) in typs.items():
            names.update(_referenced(desc) for _, desc in fields)
        names.discard("")
        store = get_typestore(Stores.EMPTY)
        try:
            store.register(typs)
            for name in typs:
                store.get_msgdef(name)
        except (cast(type[Exception], TypesysError), *_reader_errors()):
            return  # what io._bagfile turns into FileFormatError around rosbags' calls
        except Exception:  # ReboundName too; InjectedCode (a BaseException) always escapes
            if all(_TYPE_NAME.fullmatch(n) for n in names):
                raise  # reachable through read_bag_frames despite the name check
            return


def _definition_seeds(extra: bool) -> list[bytes]:
    """Return the definitions rosbags' writer embeds in the seed bags (msg), and IDL ones."""
    import sqlite3
    from contextlib import closing

    seeds = []
    for folder in _written_bags("sqlite3", False)[:1] + _written_bags("sqlite3", False)[4:5]:
        (storage,) = folder.glob("*.db3")
        with closing(sqlite3.connect(storage)) as db:
            rows = db.execute("SELECT encoded_message_definition FROM message_definitions")
            seeds += [b"\x00" + text.encode() for (text,) in rows]
    idl = (
        "module builtin_interfaces { module msg { struct Time { int32 sec; uint32 nanosec; };"
        " }; };\nmodule std_msgs { module msg { struct Header {"
        " builtin_interfaces::msg::Time stamp; string frame_id; }; }; };\n"
        "module sensor_msgs { module msg { module Image_Constants { const uint8 BIG = 1; };"
        " struct Image { std_msgs::msg::Header header; uint32 height; uint32 width;"
        " string<8> encoding; sequence<uint8, 16> data; double k[9]; }; }; };"
    )
    seeds += [b"\x01" + idl.encode(), b"\x01struct T { long x; };"]
    return sorted(set(seeds))
