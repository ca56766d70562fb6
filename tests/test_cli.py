import json

import numpy as np
import pytest
from PIL import Image

from rgbd_rbf.cli import main
from rgbd_rbf.datasets import sample_path

pytestmark = pytest.mark.real

SAMPLE = sample_path()
MANIFEST = str(SAMPLE / "manifest.csv")


def _desk_frame():
    depth = sorted((SAMPLE / "uw-scenes-v1").rglob("*_depth.png"))[0]
    return depth, depth.with_name(depth.name.replace("_depth", ""))


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "model.npz"
    assert main(["train", MANIFEST, "-o", str(out), "--no-cache", "-q"]) == 0
    return out


def _one_line_error(capsys, *needles):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("rgbd-rbf: error: ")
    for needle in needles:
        assert needle in err
    return err


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("rgbd-rbf ")


def test_no_command_is_usage_error(capsys):
    assert main([]) == 2
    _one_line_error(capsys, "command")


def test_evaluate_json_is_one_object_with_the_keys(model_file, capsys):
    capsys.readouterr()
    assert main(["evaluate", str(model_file), MANIFEST, "--json", "-q"]) == 0
    out = capsys.readouterr().out
    doc = json.loads(out)  # exactly one JSON document
    assert out.strip().count("\n") == 0
    assert set(doc) == {"overall", "per_class", "unknown", "parameters"}
    keys = {"n", "correct", "multi_labelled", "false_negatives", "empty", "wrong",
            "singleton_correct", "coverage", "mean_labels"}  # fmt: skip
    assert set(doc["overall"]) == keys
    assert all(set(m) == keys for m in doc["per_class"].values())
    assert set(doc["unknown"]) == {"n", "empty", "mean_labels"}
    o = doc["overall"]
    assert o["false_negatives"] == o["n"] - o["correct"] == o["empty"] + o["wrong"]
    assert doc["parameters"]["split"] == "test" and doc["parameters"]["sigma_coef"] == 2.1


def test_evaluate_text_table(model_file, capsys):
    assert main(["evaluate", str(model_file), MANIFEST, "-q"]) == 0
    assert "OVERALL" in capsys.readouterr().out


def test_missing_model_file(capsys, tmp_path):
    missing = tmp_path / "nope.npz"
    assert main(["evaluate", str(missing), MANIFEST]) == 2
    _one_line_error(capsys, "nope.npz")


def test_corrupt_model(capsys, tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"this is not a model")
    assert main(["classify", str(bad), str(_desk_frame()[1])]) == 2
    _one_line_error(capsys, "bad.npz")


def test_missing_manifest(capsys, model_file, tmp_path):
    assert main(["evaluate", str(model_file), str(tmp_path / "m.csv")]) == 2
    _one_line_error(capsys, "m.csv")


def test_unknown_layout(capsys, tmp_path):
    assert main(["manifest", str(SAMPLE), "--layout", "kitti", "-o", str(tmp_path / "m.csv")]) == 2
    _one_line_error(capsys, "kitti")


def test_manifest_for_a_layout(capsys, tmp_path):
    out = tmp_path / "m.csv"
    root = str(SAMPLE / "uw-objects")
    assert main(["manifest", root, "--layout", "uw-objects", "-o", str(out)]) == 0
    header = out.read_text().splitlines()[0]
    assert header.startswith("path,label") and "split" in header
    assert "apple" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["f.csv", "f.npz"])
def test_features(tmp_path, name):
    out = tmp_path / name
    assert main(["features", MANIFEST, "-o", str(out), "-q"]) == 0
    if name.endswith(".npz"):
        with np.load(out) as data:
            assert data["X"].shape[1] == 12 and len(data["labels"]) == len(data["X"])
    else:
        assert out.read_text().splitlines()[0].startswith("path,label,object,view,split")


def test_segment_depth_colour_frame(tmp_path, capsys):
    depth, color = _desk_frame()
    args = ["segment", str(depth), "--color", str(color), "--intrinsics", "uw", "-o", str(tmp_path)]
    assert main(args) == 0
    stem = depth.name.split(".")[0]
    with Image.open(tmp_path / f"{stem}.labels.png") as img:
        labels = np.asarray(img)
    regions = json.loads((tmp_path / f"{stem}.regions.json").read_text())
    assert labels.dtype == np.uint16 and labels.shape == (480, 640)
    assert regions["n_regions"] == labels.max() == len(regions["regions"]) > 0
    assert regions["plane_removed"] is True
    with Image.open(tmp_path / f"{stem}.overlay.png") as img:
        assert img.size == (640, 480)


def test_classify_frame_and_object(model_file, capsys):
    depth, color = _desk_frame()
    crop = sorted((SAMPLE / "uw-objects").rglob("*_crop.png"))[0]
    args = ["classify", str(model_file), str(depth), str(crop), "--color", str(color),
            "--intrinsics", "uw", "--json"]  # fmt: skip
    assert main(args) == 0
    results = json.loads(capsys.readouterr().out)["results"]
    assert [r["kind"] for r in results] == ["frame", "object"]
    assert results[0]["objects"] and isinstance(results[1]["labels"], list)


