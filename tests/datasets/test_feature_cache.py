import numpy as np
import pytest

from rgbd_rbf.datasets import (
    DEFAULT_SETTINGS,
    PAPER_SETTINGS,
    FeatureCache,
    FeatureSettings,
    compute_features,
    default_cache_dir,
    load_manifest,
    read_feature_table,
    write_manifest,
)
from rgbd_rbf.datasets import cache as cache_module
from rgbd_rbf.errors import InputError

pytestmark = pytest.mark.real


@pytest.fixture
def small_manifest(tmp_path, test_data):
    """Four UW crops (copied, so a test may change one) and one cap cloud."""
    uw = tmp_path / "uw"
    uw.mkdir()
    for stem in ("apple_1_1_100", "apple_1_2_50", "ball_1_1_1", "ball_1_2_1"):
        for suffix in ("_crop.png", "_depthcrop.png", "_maskcrop.png", "_loc.txt"):
            (uw / (stem + suffix)).write_bytes((test_data / "uw" / (stem + suffix)).read_bytes())
    text = "path,label,split,coords\n"
    text += "uw/apple_1_1_100_crop.png,apple,train,\nuw/apple_1_2_50_crop.png,apple,test,\n"
    text += "uw/ball_1_1_1_crop.png,ball,train,\nuw/ball_1_2_1_crop.png,ball,test,\n"
    text += f"{test_data / 'pcd' / 'cap_1_2_61.pcd'},cap,train,uw\n"
    path = tmp_path / "m.csv"
    path.write_text(text)
    return path


@pytest.fixture
def counter(monkeypatch):
    calls = []
    original = cache_module.row_signature

    def counting(row, settings, base):
        calls.append(row.path.name)
        return original(row, settings, base)

    monkeypatch.setattr(cache_module, "row_signature", counting)
    return calls


def test_second_run_reads_the_cache(small_manifest, tmp_path, counter):
    store = tmp_path / "cache"
    first = compute_features(small_manifest, cache=store, progress=False)
    assert len(counter) == 5
    second = compute_features(small_manifest, cache=store, progress=False)
    assert len(counter) == 5  # nothing recomputed
    np.testing.assert_array_equal(first.X, second.X)
    # other settings are other entries
    compute_features(small_manifest, cache=store, progress=False, settings=PAPER_SETTINGS)
    assert len(counter) == 10


def test_changed_file_and_corrupt_entry_are_recomputed(small_manifest, tmp_path, counter):
    store = FeatureCache(tmp_path / "cache")
    compute_features(small_manifest, cache=store, progress=False)
    entries = sorted((tmp_path / "cache").rglob("*.npy"))
    assert len(entries) == 5
    entries[0].write_bytes(b"not an npy file")
    entries[1].write_bytes(entries[1].read_bytes()[:40])  # truncated
    compute_features(small_manifest, cache=store, progress=False)
    assert len(counter) == 7
    # a changed crop is a new key
    loc = tmp_path / "uw" / "apple_1_1_100_loc.txt"
    loc.write_text("260,200")
    table = compute_features(small_manifest, cache=store, progress=False)
    assert counter[-1] == "apple_1_1_100_crop.png" and len(counter) == 8
    assert len(table) == 5


def test_no_cache_recomputes_every_time(small_manifest, counter):
    compute_features(small_manifest, cache=False, progress=False)
    compute_features(small_manifest, cache=None, progress=False)
    assert len(counter) == 10


def test_table_columns_select_and_round_trip(small_manifest, tmp_path):
    table = compute_features(small_manifest, cache=False, progress=False)
    assert table.X.shape == (5, 12) and table.X.dtype == np.float64
    assert table.labels.tolist() == ["apple", "apple", "ball", "ball", "cap"]
    assert table.y is table.labels
    assert table.paths[0] == "uw/apple_1_1_100_crop.png"
    assert table.lines.tolist() == [2, 3, 4, 5, 6]
    assert table.select("test").labels.tolist() == ["apple", "ball"]
    assert len(table.select("train")) == 3 and len(table.select("nope")) == 0
    again = read_feature_table(table.save(tmp_path / "f.csv"))
    np.testing.assert_array_equal(again.X, table.X)
    assert again.splits.tolist() == table.splits.tolist()


