"""Opening a recording with rosbags and choosing its depth, colour and camera-info topics.

See :mod:`rgbd_rbf.io.bags` for the rules; :func:`bag_topics` is public there.
"""

from __future__ import annotations

import os
import re
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from .._runtime.limits import check_nesting, check_readable
from ..errors import FileFormatError, InputError, MissingExtraError
from ._compressed import COMPRESSED_IMAGE, compressed_kind
from ._db3 import folder_for_bare_db3
from ._rosmsg import CAMERA_INFO, COLOR_ENCODINGS, DEPTH_ENCODINGS, FLOAT32, IMAGE, STRING

__all__ = ["Bag", "BagTopics", "bag_topics", "find_topics", "image_kinds", "info_for"]

#: The largest ``metadata.yaml`` read (bytes): a recording of thousands of files and topics.
MAX_METADATA_BYTES = 16 << 20

# RealSense option topic, metres per 16-bit unit (librealsense ≥ 2.57 writes "Depth_Units")
_DEPTH_UNITS_SUFFIXES = ("Depth Units/value", "Depth_Units/value")


@dataclass(frozen=True)
class BagTopics:
    """The topics a recording's frames are read from.

    Attributes
    ----------
    depth : str
        ``sensor_msgs/Image`` depth topic.
    color : str or None
        ``sensor_msgs/Image`` colour topic (None: depth only).
    info : str or None
        ``sensor_msgs/CameraInfo`` of the depth camera (None: intrinsics passed by hand).
    depth_units : str or None
        RealSense ``Depth Units`` option topic, if the recording has one.

    Examples
    --------
    >>> BagTopics("/camera/depth/image_raw", None, None).color is None
    True
    """

    depth: str
    color: str | None
    info: str | None
    depth_units: str | None = None


def _rosbags() -> Any:
    try:
        import rosbags.highlevel
        import rosbags.typesys
    except ImportError as err:
        raise MissingExtraError("reading ROS bags", "bags") from err
    return rosbags


def _bag_paths(path: Path) -> list[Path]:
    """Return what ``AnyReader`` opens: a ROS 1 ``.bag`` file or a ROS 2 bag folder."""
    if (
        path.is_file()
        and path.suffix in (".mcap", ".db3")
        and (path.parent / "metadata.yaml").is_file()
    ):
        path = path.parent  # a ROS 2 storage file: open its bag folder
    if path.is_file() and path.suffix in (".bag", ".db3"):
        return [path]  # a bare .db3 (librealsense) is given a folder by Bag
    if path.is_dir() and os.path.lexists(path / "metadata.yaml"):
        _check_bag_folder(path)
        return [path]
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    check_readable(path, what="a ROS bag")  # a named pipe, a device: refused by what it is
    raise FileFormatError(
        path,
        "expected a ROS 1 bag (a '.bag' file), a ROS 2 bag (a folder with metadata.yaml and "
        ".db3/.mcap storage) or a RealSense recording (.bag, or .db3 from librealsense ≥ 2.57)",
    )


def _check_bag_folder(folder: Path) -> None:
    """Refuse a ROS 2 bag folder holding anything but regular files and folders.

    rosbags opens ``metadata.yaml`` and the storage files it names: a named pipe among them
    would be waited on forever, a device read without end. ``metadata.yaml`` is bounded in
    size and nesting.
    """
    for entry in sorted(os.scandir(folder), key=lambda e: e.name):
        if not entry.is_dir():
            check_readable(entry.path, what="a file of a ROS bag")
    metadata = check_readable(
        folder / "metadata.yaml", what="a bag's metadata.yaml", max_bytes=MAX_METADATA_BYTES
    )
    # ruamel's parser recurses once per level: a deep document is a RecursionError
    check_nesting(metadata.read_text(encoding="utf-8", errors="replace"), metadata, "YAML")


