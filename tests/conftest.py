"""Shared fixtures: where the real captures are.

``tests/data`` holds the few small real files the project ships for its tests (each folder with
its SOURCE note). Larger real captures live in ``../shared/data`` beside the project, as on CI;
tests that need them are marked ``shared`` and skip when the folder is absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
REPO = TESTS.parent
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture(scope="session")
def test_data() -> Path:
    """Folder of the small real files shipped with the tests."""
    return TESTS / "data"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Folder of the real captures beside the project (``../shared/data``)."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"real captures not found at {SHARED_DATA}")
    return SHARED_DATA
