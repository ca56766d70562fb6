"""The CLI applies a model with what the model file records (issue 13, item 4 defects)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.cli import main
from rgbd_rbf.datasets import sample_path

pytestmark = pytest.mark.real

SAMPLE = sample_path()
MANIFEST = str(SAMPLE / "manifest.csv")
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture(scope="module")
def uncleaned_model(tmp_path_factory):
    """A model trained on signatures of *uncleaned* crops (``--paper-features``)."""
    out = tmp_path_factory.mktemp("pf") / "pf.npz"
    assert main(["train", MANIFEST, "-o", str(out), "--paper-features", "-q"]) == 0
    return out


def _crops(n=20):
    return sorted(SAMPLE.rglob("*_crop.png"))[:n]


def test_classify_a_uw_crop_with_the_models_clean_setting(uncleaned_model, capsys):
    from rgbd_rbf import load_model
    from rgbd_rbf.datasets.manifest import ManifestRow
    from rgbd_rbf.datasets.samples import load_object
    from rgbd_rbf.features import compute_signature

    model = load_model(uncleaned_model)
    crops = _crops()
    signatures = np.array([
        compute_signature(*load_object(ManifestRow(p, ""), clean=False), units="paper",
                          colour="degrees")
        for p in crops
    ])  # fmt: skip
    expected = [[str(k) for k in model.classes_[row]] for row in model.predict_set(signatures)]
    capsys.readouterr()
    assert main(["classify", str(uncleaned_model), *map(str, crops), "--json"]) == 0
    got = [r["labels"] for r in json.loads(capsys.readouterr().out)["results"]]
    assert got == expected


def test_evaluate_a_manifest_of_crops_with_the_models_clean_setting(
    uncleaned_model, tmp_path, capsys
):
    from rgbd_rbf import load_model
    from rgbd_rbf.datasets.cache import PAPER_SETTINGS, compute_features

    manifest = tmp_path / "crops.csv"
    manifest.write_text(
        "path,label,split\n" + "".join(f"{p},{p.parent.parent.name},test\n" for p in _crops())
    )
    table = compute_features(manifest, settings=PAPER_SETTINGS, cache=False, progress=False)
    sets = load_model(uncleaned_model).predict_set(table.X)
    capsys.readouterr()
    assert main(["evaluate", str(uncleaned_model), str(manifest), "--json", "-q"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["parameters"]["features"]["clean"] is False
    assert doc["overall"]["n"] == len(table.X)
    assert doc["overall"]["mean_labels"] == pytest.approx(sets.sum(axis=1).mean())


@pytest.mark.parametrize(
    ("features", "needle"),
    [
        ({"clean": True, "units": "si", "colour": "cartesian", "bogus": 1}, "'bogus'"),
        ({"units": "furlongs"}, "units must be 'si' or 'paper'"),
        ("si", "not a JSON object"),
    ],
)
def test_a_model_with_unexpected_feature_metadata_is_a_one_line_error(
    uncleaned_model, tmp_path, capsys, features, needle
):
    from rgbd_rbf import load_model, save_model

    odd = tmp_path / "odd.npz"
    save_model(load_model(uncleaned_model), odd, metadata={"features": features})
    crop = str(_crops(1)[0])
    for argv in (["classify", str(odd), crop], ["evaluate", str(odd), MANIFEST, "-q"]):
        capsys.readouterr()
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("rgbd-rbf: error: ")
        assert re.search(rf"odd\.npz: .*'features'.*{re.escape(needle)}", err)


def test_train_help_states_the_robust_presets_coverage(capsys):
    from rgbd_rbf.classify import PRESETS

    assert main(["train", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    coverage = PRESETS["robust"]["coverage"]
    assert f"the robust preset uses {coverage}" in text
    assert f"the preset's, {PRESETS['paper'].get('sigma_coef', 2.1)}" in text


def test_run_experiment_trains_the_papers_classifier():
    script = (REPO / "benchmarks" / "run_experiment.sh").read_text()
    assert "The paper's section VI" in script
    trains = [line for line in script.splitlines() if re.search(r'"\$RGBD" train\b', line)]
    assert trains and all("--preset paper" in line for line in trains)