class Bag:
    """An open recording: its topics by message type, and first/all messages of a topic."""

    def __init__(self, path: Path) -> None:
        rb = _rosbags()
        self.path = path
        paths = _bag_paths(path)
        self._folder = None
        if paths[0].suffix == ".db3":  # no metadata.yaml beside it
            self._folder = folder_for_bare_db3(paths[0])
            paths = [Path(self._folder.name)]
        store = (
            rb.typesys.Stores.ROS1_NOETIC
            if paths[0].suffix == ".bag"
            else rb.typesys.Stores.ROS2_HUMBLE
        )
        # TypesysError: rosbags' message-definition grammars, called by _check_type_names
        self.errors = (rb.highlevel.AnyReaderError, rb.typesys.TypesysError, *_reader_errors())
        try:
            self.reader = rb.highlevel.AnyReader(
                paths, default_typestore=rb.typesys.get_typestore(store)
            )
            for reader in self.reader.readers:
                _check_type_names(type(reader)(reader.path), path)
            self.reader.open()
            _check_decoded_types(self.reader.typestore.fielddefs, path)
        except self.errors as err:
            self._remove_folder()  # a damaged bare .db3 must not leave its folder behind
            raise FileFormatError(path, f"cannot be read as a ROS bag: {_why(err)}") from err
        except FileFormatError:  # a type name refused by _check_type_names
            self._remove_folder()
            raise

    def _remove_folder(self) -> None:
        if self._folder is not None:
            self._folder.cleanup()
            self._folder = None

    def close(self) -> None:
        self.reader.close()
        self._remove_folder()

    def topics_of(self, msgtype: str) -> list[str]:
        return sorted(t for t, info in self.reader.topics.items() if info.msgtype == msgtype)

    def messages(self, topics: list[str]) -> Iterator[tuple[str, int, Any]]:
        """Yield ``(topic, bag time ns, message)`` of ``topics`` in bag-time order."""
        conns = [c for c in self.reader.connections if c.topic in topics]
        try:
            for conn, t_ns, raw in self.reader.messages(connections=conns):
                if conn.topic not in topics:
                    # a damaged ROS 1 index can hand back another connection's record (the
                    # bag fuzz target: a CameraInfo read where an Image was asked for)
                    raise FileFormatError(
                        self.path,
                        f"damaged index: a message of {conn.topic!r} where {topics} were read",
                    )
                if not isinstance(raw, bytes | bytearray | memoryview):
                    # a damaged sqlite3 record can hold TEXT where the message BLOB should be;
                    # rosbags would fail on it with a TypeError (the bag-db3 fuzz target)
                    raise FileFormatError(
                        self.path, f"damaged message: {conn.topic!r} data is not bytes"
                    )
                yield conn.topic, int(t_ns), self.reader.deserialize(raw, conn.msgtype)
        except self.errors as err:
            raise FileFormatError(self.path, f"damaged message: {_why(err)}") from err

    def first(self, topic: str) -> Any:
        for _, _, msg in self.messages([topic]):
            return msg
        raise FileFormatError(self.path, f"topic {topic!r} holds no message")


