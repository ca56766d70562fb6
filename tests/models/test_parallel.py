"""Parallel features and training: joblib and a two-worker Dask LocalCluster = the serial run."""

from __future__ import annotations

import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.datasets import compute_features, load_sample_manifest
from rgbd_rbf.datasets.manifest import Manifest
from rgbd_rbf.errors import InputError
from rgbd_rbf.models.parallel import (
    compute_features_parallel,
    dask_client,
    fit_parallel,
    merge_class_models,
)


def assert_same_model(a, b):
    """Every fitted attribute equal, networks included (nodes, weights, widths)."""
    assert a.get_params() == b.get_params()

    def names(model):  # learned attributes: set by the fit, or read-only views of state_
        # the views live on the estimator's bases (FittedViews), not on its own class
        views = {
            k for c in type(model).__mro__ for k, v in vars(c).items() if isinstance(v, property)
        }
        return sorted(k for k in [*vars(model), *views] if k.endswith("_") and k[0] != "_")

    fitted = names(b)
    assert names(a) == fitted and {"networks_", "thresholds_", "exemplars_"} <= set(fitted)
    for name in (k for k in fitted if k != "state_"):  # state_: by its views
        va, vb = getattr(a, name), getattr(b, name)
        if name == "networks_":
            for ra, rb in zip(va, vb, strict=True):
                for na, nb in zip(ra, rb, strict=True):
                    np.testing.assert_array_equal(na.centers_, nb.centers_)
                    np.testing.assert_array_equal(na.weights_, nb.weights_)
                    assert na.sigma == nb.sigma
        elif isinstance(vb, list):
            for x, y in zip(va, vb, strict=True):
                np.testing.assert_array_equal(x, y)
        else:
            np.testing.assert_array_equal(va, vb)


@pytest.fixture(scope="module")
def sample():
    return load_sample_manifest()


@pytest.fixture(scope="module")
def serial_table(sample):
    return compute_features(sample, cache=False, progress=False)


