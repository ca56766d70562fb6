"""What every fuzz target shares.

Paths, the errors a reader may raise, scratch folders, the `Target` record, the test suite's
helper modules, and the seeded mutations of the smoke runs.
"""

from __future__ import annotations

import atexit
import io
import shutil
import struct
import sys
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TEST_DATA = REPO / "tests" / "data"
SHARED_DATA = REPO.parent / "shared" / "data"

# What a reader may raise: the project's documented errors, and a missing file.
_ALLOWED: tuple[type[BaseException], ...] = ()


def allowed_errors() -> tuple[type[BaseException], ...]:
    """Return the exception types a reader is documented to raise."""
    global _ALLOWED
    if not _ALLOWED:
        from rgbd_rbf.errors import RGBDRBFError

        _ALLOWED = (RGBDRBFError, FileNotFoundError)
    return _ALLOWED


def _scratch() -> Path:
    root = Path("/dev/shm") if Path("/dev/shm").is_dir() else None
    path = Path(tempfile.mkdtemp(prefix="rgbd-rbf-fuzz-", dir=root))
    # removed when the process exits normally (the test suite, smoke runs); libFuzzer ends
    # atheris runs with exit() from C, which may skip this: those leave their folders
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


@dataclass
class Target:
    """A reader under fuzzing: its name, its one-input function and its seed builder."""

    name: str
    one_input: Callable[[bytes], None]
    seeds: Callable[[bool], list[bytes]]


def test_helper(name: str) -> Any:
    """Import one of the test suite's helper modules (``tests/<name>.py``) by its file.

    The bag seeds are written by the tests' own bag writer; it is loaded from its path, under
    its own name (the test suite imports the same module object), not through ``sys.path``.
    """
    import importlib.util

    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, REPO / "tests" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- mutations


def mutate(data: bytes, rng: np.random.Generator, seeds: list[bytes]) -> bytes:
    """One random mutation in libFuzzer's spirit (no coverage feedback), for the smoke test."""
    buf = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        op = int(rng.integers(0, 8))
        n = len(buf)
        if op == 0 and n:  # flip a bit
            i = int(rng.integers(0, n))
            buf[i] ^= 1 << int(rng.integers(0, 8))
        elif op == 1 and n:  # random byte
            buf[int(rng.integers(0, n))] = int(rng.integers(0, 256))
        elif op == 2 and n:  # truncate
            del buf[int(rng.integers(0, n)) :]
        elif op == 3 and n:  # delete a chunk
            i = int(rng.integers(0, n))
            del buf[i : i + int(rng.integers(1, 64))]
        elif op == 4:  # insert random bytes
            i = int(rng.integers(0, n + 1))
            buf[i:i] = rng.integers(0, 256, int(rng.integers(1, 16)), dtype=np.uint8).tobytes()
        elif op == 5 and n >= 4:  # an interesting 32-bit integer
            i = int(rng.integers(0, n - 3))
            value = int(rng.choice([0, 1, 0x7FFFFFFF, 0xFFFFFFFF, 0x80000000, 65535, 1 << 20]))
            buf[i : i + 4] = struct.pack("<I", value)
        elif op == 6:  # a number in a text header made huge, negative or odd
            _mutate_number(buf, rng)
        elif op == 7 and seeds:  # splice with another seed
            other = seeds[int(rng.integers(0, len(seeds)))]
            i, j = int(rng.integers(0, n + 1)), int(rng.integers(0, len(other) + 1))
            buf = buf[:i] + bytearray(other[j:])
    return bytes(buf)


def _mutate_number(buf: bytearray, rng: np.random.Generator) -> None:
    head = bytes(buf[:4096])
    starts = [i for i in range(len(head)) if head[i : i + 1].isdigit()
              and (i == 0 or not head[i - 1 : i].isdigit())]  # fmt: skip
    if not starts:
        return
    i = starts[int(rng.integers(0, len(starts)))]
    j = i
    while j < len(buf) and buf[j : j + 1].isdigit():
        j += 1
    choice = [b"1000000000000", b"0", b"-1", b"4294967297", b"99999", b"1e9", b"nan"]
    buf[i:j] = choice[int(rng.integers(0, len(choice)))]


def zip_members(data: bytes) -> list[str]:
    """Names in a zip archive (helper for the model corpus), [] when not a zip."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            return zf.namelist()
    except zipfile.BadZipFile:
        return []