def _reader_errors() -> tuple[type[BaseException], ...]:
    """Return what rosbags raises on a damaged recording (caught only around its calls).

    Its documented errors are ``AnyReaderError`` and the storages' ``ReaderError``; its ROS 1
    reader also checks the format's invariants with ``assert`` (rosbag1/reader.py: the index
    data header, a message's time against its index entry: found by the ``bag`` fuzz target)
    and looks connection ids up unchecked (``KeyError``); it and its deserializers unpack
    short or bad buffers unchecked (``struct.error``, ``ValueError``: index data past the
    end of the file, found by atheris). It turns the message types a bag declares into
    Python source and ``exec``s it (``Typestore.register``): a type whose package starts with
    a digit (``9ensor_msgs/Image``, which its grammar accepts) gives a ``SyntaxError`` (found
    by atheris). Its ROS 2 sqlite3 storage turns apsw's errors into ``ReaderError`` when it
    opens a file but lets them through while it reads the messages (``apsw.CorruptError``
    on a damaged page: the ``bag-db3`` fuzz target); ``apsw.Error`` is the base of apsw's
    errors. Its MCAP storage reads a record's length from the file and then that many bytes,
    unchecked: a huge length gives ``MemoryError`` or ``OverflowError`` from ``read``
    (the ``bag-mcap`` fuzz target); it parses a channel's QoS metadata as YAML and indexes the
    result without checking its shape (``TypeError`` when it is a list of strings: the same
    target). Only rosbags' calls are inside these ``try`` blocks, so none of these can hide
    an error of rgbd-rbf's own decoding.
    """
    import apsw  # rosbags' sqlite3 driver, installed with it
    from rosbags.rosbag1 import ReaderError as Reader1Error
    from rosbags.rosbag2 import ReaderError as Reader2Error

    return (
        Reader1Error, Reader2Error, KeyError, ValueError, AssertionError, SyntaxError,
        struct.error, apsw.Error, MemoryError, OverflowError, TypeError,
    )  # fmt: skip


# A message type name rosbags may turn into Python: ``package(/subfolder)*/Name``, identifiers of
# ASCII letters, digits and underscores, packages starting with a lower-case letter. rosbags
# writes each type it registers into generated Python source as a bare identifier
# (``class {pkg}__msg__{Name}:``) and into string literals, then ``exec``s it: its grammars
# keep quotes and brackets out, but they accept a digit-led package (a SyntaxError) and an IDL
# struct outside any module, whose bare name can rebind the generated module's own names
# (``struct T`` → AttributeError, ``struct dataclass`` → every later class replaced).
_TYPE_NAME = re.compile(r"[a-z][a-z0-9_]*(?:/[A-Za-z][A-Za-z0-9_]*)*/[A-Za-z][A-Za-z0-9_]*")
_IDL_SEPARATOR = "=" * 80 + "\n"


def _check_type_names(reader: Any, path: Path) -> None:
    """Refuse a recording declaring a message type rosbags should not generate code for.

    ``reader`` is an unopened rosbags ROS 1 or ROS 2 reader of the recording (a fresh one:
    the bag's own reader is opened after this check). Every connection's type, and every
    type its embedded definition declares or refers to, must match :data:`_TYPE_NAME`,
    checked on rosbags' own parse of the definitions before any of them is registered.
    """
    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.typesys import get_types_from_idl, get_types_from_msg

    with reader:
        connections = list(reader.connections)
    uses: dict[str, set[str]] = {}  # every type the definitions declare -> the types it uses
    for conn in connections:
        names = {conn.msgtype}
        typs: dict[str, Any] = {}
        if conn.msgdef.format == MessageDefinitionFormat.MSG:
            typs = get_types_from_msg(conn.msgdef.data, conn.msgtype)
        elif conn.msgdef.format == MessageDefinitionFormat.IDL:
            data = conn.msgdef.data  # one IDL, or several after "IDL: <name>" lines, as rosbags
            texts = [data]
            if data.startswith(_IDL_SEPARATOR + "IDL: "):
                texts = [part.partition("\n")[2] for part in data.split(_IDL_SEPARATOR)[1:]]
            for text in texts:
                typs.update(get_types_from_idl(text))
        for name, (_, fields) in typs.items():
            names.add(name)
            names.update(_referenced(desc) for _, desc in fields)
            uses.setdefault(name, set()).update(_referenced(desc) for _, desc in fields)
        names.discard("")
        if bad := sorted(n for n in names if not _TYPE_NAME.fullmatch(n)):
            raise FileFormatError(
                path, f"declares message type {bad[0]!r}, not a ROS type name (package/Name)"
            )
    if cycle := _cycle(uses):
        # a ROS message cannot contain itself; rosbags' type hashing would recurse forever
        raise FileFormatError(path, f"its message types contain themselves: {' -> '.join(cycle)}")


