"""What the ``bag``, ``bag-mcap`` and ``bag-db3`` fuzz targets found, each as a regression test.

Every damaged recording must give one ``FileFormatError`` naming the file, whichever of
rosbags' storages (ROS 1, MCAP, sqlite3) or rgbd-rbf's bare-``.db3`` metadata reads it. The
inputs are small bags of real frames (18 × 24 crops of the shipped UW desk_1 sample) written by
rosbags' own writer and then damaged the way the fuzzer did.
"""

from __future__ import annotations

import re
import sqlite3
import struct
from contextlib import closing
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from _bag_writer import RawFrame, write_bag
from rgbd_rbf.errors import FileFormatError
from rgbd_rbf.io import read_bag_frames

SAMPLE_DESK = (
    Path(__file__).resolve().parents[2]
    / "src/rgbd_rbf/datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"
)
CRASHERS = Path(__file__).resolve().parent / "crashers"


def _frames() -> list[RawFrame]:
    from PIL import Image

    out = []
    for i, n in enumerate((25, 29)):
        with Image.open(SAMPLE_DESK / f"desk_1_{n}_depth.png") as image:
            depth = np.asarray(image).astype(np.uint16)[200:218, 300:324].copy()
        with Image.open(SAMPLE_DESK / f"desk_1_{n}.png") as image:
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)[200:218, 300:324].copy()
        out.append(RawFrame(1_000_000_000 + i * 33_333_333, depth, rgb))
    return out


def _bare_db3(tmp_path: Path) -> Path:
    """A rosbag2 sqlite3 storage file alone, as librealsense writes them (no metadata.yaml)."""
    folder = write_bag(tmp_path / "bag", _frames(), storage="sqlite3")
    (storage,) = folder.glob("*.db3")
    bare = tmp_path / "recording.db3"
    storage.rename(bare)
    return bare


def test_written_bags_read(tmp_path):
    """The undamaged inputs of the tests below read: the errors come from the damage."""
    assert len(list(read_bag_frames(_bare_db3(tmp_path)))) == 2
    folder = write_bag(tmp_path / "m", _frames(), storage="mcap")
    assert len(list(read_bag_frames(folder))) == 2


def test_db3_topic_name_not_utf8(tmp_path):
    """Ours: io._db3 let a UnicodeDecodeError of Python's sqlite3 out (the fuzzer's input).

    The input's schema is damaged and sqlite's error message quotes raw bytes: Python ≥ 3.11
    fails to decode that message (UnicodeDecodeError), Python 3.10 raises a DatabaseError
    with an empty message; both are one FileFormatError naming the file and saying why.
    """
    path = tmp_path / "recording.db3"
    path.write_bytes((CRASHERS / "bag-db3" / "db3-topic-name-not-utf8").read_bytes())
    why = r"(text that is not UTF-8: b'malformed database schema|DatabaseError without a message)"
    with pytest.raises(FileFormatError, match=rf"recording\.db3: cannot be read as a rosbag2 "
                       rf"sqlite3 file: {why}"):  # fmt: skip
        list(read_bag_frames(path))


def test_db3_text_not_utf8_in_a_written_bag(tmp_path):
    """The same damage made by hand: sqlite3 reports this one as a DatabaseError."""
    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        db.execute("UPDATE topics SET name = CAST(X'2f8380' AS TEXT) WHERE id = 1")
        db.commit()
    with pytest.raises(FileFormatError, match=r"recording\.db3: .*decode to UTF-8 column 'name'"):
        list(read_bag_frames(path))


def test_db3_damaged_page_while_reading_messages(tmp_path):
    """rosbags' sqlite3 storage: apsw's CorruptError escaped from ``messages()`` (not opening)."""
    path = tmp_path / "recording.db3"
    path.write_bytes((CRASHERS / "bag-db3" / "rosbags-apsw-corrupt-page").read_bytes())
    with pytest.raises(FileFormatError, match=r"recording\.db3.*damaged message: database disk"):
        list(read_bag_frames(path))


@pytest.mark.parametrize(
    ("length", "why"), [(2**62, "MemoryError"), (2**64 - 1, "cannot fit 'int'|too large")]
)
def test_mcap_record_length_beyond_memory(tmp_path, length, why):
    """rosbags' MCAP storage reads a record length from the file, then that many bytes."""
    folder = write_bag(tmp_path / "m", _frames(), storage="mcap")
    (storage,) = folder.glob("*.mcap")
    raw = bytearray(storage.read_bytes())
    assert raw[8] == 0x01  # the Header record after the magic: opcode, then uint64 length
    raw[9:17] = struct.pack("<Q", length)
    storage.write_bytes(bytes(raw))
    with pytest.raises(FileFormatError, match=rf"m: cannot be read as a ROS bag: .*({why})"):
        list(read_bag_frames(folder))


