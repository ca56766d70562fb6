"""Fuzz targets of the bag readers: ROS 1 ``.bag``, ROS 2 MCAP folders, bare ``.db3``.

Also what makes their runs fast: rosbags' pure code generation memoized.
"""

from __future__ import annotations

import io
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ._common import REPO, TEST_DATA, _scratch, allowed_errors, test_helper

# --------------------------------------------------------------------------- bags

_SAMPLE_DESK = REPO / "src/rgbd_rbf/datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"


class _Bag:
    """A whole ROS 1 ``.bag`` file (RealSense recordings before librealsense 2.57 too)."""

    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.bag"

    def __call__(self, data: bytes) -> None:
        self.path.write_bytes(data)
        _read_all_frames(self.path)


def _read_all_frames(path: Path) -> None:
    """Read every frame of a recording, checking each; only documented errors pass."""
    from rgbd_rbf.io import read_bag_frames

    try:
        for stamp, frame in read_bag_frames(path):
            assert isinstance(stamp, float)
            assert frame.depth is not None
            assert frame.depth.dtype == np.float32 and frame.depth.ndim == 2
            if frame.color is not None:
                assert frame.color.dtype == np.uint8
                assert frame.color.shape == (*frame.depth.shape, 3)
    except allowed_errors():
        return


class _BagMcap:
    """A ROS 2 bag folder: the payload (after a first byte) is its ``.mcap`` storage file.

    The first byte picks the folder's ``metadata.yaml`` among those of the seeds (one per
    topic layout: the metadata lists the topics and their types, the storage file holds the
    schemas and messages), so that a mutated storage file is read against real metadata.
    """

    def __init__(self) -> None:
        self.folder = _scratch()
        self.layouts = _MCAP_LAYOUTS or _mcap_layouts()

    def __call__(self, data: bytes) -> None:
        if not data:
            return
        (self.folder / "metadata.yaml").write_text(self.layouts[data[0] % len(self.layouts)])
        (self.folder / "fuzz.mcap").write_bytes(data[1:])
        _read_all_frames(self.folder)


class _BagDb3:
    """A bare rosbag2 sqlite3 ``.db3`` file, as librealsense ≥ 2.57 records them.

    ``io._db3`` builds the bag's metadata from the file's own tables, so both the metadata
    path and rosbags' sqlite3 storage (messages, the ``message_definitions`` table) are fuzzed.
    """

    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.db3"

    def __call__(self, data: bytes) -> None:
        self.path.write_bytes(data)
        _read_all_frames(self.path)


def _bag_frames(numbers: tuple[int, ...]) -> list[Any]:
    """18 × 24 crops of the shipped sample's real desk_1 frames, as the test bag writer wants."""
    from PIL import Image

    RawFrame = test_helper("_bag_writer").RawFrame

    crop = (slice(200, 218), slice(300, 324))  # the desk top and an object edge: real depth
    frames = []
    for i, n in enumerate(numbers):
        with Image.open(_SAMPLE_DESK / f"desk_1_{n}_depth.png") as image:
            depth = np.asarray(image).astype(np.uint16)[crop]
        with Image.open(_SAMPLE_DESK / f"desk_1_{n}.png") as image:
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)[crop]
        frames.append(RawFrame(1_000_000_000 + i * 33_333_333, depth.copy(), rgb.copy()))
    return frames


# the recordings each storage's seeds are written as (tests/_bag_writer.write_bag options)
_ROS1_VARIANTS: list[dict[str, object]] = [
    {},
    {"topics": "realsense", "depth_units": 0.001},
    {"color_encoding": "bgr8", "depth_encoding": "32FC1"},
    {"color_offset_ns": 5_000_000},
]
_ROS2_VARIANTS: list[dict[str, object]] = [
    *_ROS1_VARIANTS,
    {"compressed": "png"},
    {"compressed": "jpeg", "topics": "realsense", "depth_units": 0.0001},
    {"color_frame_id": "color"},  # not registered, no extrinsics: refused
]


