"""`evaluation.pcl_lccp`: the PCL comparison harness (built only where PCL is installed)."""

from pathlib import Path

import numpy as np
import pytest

from rgbd_rbf.errors import BuildError, InputError
from rgbd_rbf.evaluation.pcl_lccp import LccpHarness, pcl_lccp_available

SOURCE = Path(__file__).resolve().parents[2] / "benchmarks" / "pcl_lccp" / "lccp_harness.cpp"
PARAMS = (0.0075, 0.02, 0.0, 1.0, 4.0, 20.0, 0.1, 0, 0, 1)


def test_a_missing_source_or_folder_raises(tmp_path):
    with pytest.raises(InputError, match="the LCCP harness source does not exist"):
        LccpHarness(tmp_path / "none.cpp", tmp_path)
    with pytest.raises(InputError, match="the work folder does not exist"):
        LccpHarness(SOURCE, tmp_path / "none")


def test_missing_pcl_headers_raise_a_build_error(tmp_path):
    with pytest.raises(BuildError, match=r"apt-get install -y g\+\+ libpcl-dev"):
        LccpHarness(SOURCE, tmp_path, include=tmp_path / "no-pcl")


@pytest.mark.skipif(not pcl_lccp_available(), reason="PCL's headers (libpcl-dev) not installed")
def test_two_boxes_apart_come_out_as_two_segments(tmp_path):
    xyz = np.full((60, 80, 3), np.nan, np.float32)
    cols, rows = np.meshgrid(np.arange(80), np.arange(60))
    for c0 in (5, 45):  # two square patches 1 m away, 15 cm apart
        box = (cols >= c0) & (cols < c0 + 30) & (rows >= 15) & (rows < 45)
        xyz[box] = np.stack([cols[box] * 0.004, rows[box] * 0.004, np.ones(box.sum())], -1)
    rgb = np.zeros((60, 80, 3), np.uint8)
    harness = LccpHarness(SOURCE, tmp_path)
    (labels,), (ms,) = harness.run([xyz], [rgb], [np.ones((60, 80), bool)], PARAMS)
    assert labels[30, 20] > 0 and labels[30, 60] > 0 and labels[30, 20] != labels[30, 60]
    assert ms >= 0
    with pytest.raises(InputError, match="params must hold the 10 LCCP parameters"):
        harness.run([xyz], [rgb], [np.ones((60, 80), bool)], PARAMS[:3])
