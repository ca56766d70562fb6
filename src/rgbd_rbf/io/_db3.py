"""A bare rosbag2 ``.db3`` (no ``metadata.yaml``, as librealsense ≥ 2.57 records) made readable.

rosbags opens a ROS 2 bag folder through its ``metadata.yaml``. librealsense writes one sqlite3
file alone; its ``topics`` and ``messages`` tables hold all the metadata needs, so a temporary
folder with a link to the file and a ``metadata.yaml`` written from those tables is opened
instead (the file itself is only read).

Each topic's ``offered_qos_profiles`` must be copied from the table as it is: rosbags matches
the metadata's connections to the storage's by topic, type *and* QoS, and silently drops the
messages of a topic whose QoS differ. librealsense gives ``/tf_static`` a transient-local QoS
(its other topics have none), so a metadata file with empty QoS lost every ``/tf_static``
message (which looked like "rosbags returns nothing for the stamp-0 /tf_static").
"""

from __future__ import annotations

import json
import sqlite3
import tempfile
from contextlib import closing
from pathlib import Path

from ..errors import FileFormatError

__all__ = ["folder_for_bare_db3"]


def _tables(
    path: Path,
) -> tuple[list[tuple[int, str, str, str, str]], dict[int, int], int, int]:
    uri = f"file:{path.resolve()}?mode=ro"
    try:
        # closing(): a connection's own context manager commits but does not close it
        with closing(sqlite3.connect(uri, uri=True)) as db:
            columns = {row[1] for row in db.execute("PRAGMA table_info(topics)")}
            qos = "offered_qos_profiles" if "offered_qos_profiles" in columns else "''"
            topics = list(
                db.execute(f"SELECT id, name, type, serialization_format, {qos} FROM topics")
            )
            counts = dict(db.execute("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id"))
            first, last = db.execute(
                "SELECT MIN(timestamp), MAX(timestamp) FROM messages"
            ).fetchone()
    except sqlite3.DatabaseError as err:
        # Python 3.10's sqlite3 gives an empty message when sqlite's own text is not UTF-8
        reason = str(err) or f"{type(err).__name__} without a message (a damaged database?)"
        raise FileFormatError(path, f"cannot be read as a rosbag2 sqlite3 file: {reason}") from err
    except UnicodeDecodeError as err:
        # Python ≥ 3.11 decodes both TEXT cells and sqlite's error messages as UTF-8; a damaged
        # schema's message can quote raw bytes: show what could not be decoded
        raise FileFormatError(
            path, f"cannot be read as a rosbag2 sqlite3 file: text that is not UTF-8: "
            f"{err.object[:80]!r}"
        ) from err  # fmt: skip
    except MemoryError as err:  # sqlite3 reports SQLITE_NOMEM (a damaged page) as MemoryError
        raise FileFormatError(path, "cannot be read as a rosbag2 sqlite3 file: out of memory "
                              "reading its tables (a damaged page?)") from err  # fmt: skip
    # sqlite3 columns hold any type whatever their declaration (the bag-db3 fuzz target put
    # BLOBs in topics.name): check them before they go into the metadata
    for row in topics:
        if not (isinstance(row[0], int) and all(isinstance(v, str) for v in row[1:])):
            raise FileFormatError(path, f"topics table: row {row[:2]!r} is not (id, text...)")
    if not all(isinstance(v, int) for v in (*counts, first or 0, last or 0)):
        raise FileFormatError(path, "messages table: a topic id or timestamp is not an integer")
    return topics, counts, int(first or 0), int(last or 0)


def folder_for_bare_db3(path: Path) -> tempfile.TemporaryDirectory[str]:
    """Return a temporary bag folder (to clean up) holding ``path`` and its metadata.

    Raises
    ------
    FileFormatError
        The file is not an sqlite3 database with rosbag2's ``topics`` and ``messages`` tables.
    """
    topics, counts, first, last = _tables(path)
    meta = {
        "rosbag2_bagfile_information": {
            "version": 4,
            "storage_identifier": "sqlite3",
            "relative_file_paths": [path.name],
            "duration": {"nanoseconds": last - first},
            "starting_time": {"nanoseconds_since_epoch": first},
            "message_count": sum(counts.values()),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": name, "type": kind, "serialization_format": fmt,
                        "offered_qos_profiles": qos,
                    },
                    "message_count": counts.get(tid, 0),
                }
                for tid, name, kind, fmt, qos in topics
            ],
            "compression_format": "",
            "compression_mode": "",
        }
    }  # fmt: skip
    folder = tempfile.TemporaryDirectory(prefix="rgbd-rbf-db3-")
    (Path(folder.name) / path.name).symlink_to(path.resolve())
    # JSON is YAML: rosbags' YAML loader reads it
    (Path(folder.name) / "metadata.yaml").write_text(json.dumps(meta), encoding="utf-8")
    return folder