def _written_bags(storage: str, extra: bool) -> list[Path]:
    """Small bags of real frames written by rosbags' own writer, one per variant."""
    writer = test_helper("_bag_writer")
    REALSENSE_TOPICS, ROS_TOPICS, write_bag = (
        writer.REALSENSE_TOPICS,
        writer.ROS_TOPICS,
        writer.write_bag,
    )

    frames = _bag_frames((25, 29, 61, 65) if extra else (25, 29))
    variants = _ROS1_VARIANTS if storage == "ros1" else _ROS2_VARIANTS
    folder = _scratch()
    paths = []
    for i, options in enumerate(variants):
        options = dict(options)
        options["topics"] = REALSENSE_TOPICS if options.get("topics") else ROS_TOPICS
        name = f"seed{i}.bag" if storage == "ros1" else f"seed{i}"
        paths.append(write_bag(folder / name, frames, storage=storage, **options))
    return paths


def _bag_seeds(extra: bool) -> list[bytes]:
    """Small ROS 1 bags of real frames: ROS and RealSense topic layouts, every encoding."""
    return [path.read_bytes() for path in _written_bags("ros1", extra)]


def _mcap_files(extra: bool) -> list[tuple[str, bytes]]:
    """(metadata.yaml text, .mcap bytes) of each written ROS 2 MCAP seed bag."""
    out = []
    for folder in _written_bags("mcap", extra):
        (storage,) = folder.glob("*.mcap")
        meta = (folder / "metadata.yaml").read_text()
        # the storage file is renamed fuzz.mcap in the fuzzing folder
        out.append((meta.replace(storage.name, "fuzz.mcap"), storage.read_bytes()))
    return out


# the distinct metadata.yaml texts of the MCAP seeds, in the order seeds are built (the short
# seeds first, then the long runs' 4-frame ones): shared by the target and its seeds
_MCAP_LAYOUTS: list[str] = []


def _mcap_layouts() -> list[str]:
    for extra in (False, True):
        for meta, _ in _mcap_files(extra):
            if meta not in _MCAP_LAYOUTS:
                _MCAP_LAYOUTS.append(meta)
    return _MCAP_LAYOUTS


def _mcap_seeds(extra: bool) -> list[bytes]:
    layouts = _mcap_layouts()
    return [bytes([layouts.index(meta)]) + raw for meta, raw in _mcap_files(extra)]


def _db3_seeds(extra: bool) -> list[bytes]:
    """Return the written sqlite3 seed bags' ``.db3`` files and the cut-down librealsense file."""
    seeds = []
    for folder in _written_bags("sqlite3", extra):
        (storage,) = folder.glob("*.db3")
        seeds.append(_compact_db3(storage))
    seeds.append(_compact_db3(_small_realsense_db3()))
    return seeds


def _compact_db3(path: Path) -> bytes:
    """Rewrite the database with 512-byte pages (sqlite's smallest, for small inputs)."""
    import sqlite3
    from contextlib import closing

    with closing(sqlite3.connect(path)) as db:
        db.execute("PRAGMA page_size = 512")
        db.execute("VACUUM")
    return path.read_bytes()


_REALSENSE_DB3 = TEST_DATA / "realsense" / "desk_rs.db3"
_RS_CROP = (slice(100, 118), slice(150, 174))  # rows, columns of the 240 × 320 recording


def _small_realsense_db3() -> Path:
    """``tests/data/realsense/desk_rs.db3`` (written by librealsense) with one 18 × 24 frame.

    Every topic keeps its first message; the two compressed images are cropped (PNG again,
    the depth's 12-byte compressedDepth header kept) and both CameraInfos say the crop's size
    and principal point, so the file still reads as a registered-by-extrinsics recording.
    """
    import sqlite3
    from contextlib import closing

    from PIL import Image
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    path = _scratch() / "rs.db3"
    shutil.copy(_REALSENSE_DB3, path)
    rows, cols = _RS_CROP
    with closing(sqlite3.connect(path)) as db:
        db.execute("DELETE FROM messages WHERE id NOT IN "
                   "(SELECT MIN(id) FROM messages GROUP BY topic_id)")  # fmt: skip
        kinds = dict(db.execute("SELECT id, type FROM topics"))
        for mid, tid, raw in list(db.execute("SELECT id, topic_id, data FROM messages")):
            msg: Any = store.deserialize_cdr(raw, kinds[tid])
            if kinds[tid] == "sensor_msgs/msg/CompressedImage":
                blob = msg.data.tobytes()
                head = blob[: blob.index(b"\x89PNG")]
                with Image.open(io.BytesIO(blob[len(head) :])) as image:
                    image.load()
                    crop = image.crop((cols.start, rows.start, cols.stop, rows.stop))
                buf = io.BytesIO()
                crop.save(buf, format="PNG")
                msg.data = np.frombuffer(head + buf.getvalue(), dtype=np.uint8)
            elif kinds[tid] == "sensor_msgs/msg/CameraInfo":
                msg.height, msg.width = rows.stop - rows.start, cols.stop - cols.start
                msg.k, msg.p = msg.k.copy(), msg.p.copy()
                msg.k[2] -= cols.start
                msg.k[5] -= rows.start
                msg.p[2] -= cols.start
                msg.p[6] -= rows.start
            else:
                continue
            data = bytes(store.serialize_cdr(msg, kinds[tid]))
            db.execute("UPDATE messages SET data = ? WHERE id = ?", (data, mid))
        db.commit()
    return path


