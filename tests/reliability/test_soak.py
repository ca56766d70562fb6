"""A short soak of ``recognize``: 200 noisy real frames, no exception, bounded memory growth.

The documented long run (100,000 frames) is ``python benchmarks/soak.py`` (RELIABILITY.md).
"""

from __future__ import annotations

import pytest
from benchmarks import soak


@pytest.mark.real
def test_two_hundred_noisy_frames():
    # the centre 240×320 of the two real frames: the same code paths at a quarter of the cost
    frames = [soak.crop(f, 240, 320) for f in soak.load_frames("tests")]
    stats = soak.run(frames, soak.train_model(), 200, seed=8)
    assert stats["frames"] == 200
    # documented refusals only (anything else would have raised); most frames give objects
    assert set(stats["errors"]) <= {"InputError", "NoPlaneFoundError", "FileFormatError"}
    assert stats["objects"] > 200
    # generous for CI, but a leak of a frame's arrays (2.5 MB) per frame would fail it
    assert stats["rss_growth_mb"] < 50, stats


def test_perturbation_drops_pixels_and_keeps_the_frame_kind():
    import numpy as np

    from rgbd_rbf.io import CameraIntrinsics, PointCloud, RGBDFrame

    rng = np.random.default_rng(0)
    depth = np.full((48, 64), 1.0, np.float32)
    cam = CameraIntrinsics(50.0, 50.0, 32.0, 24.0)
    noisy = soak.perturb(RGBDFrame(depth, None, cam), rng)
    assert isinstance(noisy, RGBDFrame) and noisy.depth.shape == depth.shape
    assert np.isnan(noisy.depth).any() and not np.array_equal(noisy.depth, depth)
    cloud = soak.perturb(PointCloud(np.ones((48, 64, 3), np.float32)), rng)
    assert isinstance(cloud, PointCloud) and cloud.xyz.shape == (48, 64, 3)