def _cycle(uses: dict[str, set[str]]) -> list[str]:
    """Return a cycle of the type graph (``[A, B, A]``: A uses B uses A), or [] when none.

    The standard library's `graphlib` finds it; the cycle is turned to read in the direction
    of use and to start at its smallest name, so that the message is the same every time.

    Examples
    --------
    >>> _cycle({"a/A": {"a/B"}, "a/B": {"a/A"}}), _cycle({"a/A": {"a/B", ""}, "a/B": set()})
    (['a/A', 'a/B', 'a/A'], [])
    """
    import graphlib

    graph = {name: {u for u in used if u} for name, used in uses.items()}
    try:
        graphlib.TopologicalSorter(graph).prepare()
    except graphlib.CycleError as err:
        found = list(reversed(err.args[1][:-1]))  # graphlib lists each node's predecessor first
        start = found.index(min(found))
        ring = found[start:] + found[:start]
        return [*ring, ring[0]]
    return []


# the message types rgbd-rbf reads fields of (io.bags, io.tf, io._registration, io._cloud2)
_DECODED = (
    IMAGE, COMPRESSED_IMAGE, CAMERA_INFO, FLOAT32, STRING, "sensor_msgs/msg/PointCloud2",
    "tf2_msgs/msg/TFMessage", "geometry_msgs/msg/Transform",
)  # fmt: skip


def _check_decoded_types(fielddefs: dict[str, Any], path: Path) -> None:
    """Refuse a bag whose own definition of a type rgbd-rbf decodes lacks one of ROS's fields.

    A bag's embedded definitions decide the fields rosbags gives its messages: a
    ``sensor_msgs/msg/CameraInfo`` defined without ``width`` (the ``bag-db3`` fuzz target)
    would otherwise fail in our decoding with an AttributeError. Each type we read, and every
    type its fields use, must have ROS 2 Humble's fields with the same names (or the name in
    capitals: ROS 1 spells CameraInfo's matrices ``K``, ``D``...) and types; extra fields, as
    ROS 1's ``Header.seq``, are allowed.
    """
    from rosbags.typesys import Stores, get_typestore

    reference = get_typestore(Stores.ROS2_HUMBLE).fielddefs
    todo, seen = list(_DECODED), set()
    while todo:
        name = todo.pop()
        if name in seen or name not in fielddefs or name not in reference:
            continue
        seen.add(name)
        have = dict(fielddefs[name][1])
        for field, desc in reference[name][1]:
            if desc not in (have.get(field), have.get(field.upper())):
                raise FileFormatError(
                    path, f"its definition of {name} differs from ROS's (field {field!r})"
                )
            todo.append(_referenced(desc))


def _referenced(desc: Any) -> str:
    """Return the message type a field refers to ('' for a base type)."""
    from rosbags.interfaces import Nodetype

    while desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        desc = desc[1][0]
    return str(desc[1]) if desc[0] == Nodetype.NAME else ""


def _why(err: BaseException) -> str:
    """Return the error's text, or its type when it has none (``assert``, ``MemoryError``)."""
    return str(err) or type(err).__name__


# ------------------------------------------------------------------------------ topic choice


def _choose(kind: str, given: str | None, candidates: list[str], option: str, path: Path) -> str:
    """Return the given topic (checked) or the only candidate; else raise listing them."""
    if given is not None:
        if given not in candidates:
            raise InputError(
                f"{path}: {option}={given!r} is not a {kind} topic of this bag; "
                f"{kind} topics: {candidates or 'none'}"
            )
        return given
    if len(candidates) == 1:
        return candidates[0]
    if not candidates:
        raise InputError(f"{path}: the bag has no {kind} topic")
    raise InputError(
        f"{path}: several {kind} topics, pass one with {option}=: {', '.join(candidates)}"
    )


