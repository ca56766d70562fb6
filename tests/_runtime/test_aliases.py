"""The previous release's module paths still import, for one release, with a warning."""

from __future__ import annotations

import importlib
import importlib.resources
import importlib.util
import subprocess
import sys

import pytest

from rgbd_rbf._runtime.aliases import MOVED


@pytest.mark.parametrize(("old", "new"), sorted(MOVED.items()))
def test_an_old_path_gives_the_new_module_and_names_it_in_a_deprecation_warning(old, new):
    sys.modules.pop(old, None)
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated.*import {new} instead"):
        module = importlib.import_module(old)
    assert module is importlib.import_module(new)  # one module object: patching one patches both
    assert module.__name__ == new and module.__spec__.name == new


def test_from_import_of_an_old_name_works_as_before():
    sys.modules.pop("rgbd_rbf.rotations", None)
    with pytest.warns(DeprecationWarning, match="rgbd_rbf.geometry.quaternions"):
        from rgbd_rbf.rotations import pose_matrix
    from rgbd_rbf.geometry.quaternions import pose_matrix as new

    assert pose_matrix is new


def test_the_warning_points_at_the_importing_line():
    code = (
        "import warnings\n"
        "warnings.simplefilter('always')\n"
        "with warnings.catch_warnings(record=True) as caught:\n"
        "    import rgbd_rbf.pipeline\n"
        "print(caught[0].filename, caught[0].lineno)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out == ["<string>", "4"]


def test_a_name_that_never_existed_is_still_an_import_error():
    with pytest.raises(ModuleNotFoundError, match=r"rgbd_rbf\.no_such_module"):
        importlib.import_module("rgbd_rbf.no_such_module")


def test_every_new_path_exists_and_no_old_one_is_a_file():
    import rgbd_rbf

    root = importlib.resources.files(rgbd_rbf)
    for old, new in MOVED.items():
        assert importlib.util.find_spec(new) is not None, new
        assert not root.joinpath(*old.split(".")[1:]).with_suffix(".py").is_file(), old


def test_the_project_itself_imports_no_old_path():
    # warnings are errors in the suite, so any old path used by the code fails a test; this
    # says so directly, in a fresh process importing every public subpackage
    code = (
        "import warnings; warnings.simplefilter('error', DeprecationWarning)\n"
        "import rgbd_rbf.cli, rgbd_rbf.recognition.tracking, rgbd_rbf.models.parallel\n"
        "import rgbd_rbf.datasets.samples, rgbd_rbf.io.tf, rgbd_rbf.viewer, rgbd_rbf.interop\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