def speed_up_rosbags() -> None:
    """Memoize rosbags' pure code-generation steps, for the ``bag*`` fuzz targets only.

    Profiled uninstrumented, a seed bag took ~68 ms to read, 85 % of it in rosbags parsing
    the message definitions a bag embeds (its PEG parser) and generating, ``compile``-ing and
    ``exec``-ing Python source for the types and their (de)serializers — anew for every bag,
    as each reader gets a fresh type store. For the same text these give the same result, so
    the harness caches them: ``get_types_from_msg`` / ``get_types_from_idl`` by their
    arguments (successes only: a failing text is parsed again every time), and the ``exec``
    of generated source by the source text (the names it defined are copied into the new
    module). A mutated definition is a new text and takes the real path. Seeds read ~7×
    faster, mutated inputs ~6×. ROS 2 bags: rosbags reads ``metadata.yaml`` with ruamel's
    pure-Python YAML parser (~30 ms, most of an MCAP input's time); its ``load`` is memoized
    by the text too (a deep copy is returned each time).
    """
    import builtins
    import copy
    import functools
    import importlib

    # patched from outside: untyped here (they are rosbags' modules, not ours)
    anyreader: Any = importlib.import_module("rosbags.highlevel.anyreader")
    bag2_reader: Any = importlib.import_module("rosbags.rosbag2.reader")
    serde_utils: Any = importlib.import_module("rosbags.serde.utils")
    typesys: Any = importlib.import_module("rosbags.typesys")
    store: Any = importlib.import_module("rosbags.typesys.store")

    if getattr(store, "exec", None) is not None:
        return  # installed already
    real_exec = builtins.exec
    cache: dict[str, dict[str, object]] = {}

    def cached_exec(code: object, namespace: dict[str, object] | None = None) -> None:
        if not isinstance(code, str) or namespace is None:
            real_exec(code, namespace)  # type: ignore[arg-type]
            return
        defined = cache.get(code)
        if defined is None:
            before = set(namespace)
            real_exec(code, namespace)
            defined = {k: v for k, v in namespace.items() if k not in before}
            if len(cache) >= 4096:
                cache.clear()
            cache[code] = defined
        else:
            namespace.update(defined)

    class CachedYAML:
        """rosbags' ``YAML(typ="safe")`` whose ``load`` is memoized by the text (deep copies)."""

        def __init__(self, **options: object) -> None:
            self.options = options

        def load(self, text: str) -> object:
            key = (text, tuple(sorted(self.options.items())))
            if key not in yaml_cache:
                if len(yaml_cache) >= 4096:
                    yaml_cache.clear()
                yaml_cache[key] = real_yaml(**self.options).load(text)
            return copy.deepcopy(yaml_cache[key])

    real_yaml = bag2_reader.YAML
    yaml_cache: dict[tuple[str, tuple[tuple[str, object], ...]], object] = {}
    bag2_reader.YAML = CachedYAML
    serde_utils.exec = cached_exec
    store.exec = cached_exec
    # the names AnyReader calls, and rosbags.typesys' own (io._bagfile checks the type names
    # on rosbags' parse of the definitions before AnyReader parses them again)
    from_msg = functools.lru_cache(4096)(anyreader.get_types_from_msg)
    from_idl = functools.lru_cache(4096)(anyreader.get_types_from_idl)
    anyreader.get_types_from_msg = typesys.get_types_from_msg = from_msg
    anyreader.get_types_from_idl = typesys.get_types_from_idl = from_idl
