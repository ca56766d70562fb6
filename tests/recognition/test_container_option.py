"""The container join through `segment` and a stream's `FrameRecognizer`: the dominant support
is passed for it, and both give the labels of `segment_convex` with that support."""

import numpy as np
import pytest

from rgbd_rbf import CameraIntrinsics, RBFSetClassifier, read_rgbd, segment

#: the join's first three tests only (the package default adds three more)
JOIN = dict(container_depth=0.12, container_width=1.25, container_share=0.9, container_rim=0.01,
            container_above=0.0, container_min_step=0.0, container_bend=0.0)  # fmt: skip
DESK = "uw-rgbd-scenes-v1-desk1-cv2015/rgbd-dataset/desk/desk_1"


@pytest.fixture(scope="module")
def desk_frame(shared_data):
    camera = CameraIntrinsics(570.3, 570.3, 319.0, 239.0, 640, 480)
    folder = shared_data / DESK
    return read_rgbd(folder / "desk_1_25_depth.png", folder / "desk_1_25.png", intrinsics=camera)


@pytest.mark.real
@pytest.mark.shared
def test_segment_and_a_recognizer_pass_the_support_to_the_join(desk_frame):
    from rgbd_rbf.recognition.pipeline import FrameRecognizer
    from rgbd_rbf.segmentation import remove_support_planes, segment_convex

    joined, plain = segment(desk_frame, **JOIN), segment(desk_frame, container_depth=0.0)
    assert joined.n_regions < plain.n_regions
    xyz = np.ascontiguousarray(plain.xyz, np.float32)
    found = remove_support_planes(xyz)
    support = next(p for p in found.planes if p.dominant)
    np.testing.assert_array_equal(
        joined.labels, segment_convex(xyz, valid=found.valid, support=support, **JOIN)
    )
    rng = np.random.default_rng(0)
    model = RBFSetClassifier().fit(rng.normal(size=(20, 12)), np.repeat(["a", "b"], 10))
    run = FrameRecognizer(model, background="keep", **JOIN)
    run(desk_frame)
    np.testing.assert_array_equal(run.labels, joined.labels)