def test_damaged_bare_db3_leaves_no_folder(tmp_path):
    """Ours: when rosbags refused a bare .db3, the folder made for its metadata was left to the
    garbage collector (a ResourceWarning, an error in the smoke test, which found it).
    """
    import gc
    import warnings

    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        db.execute("UPDATE topics SET serialization_format = 'ros1'")  # rosbags: not cdr
        db.commit()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(FileFormatError, match=r"recording\.db3: cannot be read as a ROS bag"):
            list(read_bag_frames(path))
        gc.collect()
    assert [w for w in caught if issubclass(w.category, ResourceWarning)] == []


def test_db3_message_data_stored_as_text(tmp_path):
    """rosbags hands a message column holding TEXT to its CDR decoder (``bytes(str)``:
    TypeError); io._bagfile checks the type first. Made by hand like the fuzzer's input."""
    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        db.execute("UPDATE messages SET data = CAST(data AS TEXT) WHERE topic_id = 1")
        db.commit()
    with pytest.raises(FileFormatError, match=r"recording\.db3: damaged message: .* is not bytes"):
        list(read_bag_frames(path))


def _with_definition(tmp_path: Path, encoding: str, text: str) -> Path:
    """A bare .db3 whose ``sensor_msgs/msg/Image`` definition is replaced by ``text``."""
    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        db.execute(
            "UPDATE message_definitions SET encoding = ?, encoded_message_definition = ? "
            "WHERE topic_type = 'sensor_msgs/msg/Image'",
            (encoding, text),
        )
        assert db.total_changes == 1
        db.commit()
    return path


@pytest.mark.parametrize(
    ("encoding", "text", "name"),
    [
        # a top-level IDL struct named like the generated module's own names: rosbags' exec of
        # its generated source raised AttributeError ('T' has no attribute 'BASE') ...
        ("ros2idl", "struct T { long x; };", "T"),
        # ... or silently replaced the dataclass decorator of every later class
        ("ros2idl", "struct dataclass { long x; };\nstruct B { long y; };", "B"),
        # a digit-led package, which rosbags' msg grammar accepts: SyntaxError in its exec
        ("ros2msg", "uint8 x\n" + "=" * 80 + "\nMSG: 9pkg/Thing\nuint8 y\n", "9pkg/msg/Thing"),
    ],
)
def test_crafted_type_names_refused_before_rosbags_generates_code(tmp_path, encoding, text, name):
    path = _with_definition(tmp_path, encoding, text)
    with pytest.raises(
        FileFormatError, match=rf"recording\.db3: declares message type '{name}', not a ROS type"
    ):
        list(read_bag_frames(path))


def test_nothing_generated_for_a_refused_name(tmp_path, monkeypatch):
    """The check runs before rosbags registers anything: its code generator is never called."""
    import rosbags.typesys.store

    calls = []

    def spy(*args, **kwargs):
        calls.append(args)
        raise AssertionError("rosbags generated code for a refused bag")

    monkeypatch.setattr(rosbags.typesys.store, "generate_python_code", spy)
    path = _with_definition(tmp_path, "ros2idl", "struct T { long x; };")
    with pytest.raises(FileFormatError, match=r"declares message type 'T'"):
        list(read_bag_frames(path))
    assert calls == []


def test_ros_type_names_pass(tmp_path):
    """The real IDL of a message type (one module per level) passes the check."""
    idl = (
        "module sensor_msgs { module msg { struct Image { string encoding; "
        "sequence<uint8> data; }; }; };"
    )
    path = _with_definition(tmp_path, "ros2idl", idl)
    # rosbags then reads the images with this (wrong) definition: a damaged message, or a
    # hash mismatch, but not a refused name
    with pytest.raises(FileFormatError) as err:
        list(read_bag_frames(path))
    assert "not a ROS type name" not in str(err.value)


def test_db3_topic_name_stored_as_blob(tmp_path):
    """Ours: sqlite3 columns hold any type; a BLOB name reached json.dumps (TypeError)."""
    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        db.execute("UPDATE topics SET name = CAST(name AS BLOB) WHERE id = 1")
        db.commit()
    with pytest.raises(FileFormatError, match=r"recording\.db3: topics table: row \(1, b'/"):
        list(read_bag_frames(path))


def test_db3_sqlite_out_of_memory_is_a_damaged_file(tmp_path):
    """Ours: Python's sqlite3 raises MemoryError for SQLITE_NOMEM on this damaged page."""
    path = tmp_path / "recording.db3"
    path.write_bytes((CRASHERS / "bag-db3" / "db3-sqlite-nomem").read_bytes())
    with pytest.raises(FileFormatError, match=r"recording\.db3: .*out of memory reading its"):
        list(read_bag_frames(path))


