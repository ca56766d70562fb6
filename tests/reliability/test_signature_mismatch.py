"""A model is applied to its own signature and grown with its own parameters, or refused.

``train --add BASE NEW.csv --paper-features`` used to train the new classes on paper
signatures while the file kept recording SI units (the new classes never fired);
``evaluate --paper-features`` on an SI model measured it on the wrong signature (0 %
coverage); ``--preset paper`` with ``--add`` was ignored without a word. Each is now one line
on stderr, exit code 2, and no file written.
"""

from __future__ import annotations

import pytest

from rgbd_rbf.cli import main
from rgbd_rbf.datasets import sample_path

pytestmark = pytest.mark.real

MANIFEST = str(sample_path() / "manifest.csv")


@pytest.fixture(scope="module")
def si_model(tmp_path_factory):
    out = tmp_path_factory.mktemp("si") / "si.npz"
    assert main(["train", MANIFEST, "-o", str(out), "-q", "--no-cache"]) == 0
    return str(out)


def _refused(capsys, argv, *needles):
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rgbd-rbf: error: "), err
    for needle in needles:
        assert needle in err, err


def test_add_with_paper_features_to_an_si_model_is_refused(si_model, tmp_path, capsys):
    out = tmp_path / "grown.npz"
    argv = ["train", "--add", si_model, MANIFEST, "-o", str(out), "--paper-features", "-q"]
    _refused(capsys, argv, f"{si_model}: the model was trained on signatures clean=True",
             "units='si'", "--paper-features")  # fmt: skip
    assert not out.exists()


def test_evaluate_with_paper_features_on_an_si_model_is_refused(si_model, capsys):
    argv = ["evaluate", si_model, MANIFEST, "--paper-features", "--no-cache", "-q"]
    _refused(capsys, argv, f"{si_model}: the model was trained on signatures", "units='si'")


def test_a_preset_with_add_that_is_not_the_models_is_refused(si_model, tmp_path, capsys):
    out = tmp_path / "grown.npz"
    argv = ["train", "--add", si_model, MANIFEST, "-o", str(out), "--preset", "paper", "-q"]
    _refused(capsys, argv, "trained with the robust preset", "preset 'paper' cannot apply")
    assert not out.exists()
    # its own preset, or none, is what --add means
    for preset in (["--preset", "robust"], []):
        argv = ["train", "--add", si_model, MANIFEST, "-o", str(out), *preset, "-q"]
        assert main(argv) == 0 and out.exists()


def test_classify_with_paper_features_on_an_si_model_is_refused(si_model, capsys):
    crop = str(next(sample_path().rglob("*_crop.png")))
    _refused(capsys, ["classify", si_model, crop, "--paper-features"], "units='si'")
