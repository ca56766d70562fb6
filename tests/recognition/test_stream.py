import io

import numpy as np
import pytest

from rgbd_rbf.classify import RBFSetClassifier
from rgbd_rbf.errors import InputError
from rgbd_rbf.io import CameraIntrinsics, PointCloud, RGBDFrame, write_pcd
from rgbd_rbf.recognition.pipeline import recognize
from rgbd_rbf.recognition.stream import FrameResult, StreamStats, run_stream

K = CameraIntrinsics(100.0, 100.0, 39.5, 29.5, 80, 60)


def _frame(shift=0):
    depth = np.full((60, 80), 1.0, np.float32)
    depth[20:35, 30 + shift : 50 + shift] = 0.8
    color = np.full((60, 80, 3), 90, np.uint8)
    color[20:35, 30 + shift : 50 + shift] = (200, 30, 30)
    return RGBDFrame(depth, color, K)


@pytest.fixture(scope="module")
def model():
    rng = np.random.default_rng(0)
    return RBFSetClassifier().fit(rng.normal(size=(20, 12)), ["a", "b"] * 10)


def test_stream_gives_what_recognize_gives_frame_by_frame(model):
    frames = [_frame(s) for s in (0, 3, 6)]
    results = list(run_stream(frames, model, min_size=50))
    assert [r.index for r in results] == [0, 1, 2]
    for frame, result in zip(frames, results, strict=True):
        assert isinstance(result, FrameResult) and result.source is None
        expected = recognize(frame, model, min_size=50)
        assert len(result.objects) == len(expected) == 1
        np.testing.assert_array_equal(result.objects[0].indices, expected[0].indices)
        np.testing.assert_allclose(result.objects[0].signature, expected[0].signature)
    assert [r.plane_reused for r in results] == [False, True, True]


def test_labels_are_a_reused_buffer_and_objects_own_their_arrays(model):
    results = run_stream([_frame(0), _frame(6)], model, min_size=50)
    first = next(results)
    kept_labels, kept_indices = first.labels.copy(), first.objects[0].indices.copy()
    second = next(results)
    assert second.labels is first.labels  # overwritten by the next frame
    assert not np.array_equal(second.labels, kept_labels)
    np.testing.assert_array_equal(first.objects[0].indices, kept_indices)


def test_stats_collect_every_stage_and_print_a_summary(model):
    stats, out = StreamStats(), io.StringIO()
    for _ in run_stream([_frame()] * 4, model, stats=stats, progress=True, summary_file=out,
                        min_size=50):  # fmt: skip
        pass
    assert stats.n_frames == 4 and stats.plane_reused == 3 and stats.fps > 0
    stages = [row["stage"] for row in stats.rows()]
    assert stages == ["backprojection", "plane", "segmentation", "signatures", "background",
                      "classification", "objects", "total"]  # fmt: skip
    assert all(row["min_ms"] <= row["median_ms"] for row in stats.rows())
    text = out.getvalue()
    assert "4 frames" in text and "plane reused on 3" in text and "segmentation" in text


def test_no_progress_prints_nothing(model, capsys):
    list(run_stream([_frame()], model, min_size=50))
    assert capsys.readouterr().err == ""


def test_stream_reads_pcd_files_and_times_the_load(model, tmp_path):
    from rgbd_rbf.geometry import backproject

    frame = _frame()
    cloud = PointCloud(xyz=backproject(frame.depth, K), rgb=frame.color)
    path = tmp_path / "f.pcd"
    write_pcd(path, cloud, data="binary")
    (result,) = run_stream([path], model, min_size=50)
    assert result.source == str(path) and "load" in result.timings
    assert result.timings["total"] >= result.timings["load"]
    assert len(result.objects) == 1


def test_an_empty_stream_and_a_lazy_one(model):
    stats = StreamStats()
    assert list(run_stream([], model, stats=stats)) == []
    assert stats.n_frames == 0 and stats.fps == 0.0
    lazy = (_frame() for _ in range(2))
    assert len(list(run_stream(lazy, model, min_size=50))) == 2


def test_stream_errors(model):
    with pytest.raises(InputError, match="unknown option"):
        list(run_stream([_frame()], model, gap=0.1))
    with pytest.raises(InputError, match=r"a stream file must be \.pcd or \.ply; got"):
        list(run_stream(["depth.png"], model))
    with pytest.raises(InputError, match="organized cloud"):
        list(run_stream([PointCloud(xyz=np.zeros((5, 3), np.float32))], model))


def test_stream_stats_memory_is_bounded_and_counts_every_frame():
    from rgbd_rbf.recognition.stream import MEDIAN_WINDOW

    stats = StreamStats()
    n = MEDIAN_WINDOW + 500
    for i in range(n):
        # the first frames are slow (a compile), the rest take 1 ms
        stats.add({"total": 1.0 if i < 500 else 0.001})
    (row,) = stats.rows()
    assert stats.n_frames == row["frames"] == n
    assert len(stats.stages["total"].recent) == MEDIAN_WINDOW
    assert row["min_ms"] == pytest.approx(1.0)
    assert row["mean_ms"] == pytest.approx((500 * 1.0 + MEDIAN_WINDOW * 0.001) / n * 1e3)
    assert row["median_ms"] == pytest.approx(1.0)  # over the recent window only
    assert stats.fps == pytest.approx(n / (500 * 1.0 + MEDIAN_WINDOW * 0.001))