@pytest.mark.parametrize("field", ["width", "k"])
def test_a_decoded_type_defined_without_a_ros_field(tmp_path, field):
    """Ours: a bag defining sensor_msgs/msg/CameraInfo without ``width`` (or ``k``) gave an
    AttributeError in our CameraInfo decoding; such a bag is refused when it is opened."""
    path = _bare_db3(tmp_path)
    with closing(sqlite3.connect(path)) as db:
        (text,) = db.execute(
            "SELECT encoded_message_definition FROM message_definitions "
            "WHERE topic_type = 'sensor_msgs/msg/CameraInfo'"
        ).fetchone()
        line = {"width": "uint32 width\n", "k": "float64[9] k\n"}[field]
        assert line in text
        db.execute(
            "UPDATE message_definitions SET encoded_message_definition = ?, "
            "type_description_hash = '' WHERE topic_type = 'sensor_msgs/msg/CameraInfo'",
            (text.replace(line, line.replace(f" {field}", f" {field}_x"), 1),),
        )
        db.execute("UPDATE topics SET type_description_hash = ''")
        db.commit()
    with pytest.raises(
        FileFormatError, match=rf"definition of sensor_msgs/msg/CameraInfo differs .*'{field}'"
    ):
        list(read_bag_frames(path))


def test_camera_info_size_checked_before_the_undistortion_map(tmp_path):
    """Atheris (``bag``, ~167,000 inputs in): one bit of a distorted CameraInfo's ``height``.

    The undistortion map was sized by the CameraInfo alone (24 × 8,388,626 pixels: 3 GiB for
    the pixel grid) before any image confirmed it; the first image's size is checked first now.
    """
    from rgbd_rbf.errors import InputError

    path = tmp_path / "recording.bag"
    path.write_bytes((CRASHERS / "bag" / "oom-camera-info-height").read_bytes())
    with pytest.raises(InputError, match=r"recording\.bag: .*describes a 24 × 8388626 image but "
                       r"the image is 24 × 18: cannot undistort it"):  # fmt: skip
        list(read_bag_frames(path))


@pytest.mark.parametrize(
    ("text", "cycle"),
    [
        # found by the bag-mcap target: a definition containing itself sent rosbags' type hash
        # (RIHS01, computed when the reader opens) into endless recursion: RecursionError
        ("sensor_msgs/Image next\nuint8 x\n", "sensor_msgs/msg/Image -> sensor_msgs/msg/Image"),
        (
            "a_pkg/A a\n" + "=" * 80 + "\nMSG: a_pkg/A\nsensor_msgs/Image back\n",
            "a_pkg/msg/A -> sensor_msgs/msg/Image -> a_pkg/msg/A",
        ),
    ],
)
def test_a_message_type_containing_itself_is_refused(tmp_path, text, cycle):
    # refused before rosbags opens the recording; on this bare .db3 rosbags had not recursed
    # (it has no type hash to check: our field check refused it), on the fuzzer's MCAP it did,
    # and libFuzzer kept no input (the RecursionError unwound through atheris)
    path = _with_definition(tmp_path, "ros2msg", text)
    with pytest.raises(
        FileFormatError,
        match=rf"recording\.db3: its message types contain themselves: {re.escape(cycle)}$",
    ):
        list(read_bag_frames(path))


@pytest.mark.parametrize(
    ("rotation", "ok"),
    [
        ("1,0,0,0,1,0,0,0,1", True),
        ("0,-1,0,1,0,0,0,0,1", True),  # 90° about z, column-major as librealsense writes it
        ("1,0,0,0,1,0,0,0,0", False),  # singular: np.linalg.inv raised LinAlgError (bag-db3)
        ("2,0,0,0,2,0,0,0,2", False),  # a scale, not a rotation
        ("-1,0,0,0,1,0,0,0,1", False),  # a reflection
    ],
)
def test_realsense_extrinsics_must_be_a_rotation(tmp_path, rotation, ok):
    from types import SimpleNamespace

    from rgbd_rbf.io._registration import _parse_pose

    msg = SimpleNamespace(data=f"rotation={rotation};translation=0.025,0,0")
    bag = SimpleNamespace(path=tmp_path / "x.db3")
    if ok:
        assert _parse_pose(msg, bag, "/tf/0")[0, 3] == 0.025
    else:
        with pytest.raises(FileFormatError, match=r"x\.db3: /tf/0: extrinsics whose rotation"):
            _parse_pose(msg, bag, "/tf/0")