def _same_table(a, b):
    np.testing.assert_array_equal(a.X, b.X)
    for name in ("labels", "objects", "views", "splits", "paths", "lines"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.report.problems == b.report.problems


@pytest.mark.real
def test_joblib_features_equal_serial(sample, serial_table, tmp_path):
    table = compute_features(sample, n_jobs=2, cache=tmp_path, progress=False)
    _same_table(table, serial_table)
    again = compute_features(sample, n_jobs=2, cache=tmp_path, progress=False)
    _same_table(again, serial_table)  # from the cache the workers wrote


def test_the_deprecated_alias_warns_and_gives_the_same_table(sample, serial_table):
    with pytest.warns(FutureWarning, match=r"use rgbd_rbf\.datasets\.compute_features"):
        table = compute_features_parallel(sample, n_jobs=1, cache=False, progress=False)
    _same_table(table, serial_table)


def test_joblib_fit_equals_serial(serial_table):
    params = {"sigma_coef": 1.7}
    serial = RBFSetClassifier(**params).fit(serial_table.X, serial_table.y)
    assert_same_model(fit_parallel(serial_table.X, serial_table.y, 2, **params), serial)


def test_fit_parallel_other_options_equal_serial(serial_table):
    for params in ({"combine": "sum-centre-distance"}, {"scaling": "class"}):
        serial = RBFSetClassifier(**params).fit(serial_table.X, serial_table.y)
        assert_same_model(fit_parallel(serial_table.X, serial_table.y, 1, **params), serial)


def test_degenerate_class_is_fitted_serially():
    X = np.array([[0.0, 1.0], [0.0, 1.0], [5.0, 5.0], [5.2, 5.1]])
    y = ["one", "one", "box", "box"]
    assert_same_model(fit_parallel(X, y, 2), RBFSetClassifier().fit(X, y))


@pytest.mark.slow
@pytest.mark.real
def test_dask_local_cluster_equals_serial(sample, serial_table, tmp_path):
    distributed = pytest.importorskip("distributed")
    subset = Manifest(sample.path, tuple(sample.rows[:24]), sample.report)
    want = compute_features(subset, cache=False, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        table = compute_features(subset, client=client, cache=False, progress=False)
        model = fit_parallel(want.X, want.y, client=client)
    _same_table(table, want)
    assert_same_model(model, RBFSetClassifier().fit(want.X, want.y))


def test_merge_refuses_overlaps_and_mismatches():
    a = RBFSetClassifier().fit([[0.0], [0.1]], ["cup", "cup"])
    b = RBFSetClassifier(sigma_coef=1.0).fit([[5.0], [5.1]], ["box", "box"])
    with pytest.raises(InputError, match=r"different parameters"):
        merge_class_models([a, b])
    with pytest.raises(InputError, match=r"a class is in several models"):
        merge_class_models([a, a])
    with pytest.raises(InputError, match=r"at least one fitted model"):
        merge_class_models([])
    c = RBFSetClassifier().fit([[5.0, 1.0], [5.1, 1.0]], ["box", "box"])
    with pytest.raises(InputError, match=r"'n_features_in_' differs"):
        merge_class_models([a, c])


def test_coupled_options_and_bad_jobs_are_refused():
    X, y = np.zeros((4, 2)), ["a", "a", "b", "b"]
    with pytest.raises(InputError, match=r"\['shuffle'\] couple the classes"):
        fit_parallel(X, y, 2, shuffle=True)
    with pytest.raises(InputError, match=r"n_jobs must be a positive number"):
        fit_parallel(X, y, 0)
    with pytest.raises(InputError, match=r"n_jobs must be a positive number.*got True"):
        compute_features(load_sample_manifest(), n_jobs=True, cache=False, progress=False)
    with (
        pytest.raises(InputError, match=r"--dask must be 'local' or a scheduler address"),
        dask_client("nowhere:1"),
    ):
        pass


@pytest.mark.real
def test_strict_and_skipped_rows(sample, tmp_path):
    from dataclasses import replace

    broken = replace(sample.rows[0], path=tmp_path / "missing_crop.png")
    manifest = Manifest(sample.path, (broken, *sample.rows[1:3]), sample.report)
    table = compute_features(manifest, n_jobs=2, cache=False, progress=False)
    serial = compute_features(manifest, cache=False, progress=False)
    _same_table(table, serial)
    assert len(table.report.problems) == 1
    for n_jobs in (None, 2):  # this process stops at the row; workers report it after
        with pytest.raises(InputError, match=r"line \d+: "):
            compute_features(manifest, n_jobs=n_jobs, cache=False, progress=False, strict=True)


@pytest.mark.real
def test_cli_features_and_train_with_workers(sample, tmp_path):
    from rgbd_rbf.cli import main
    from rgbd_rbf.datasets import read_feature_table
    from rgbd_rbf.models.persistence import load_model

    m = str(sample.path)
    for extra, name in (([], "serial"), (["--workers", "2"], "joblib")):
        assert main(["features", m, "-o", str(tmp_path / f"{name}.csv"), "--no-cache", *extra]) == 0
        assert main(["train", m, "-o", str(tmp_path / f"{name}.npz"), "--no-cache", *extra]) == 0
    a, b = (read_feature_table(tmp_path / f"{n}.csv") for n in ("serial", "joblib"))
    np.testing.assert_array_equal(a.X, b.X)
    assert_same_model(load_model(tmp_path / "joblib.npz"), load_model(tmp_path / "serial.npz"))


def test_cli_workers_with_add_needs_the_old_model(sample, tmp_path, capsys):
    from rgbd_rbf.cli import main

    # --add with --workers computes the features in parallel and adds the classes serially;
    # a missing old model is one clear error naming it
    code = main(["train", str(sample.path), "-o", str(tmp_path / "m.npz"), "--add",
                 str(tmp_path / "old.npz"), "--workers", "2"])  # fmt: skip
    assert code == 2
    assert "old.npz" in capsys.readouterr().err
