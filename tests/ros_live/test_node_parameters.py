"""``rgbd-rbf node``: parameters changed while it runs (ROS's parameter services, over DDS).

A larger ``min_size`` is in force for the next frame (a new recognizer swapped in, no restart);
a ``model`` that does not load is refused with its reason and the node goes on with the old one.
"""

from __future__ import annotations

import pytest
from _live import SKIP_REASON, UW_K, run_player, sample_frame, stamp_of, write_frames

pytest.importorskip("rclpy", reason=SKIP_REASON)


@pytest.fixture(scope="module")
def setup(sample_model_path, start_node, observer, ros_domain, tmp_path_factory):
    import numpy as np
    from rclpy.parameter_client import AsyncParameterClient
    from vision_msgs.msg import Detection3DArray

    folder = tmp_path_factory.mktemp("params")
    depth, rgb = sample_frame(25)
    npz = write_frames(folder / "frame.npz", [depth], [rgb], [np.eye(4)])
    # every region classified: min_size's effect, not the learned background score's marks
    node = start_node(
        ["node", "--model", str(sample_model_path), "--ros-args", "-p", "background:=keep"]
    )
    got = observer.collect(Detection3DArray, "/detections")
    observer.wait_for_publisher("/detections")
    client = AsyncParameterClient(observer.node, "rgbd_rbf")
    assert client.wait_for_services(timeout_sec=60)
    spec = {"k": UW_K, "fixed_frame": "map", "paced": True,
            "streams": [{"ns": "", "frames": str(npz)}]}  # fmt: skip

    def frame() -> object:
        """Send the frame; return the node's answer to it."""
        (sent,) = run_player(spec, folder / "spec.json", ros_domain)
        assert observer.spin_until(lambda: any(stamp_of(m) == sent["stamp_ns"] for m in got), 60)
        return next(m for m in got if stamp_of(m) == sent["stamp_ns"])

    def set_parameter(name: str, value) -> object:
        from rclpy.parameter import Parameter

        future = client.set_parameters([Parameter(name, value=value)])
        assert observer.spin_until(future.done, 60)
        (result,) = future.result().results
        return result

    return node, frame, set_parameter


def test_a_larger_min_size_is_in_force_for_the_next_frame(setup):
    node, frame, set_parameter = setup
    before = len(frame().detections)
    assert set_parameter("min_size", 3000).successful
    after = len(frame().detections)
    assert 0 < after < before
    assert node.alive()


def test_a_model_that_does_not_load_is_refused(setup, tmp_path):
    node, frame, set_parameter = setup
    kept = len(frame().detections)
    result = set_parameter("model", str(tmp_path / "missing.npz"))
    assert not result.successful and "missing.npz" in result.reason
    assert len(frame().detections) == kept  # the old model and settings answer
    assert node.alive()