def image_kinds(bag: Bag) -> tuple[list[str], list[str]]:
    """Image topics (raw and compressed) split by their first message: (depth, colour)."""
    depth, color = [], []
    for topic in bag.topics_of(IMAGE):
        encoding = bag.first(topic).encoding
        if encoding in DEPTH_ENCODINGS:
            depth.append(topic)
        elif encoding in COLOR_ENCODINGS:
            color.append(topic)
    for topic in bag.topics_of(COMPRESSED_IMAGE):
        kind = compressed_kind(bag.first(topic).format)
        (depth if kind == "depth" else color if kind == "color" else []).append(topic)
    return sorted(depth), sorted(color)


def _common_prefix(a: str, b: str) -> int:
    """Count the leading topic-name components ``a`` and ``b`` share."""
    n = 0
    for x, y in zip(a.split("/"), b.split("/"), strict=False):
        if x != y:
            break
        n += 1
    return n


def info_for(depth: str, infos: list[str], path: Path) -> str:
    """Return the camera-info topic sharing the longest prefix with the depth topic."""
    if not infos:
        raise InputError(
            f"{path}: the bag has no sensor_msgs/CameraInfo topic; pass intrinsics= (a "
            "CameraIntrinsics) or info_topic="
        )
    best = max(_common_prefix(depth, t) for t in infos)
    chosen = [t for t in infos if _common_prefix(depth, t) == best]
    return _choose("camera-info", None, chosen, "info_topic", path)


def _depth_units_topic(bag: Bag, depth: str) -> str | None:
    options = bag.topics_of(FLOAT32) + bag.topics_of(STRING)
    units = [t for t in options if t.endswith(_DEPTH_UNITS_SUFFIXES)]
    if not units:
        return None
    best = max(_common_prefix(depth, t) for t in units)
    return next(t for t in units if _common_prefix(depth, t) == best)


def find_topics(
    bag: Bag,
    depth_topic: str | None,
    color_topic: str | Literal[False] | None,
    info_topic: str | Literal[False] | None,
) -> BagTopics:
    depths, colors = image_kinds(bag)
    if depth_topic is not None and depth_topic in colors:
        depths = [*depths, depth_topic]  # let the decoder name the wrong encoding
    depth = _choose("depth image", depth_topic, depths, "depth_topic", bag.path)
    color = None
    if color_topic is not False:
        color = _choose("colour image", color_topic, colors, "color_topic", bag.path)
    infos = bag.topics_of(CAMERA_INFO)
    info = None
    if info_topic is not False:
        info = (
            _choose("camera-info", info_topic, infos, "info_topic", bag.path)
            if info_topic is not None
            else info_for(depth, infos, bag.path)
        )
    return BagTopics(depth, color, info, _depth_units_topic(bag, depth))


def bag_topics(
    path: str | os.PathLike[str],
    *,
    depth_topic: str | None = None,
    color_topic: str | Literal[False] | None = None,
    info_topic: str | Literal[False] | None = None,
) -> BagTopics:
    """Find (or check) the depth, colour and camera-info topics of a recording.

    Parameters
    ----------
    path : str or path-like
        ROS 1 ``.bag`` file (RealSense recordings too) or ROS 2 bag folder.
    depth_topic, color_topic, info_topic : str, False or None
        A topic name, None to find it, or False (colour, info) for none.

    Returns
    -------
    BagTopics

    Raises
    ------
    InputError
        A topic is missing, ambiguous (the message lists the candidates) or not of its kind.
    FileFormatError
        The file is not a readable bag.

    Examples
    --------
    >>> bag_topics("missing.bag")
    Traceback (most recent call last):
    ...
    FileNotFoundError: [Errno 2] No such file or directory: 'missing.bag'
    """
    bag = Bag(Path(path))
    try:
        return find_topics(bag, depth_topic, color_topic, info_topic)
    finally:
        bag.close()