def test_bad_rows_skipped_or_fatal(small_manifest, tmp_path):
    manifest = load_manifest(small_manifest)
    # a box region on an unorganized object cloud cannot be read: a bad row at read time
    bad = manifest.rows[4].__class__(manifest.rows[4].path, "cap", region="box:0,0,5,5")
    out = write_manifest([*manifest.rows, bad], tmp_path / "with_bad.csv")
    table = compute_features(out, cache=False, progress=False)
    assert len(table) == 5 and table.report.n_skipped == 1
    assert table.report.problems[0].line == 7
    assert "organized" in table.report.problems[0].message
    with pytest.raises(InputError, match=r"with_bad\.csv: line 7: .*needs an organized cloud"):
        compute_features(out, cache=False, progress=False, strict=True)


def test_settings_and_cache_dir(monkeypatch, tmp_path):
    assert FeatureSettings(clean=True, units="si", colour="cartesian") == DEFAULT_SETTINGS
    with pytest.raises(InputError, match="units must be 'si' or 'paper'; got 'mm'"):
        FeatureSettings(units="mm")
    with pytest.raises(InputError, match="colour must be 'cartesian' or 'degrees'"):
        FeatureSettings(colour="hsv")
    monkeypatch.setenv("RGBD_RBF_CACHE", str(tmp_path / "c"))
    assert default_cache_dir() == tmp_path / "c"
    assert FeatureCache().folder == tmp_path / "c"
    monkeypatch.delenv("RGBD_RBF_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert default_cache_dir() == tmp_path / "x" / "rgbd-rbf"


def test_read_feature_table_rejects_other_files(tmp_path):
    path = tmp_path / "x.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match=r"expected a feature table written by FeatureTable\.save"):
        read_feature_table(path)
    with pytest.raises(InputError, match="cannot be read"):
        read_feature_table(tmp_path / "missing.csv")


def test_the_surface_cues_follow_the_twelve_numbers(small_manifest, tmp_path, counter):
    from rgbd_rbf.datasets import load_object
    from rgbd_rbf.features import surface_cues

    settings = FeatureSettings(surface=True)
    plain = compute_features(small_manifest, cache=tmp_path / "c", progress=False)
    wide = compute_features(small_manifest, settings=settings, cache=tmp_path / "c",
                            progress=False)  # fmt: skip
    assert wide.X.shape == (len(plain), 17) and wide.settings == settings
    np.testing.assert_array_equal(wide.X[:, :12], plain.X)
    manifest = load_manifest(small_manifest)
    for row, x in zip(manifest.rows, wide.X, strict=True):
        points, _ = load_object(row, clean=True, base=small_manifest.parent)
        np.testing.assert_allclose(x[12:], surface_cues(points), rtol=0, atol=1e-12)
    assert len(counter) == 10  # the wide signatures are entries of their own
    again = compute_features(small_manifest, settings=settings, cache=tmp_path / "c",
                             progress=False)  # fmt: skip
    assert len(counter) == 10
    np.testing.assert_array_equal(again.X, wide.X)
    back = read_feature_table(wide.save(tmp_path / "wide.csv"))
    assert back.settings.surface and back.X.shape == wide.X.shape
    np.testing.assert_array_equal(back.X, wide.X)


def test_settings_without_the_surface_cues_keep_their_old_entry():
    assert DEFAULT_SETTINGS.entry() == {"clean": True, "units": "si", "colour": "cartesian"}
    assert FeatureSettings(surface=True).entry()["surface"] is True
    assert (DEFAULT_SETTINGS.width, FeatureSettings(surface=True).width) == (12, 17)
    with pytest.raises(InputError, match="surface must be True or False"):
        FeatureSettings(surface="yes")