def test_sweep_writes_figure_and_tables(tmp_path, capsys):
    args = ["sweep", MANIFEST, "-o", str(tmp_path), "--coef-num", "3", "-q"]
    assert main(args) == 0
    for name in ("sweep.csv", "table_iv.md", "table_iv.csv", "fig10_sigma_sweep.png",
                 "baselines.md"):  # fmt: skip
        assert (tmp_path / name).stat().st_size > 0
    rows = (tmp_path / "sweep.csv").read_text().splitlines()
    assert len(rows) == 1 + 4  # 3 grid points + 2.1, always run for Table IV
    assert "Correct recognition (%)" in capsys.readouterr().out


def test_demo_end_to_end(tmp_path, capsys):
    assert main(["demo", "--output", str(tmp_path / "a"), "-q"]) == 0
    first = capsys.readouterr().out
    assert "Correct recognition (%)" in first and "knn+conformal" in first
    for name in ("table_iv.md", "sweep.csv", "fig10_sigma_sweep.png"):
        assert (tmp_path / "a" / name).is_file()
    assert list((tmp_path / "a").glob("*.overlay.png"))
    assert main(["demo", "--output", str(tmp_path / "b"), "-q"]) == 0
    second = capsys.readouterr().out
    assert second.replace(str(tmp_path / "b"), "") == first.replace(str(tmp_path / "a"), "")


def test_unorganized_frame_error_names_the_file(capsys, test_data, tmp_path):
    assert main(["segment", str(test_data / "pcd" / "milk.pcd"), "-o", str(tmp_path)]) == 2
    _one_line_error(capsys, "milk.pcd: ", "organized")


def test_bad_parameter_is_one_line(capsys, tmp_path):
    assert main(["train", MANIFEST, "-o", str(tmp_path / "m.npz"), "--sigma-coef", "-1"]) == 2
    _one_line_error(capsys, "sigma_coef")


def test_classify_unorganized_cloud_as_object(model_file, capsys, test_data):
    assert main(["classify", str(model_file), str(test_data / "pcd" / "cap_1_2_61.pcd")]) == 0
    assert capsys.readouterr().out.startswith(str(test_data / "pcd" / "cap_1_2_61.pcd") + ": {")


def _manifest_without(tmp_path, label, *, only=False):
    """Copy of the sample manifest with ``label``'s rows removed (or only those kept)."""
    lines = (SAMPLE / "manifest.csv").read_text().splitlines()
    header, rows = lines[0], lines[1:]
    col = header.split(",").index("label")
    keep = [r for r in rows if (r.split(",")[col] == label) == only]
    out = tmp_path / f"{'only' if only else 'without'}_{label}.csv"
    # paths in the manifest are relative to its folder: make them absolute
    path_col = header.split(",").index("path")
    fixed = []
    for r in keep:
        cells = r.split(",")
        cells[path_col] = str(SAMPLE / cells[path_col])
        fixed.append(",".join(cells))
    out.write_text("\n".join([header, *fixed]) + "\n")
    return str(out)


def test_train_add_keeps_other_classes_bit_identical(tmp_path, capsys):
    from rgbd_rbf import load_model

    base, added = tmp_path / "base.npz", tmp_path / "added.npz"
    assert main(["train", _manifest_without(tmp_path, "banana"), "-o", str(base), "-q"]) == 0
    only = _manifest_without(tmp_path, "banana", only=True)
    assert main(["train", "--add", str(base), only, "-o", str(added), "-q"]) == 0
    old, new = load_model(base), load_model(added)
    assert "banana" not in old.classes_ and "banana" in new.classes_
    X = np.random.default_rng(0).normal(size=(50, 12))
    cols = np.searchsorted(new.classes_, old.classes_)
    assert np.array_equal(new.decision_function(X)[:, cols], old.decision_function(X))
    assert "kept unchanged" in capsys.readouterr().out


