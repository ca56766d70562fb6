"""`FrameScratch`: a recognizer's supports stage writes kept buffers, frame after frame."""

import tracemalloc

import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.io import PointCloud
from rgbd_rbf.recognition import FrameRecognizer
from rgbd_rbf.recognition._segment_options import supports
from rgbd_rbf.recognition.pipeline import segment


def _scene(h=480, w=640, box=(210, 225, 315, 340)):
    """A floor 0.6 m below the camera seen from above (3 mm cells), a small table 0.3 m high
    with a box 5 cm tall standing on it."""
    xyz = np.zeros((h, w, 3), np.float32)
    xyz[..., 0] = (np.arange(w) - w / 2) * 0.003
    xyz[..., 2] = 1.4 - np.arange(h)[:, None] * 0.003
    xyz[..., 1] = 0.6
    xyz[200:240, 300:360, 1] = 0.3
    r0, r1, c0, c1 = box
    xyz[r0:r1, c0:c1, 1] = 0.25
    return xyz


def _model():
    rng = np.random.default_rng(0)
    return RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)


def _as_tuples(objects):
    return [(o.region, o.label_set, o.scores.tobytes(), o.background) for o in objects]


def test_the_supports_buffers_are_kept_and_outputs_equal_the_allocating_path():
    model = _model()
    rec = FrameRecognizer(model, min_area=0.005)
    frames = [_scene(), _scene(box=(220, 235, 330, 355)), _scene()]
    kept: list[np.ndarray] = []
    for xyz in frames:
        objects = rec(PointCloud(xyz=xyz))
        assert objects  # the box
        fresh = FrameRecognizer(model, min_area=0.005)
        assert _as_tuples(objects) == _as_tuples(fresh(PointCloud(xyz=xyz)))
        alone = segment(PointCloud(xyz=xyz), min_area=0.005)
        np.testing.assert_array_equal(rec.labels, alone.labels)
        assert len(rec.planes) == 2  # the floor, then the table
        masks = [p.mask for p in rec.planes]
        if kept:  # the same buffers as the frame before
            assert all(np.shares_memory(a, b) for a, b in zip(masks, kept, strict=True))
        kept = masks


def test_the_recognizers_supports_stage_allocates_no_frame_sized_array_after_the_first():
    rec = FrameRecognizer(_model(), min_area=0.005)
    xyz = _scene()
    rec(PointCloud(xyz=xyz))
    buffers = rec._buffers._support_buffers()  # what the recognizer passes on every frame
    tracemalloc.start()
    try:
        start = tracemalloc.get_traced_memory()[0]
        found, _ = supports(xyz, rec._segment, rec.plane, buffers)
        peak = tracemalloc.get_traced_memory()[1] - start
    finally:
        tracemalloc.stop()
    assert len(found.planes) == 2 and found.valid is buffers.valid
    assert peak < xyz.shape[0] * xyz.shape[1], f"{peak} bytes traced at the peak"


def _regions_peak_of_a_later_frame(rec, xyz, monkeypatch):
    """Bytes traced at the peak of the stream's regions stage (its `ConvexSegmenter`) on
    ``xyz``, after a first frame made the buffers; and the regions found."""
    from rgbd_rbf.segmentation.convexity import ConvexSegmenter

    rec(PointCloud(xyz=xyz))
    peaks = []
    run = ConvexSegmenter.__call__

    def traced(self, *args):
        tracemalloc.start()
        try:
            start = tracemalloc.get_traced_memory()[0]
            labels = run(self, *args)
            peaks.append(tracemalloc.get_traced_memory()[1] - start)
        finally:
            tracemalloc.stop()
        return labels

    monkeypatch.setattr(ConvexSegmenter, "__call__", traced)
    rec(PointCloud(xyz=xyz))
    monkeypatch.undo()
    assert len(peaks) == 1
    return peaks[0], int(rec.labels.max())


def test_the_recognizers_regions_stage_allocates_no_frame_sized_array_after_the_first(
    monkeypatch,
):
    xyz = _scene()
    rec = FrameRecognizer(_model(), min_area=0.005)
    peak, n = _regions_peak_of_a_later_frame(rec, xyz, monkeypatch)
    assert n == 1  # the box
    # one (H, W) bool mask is H·W bytes; what is left scales with the regions
    assert peak < xyz.shape[0] * xyz.shape[1], f"{peak} bytes traced at the peak"


@pytest.mark.real
@pytest.mark.shared
def test_a_real_frames_joins_allocate_no_frame_sized_array_after_the_first(
    shared_data, monkeypatch
):
    from rgbd_rbf.io import read_pcd
    from rgbd_rbf.segmentation import convexity

    xyz = read_pcd(shared_data / "osd-mosd-pcl" / "test" / "test60.pcd").xyz
    seen: dict[str, int] = {}
    pairs_of, bridges_of = convexity.convex_pairs, convexity.bridges_into

    def counted_pairs(*args):
        seen["pairs"] = len(pairs := pairs_of(*args))
        return pairs

    def counted_bridges(*args, **kwargs):
        seen["bridges"] = len((found := bridges_of(*args, **kwargs))[0])
        return found

    monkeypatch.setattr(convexity, "convex_pairs", counted_pairs)
    monkeypatch.setattr(convexity, "bridges_into", counted_bridges)
    peak, n = _regions_peak_of_a_later_frame(FrameRecognizer(_model()), xyz, monkeypatch)
    # the boundary links found pairs to join (and the merge ran), the bridges' scan found some
    assert seen["pairs"] > 0 and seen["bridges"] > 0 and n > 5
    assert peak < xyz.shape[0] * xyz.shape[1], f"{peak} bytes traced at the peak"
