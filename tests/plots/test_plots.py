import builtins

import numpy as np
import pytest

from rgbd_rbf.errors import InputError, MissingExtraError
from rgbd_rbf.evaluation import SweepResult, set_metrics
from rgbd_rbf.plots import overlay_regions, plot_sigma_sweep, region_colours, require_matplotlib


def test_sweep_figure_has_two_panels_with_the_data():
    reps = [
        set_metrics(np.array([[True, False], [False, False]]), ["a", "b"], ["a", "b"]),
        set_metrics(np.array([[True, True], [True, True]]), ["a", "b"], ["a", "b"]),
    ]
    fig = plot_sigma_sweep(SweepResult(np.array([0.5, 4.0]), reps))
    top, bottom = fig.axes
    fn, fp = top.get_lines()[:2]
    assert fn.get_ydata().tolist() == [50.0, 0.0] and fp.get_ydata().tolist() == [0.0, 100.0]
    assert bottom.get_lines()[0].get_ydata().tolist() == [0.5, 2.0]
    assert bottom.get_xscale() == "log"


def test_missing_matplotlib_names_the_extra(monkeypatch):
    real_import = builtins.__import__

    def no_mpl(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ModuleNotFoundError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_mpl)
    with pytest.raises(
        MissingExtraError, match=r"needs the optional extra 'plot': pip install 'rgbd-rbf\[plot\]'"
    ):
        require_matplotlib()


def test_overlay_tints_regions_only():
    color = np.full((4, 5, 3), 200, np.uint8)
    labels = np.zeros((4, 5), int)
    labels[1:3, 1:3] = 1
    out = overlay_regions(color, labels, alpha=1.0)
    assert np.array_equal(out[labels == 0], color[labels == 0])
    assert np.all(out[labels == 1] == region_colours(1)[1])
    with pytest.raises(InputError, match="same H, W"):
        overlay_regions(color[:2], labels)


def test_region_colours_distinct():
    c = region_colours(10)
    assert c.shape == (11, 3) and len({tuple(r) for r in c}) == 11


def test_overlay_stripes_and_names_the_removed_planes():
    from rgbd_rbf.plots import overlay_regions

    color = np.full((60, 60, 3), 200, np.uint8)
    labels = np.zeros((60, 60), int)
    labels[:5, :5] = 1
    plane = np.zeros((60, 60), bool)
    plane[40:, :] = True
    plain = overlay_regions(color, labels)
    drawn = overlay_regions(color, labels, planes=[plane])
    np.testing.assert_array_equal(drawn[:30], plain[:30])  # off the plane (and its name)
    assert (drawn[40:] < plain[40:]).any()  # the plane's stripes are darker
    np.testing.assert_array_equal(overlay_regions(color, labels, planes=None), plain)
    with pytest.raises(InputError, match=r"plane masks must have the labels' shape \(60, 60\)"):
        overlay_regions(color, labels, planes=[np.ones((3, 3), bool)])