def test_evaluate_fuse_views_json(model_file, capsys):
    capsys.readouterr()
    assert main(["evaluate", str(model_file), MANIFEST, "--json", "-q", "--fuse-views", "2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) == {"overall", "per_class", "unknown", "parameters"}
    assert doc["parameters"]["fuse_views"] == 2
    assert doc["parameters"]["fallback"] == "union"
    # each entry is one group of 2 views of one object: fewer entries than test views
    assert 0 < doc["overall"]["n"] <= 13


def test_evaluate_fuse_views_below_one_is_an_error(model_file, capsys):
    assert main(["evaluate", str(model_file), MANIFEST, "--fuse-views", "0", "-q"]) == 2
    _one_line_error(capsys, "--fuse-views")


def test_train_presets_and_metadata(tmp_path):
    from rgbd_rbf import load_model
    from rgbd_rbf.models.persistence import read_model_metadata

    robust, paper, paper_feat = (tmp_path / n for n in ("r.npz", "p.npz", "pf.npz"))
    assert main(["train", MANIFEST, "-o", str(robust), "-q"]) == 0
    assert main(["train", MANIFEST, "-o", str(paper), "--preset", "paper", "-q"]) == 0
    assert main(["train", MANIFEST, "-o", str(paper_feat), "--preset", "paper",
                 "--paper-features", "-q"]) == 0  # fmt: skip
    assert load_model(robust).novelty == "nearest-exemplar"  # the robust preset is the default
    assert load_model(robust).coverage == 0.99
    assert load_model(paper).get_params() == load_model(paper_feat).get_params()
    assert load_model(paper).coverage is None and load_model(paper).combine == "and"
    assert read_model_metadata(robust)["preset"] == "robust"
    assert read_model_metadata(paper_feat)["features"] == {
        "clean": False, "units": "paper", "colour": "degrees"}  # fmt: skip


def test_train_coverage_option(tmp_path, capsys):
    from rgbd_rbf import load_model

    out = tmp_path / "m.npz"
    assert main(["train", MANIFEST, "-o", str(out), "--coverage", "0.9", "-q"]) == 0
    assert load_model(out).coverage == 0.9
    assert main(["train", MANIFEST, "-o", str(out), "--coverage", "none", "-q"]) == 2
    _one_line_error(capsys, "--coverage none needs --preset paper")
    assert main(["train", MANIFEST, "-o", str(out), "--coverage", "0.8", "--preset", "paper",
                 "-q"]) == 0  # fmt: skip
    assert load_model(out).coverage == 0.8
    assert main(["train", MANIFEST, "-o", str(out), "--coverage", "1.5", "-q"]) == 2
    _one_line_error(capsys, "coverage must lie in (0, 1)")


def test_evaluate_uses_the_models_signature_settings(tmp_path, capsys):
    out = tmp_path / "pf.npz"
    assert main(["train", MANIFEST, "-o", str(out), "--paper-features", "-q"]) == 0
    capsys.readouterr()
    assert main(["evaluate", str(out), MANIFEST, "--json", "-q"]) == 0  # no flag repeated
    doc = json.loads(capsys.readouterr().out)
    assert doc["parameters"]["features"]["units"] == "paper"


def test_every_model_reading_command_uses_the_models_signature(tmp_path):
    from rgbd_rbf import TrainedModel
    from rgbd_rbf.datasets.cache import PAPER_SETTINGS

    out = tmp_path / "pf.npz"
    assert main(["train", MANIFEST, "-o", str(out), "--paper-features", "-q"]) == 0
    model = TrainedModel.load(out)
    assert model.settings == PAPER_SETTINGS and model.metadata["preset"] == "robust"
    assert model.estimator.coverage == 0.99 and model.estimator.novelty_coverage == 0.99


def test_classify_background_rule_picks_the_test(model_file, capsys, tmp_path):
    depth, color = _desk_frame()
    base = ["classify", str(model_file), str(depth), "--color", str(color), "--intrinsics", "uw",
            "--json"]  # fmt: skip
    reasons = {}
    for rule in ("score", "hand"):
        assert main([*base, "--background-rule", rule]) == 0
        objects = json.loads(capsys.readouterr().out)["results"][0]["objects"]
        reasons[rule] = {o["background"] for o in objects if not o["is_object"]}
    assert reasons["score"] == {"score"}  # the shipped score, the convexity default
    assert reasons["hand"] and "score" not in reasons["hand"]  # the hand-set tests' reasons
    assert main(base) == 0
    default = json.loads(capsys.readouterr().out)["results"][0]["objects"]
    assert {o["background"] for o in default if not o["is_object"]} == {"score"}
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a score")
    assert main([*base, "--background-rule", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(bad) in err and "background score" in err


def test_classify_marks_drops_or_keeps_background_regions(model_file, capsys):
    depth, color = _desk_frame()
    base = ["classify", str(model_file), str(depth), "--color", str(color), "--intrinsics", "uw"]
    found = {}
    for mode in ("mark", "drop", "keep"):
        assert main([*base, "--json", "--background", mode]) == 0
        found[mode] = json.loads(capsys.readouterr().out)["results"][0]["objects"]
    marked = [o for o in found["mark"] if not o["is_object"]]
    assert marked and all(o["background"] and o["labels"] == [] for o in marked)
    assert all(o["scores"] == {} for o in marked)
    assert len(found["keep"]) == len(found["mark"]) == len(found["drop"]) + len(marked)
    assert all(o["is_object"] and o["background"] is None for o in found["keep"] + found["drop"])
    assert main(base) == 0  # the default marks, and the text says why
    text = capsys.readouterr().out
    assert (
        f"region {marked[0]['region']} " in text
        and f"background ({marked[0]['background']})" in text
    )
