"""Shared fixtures: where the real captures are.

``tests/data`` holds the few small real files the project ships for its tests (each folder with
its SOURCE note). Larger real captures live in ``../shared/data`` beside the project, as on CI;
tests that need them are marked ``shared`` and skip when the folder is absent.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

# commands run by the tests never start a background build of the compiled kernels (tests of
# that set the mode themselves); a module `rgbd-rbf compile` built is still used
os.environ.setdefault("RGBD_RBF_KERNELS", "manual")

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


@pytest.fixture(scope="session")
def sample_model_path(tmp_path_factory) -> Path:
    """A model trained by ``rgbd-rbf train`` (default preset) on the shipped sample."""
    from rgbd_rbf.cli import main
    from rgbd_rbf.datasets import load_sample_manifest

    out = tmp_path_factory.mktemp("sample-model") / "m.npz"
    assert main(["train", str(load_sample_manifest().path), "-o", str(out), "-q"]) == 0
    return out


DESK_1 = "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"


@pytest.fixture(scope="session")
def desk_folder(shared_data, tmp_path_factory) -> Path:
    """A folder of three real UW desk_1 frames (depth + colour PNG): 1, 3 and 5."""
    folder = tmp_path_factory.mktemp("desk")
    for n in (1, 3, 5):
        for suffix in ("_depth.png", ".png"):
            shutil.copy(shared_data / DESK_1 / f"desk_1_{n}{suffix}", folder)
    return folder
