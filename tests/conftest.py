"""Shared fixtures: where the real captures are.

``tests/data`` holds the few small real files the project ships for its tests (each folder with
its SOURCE note). Larger real captures live in ``../shared/data`` beside the project, as on CI;
tests that need them are marked ``shared``. Away from CI they skip, saying so, when the folder
is absent; on CI (the ``CI`` environment variable set, as CI services and ``.ci/run`` set it)
a missing folder fails them instead: it is there on every CI machine, so its absence is a
broken set-up that must not pass as green.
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


def _on_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def _missing_shared_data() -> None:
    """Skip (away from CI) or fail (on CI): the real captures are not there."""
    message = f"real captures not found at {SHARED_DATA}"
    if _on_ci():
        pytest.fail(f"{message}: on CI the folder must exist (CI is set)", pytrace=False)
    pytest.skip(message)


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """Folder of the real captures beside the project (``../shared/data``)."""
    if not SHARED_DATA.is_dir():
        _missing_shared_data()
    return SHARED_DATA


@pytest.fixture(scope="session")
def shared_data_if_present() -> Path | None:
    """The same folder, or None away from CI when it is absent (a test that runs without it).

    On CI its absence fails the test, as `shared_data` does.
    """
    if SHARED_DATA.is_dir():
        return SHARED_DATA
    if _on_ci():
        _missing_shared_data()
    return None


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
