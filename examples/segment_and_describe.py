"""Segment a real Kinect frame and print each region's 12-number signature.

Runs on the desk frame shipped inside the package (UW RGB-D Scenes v1, research use; see
``rgbd_rbf/datasets/sample/SOURCE.md``). Pass a PCD file instead to segment your own frame::

    python examples/segment_and_describe.py [scene.pcd]
"""

import sys

import numpy as np

from rgbd_rbf.datasets import sample_path
from rgbd_rbf.features import SIGNATURE_NAMES, compute_signature
from rgbd_rbf.io import read_frame
from rgbd_rbf.recognition.pipeline import segment

if len(sys.argv) > 1:
    frame = read_frame(sys.argv[1])
else:  # a depth + colour pair of the UW Scenes, taken with UW's Kinect (the "uw" preset)
    depth = sorted(sample_path().rglob("desk_1_25_depth.png"))[0]
    frame = read_frame(depth, depth.with_name("desk_1_25.png"), intrinsics="uw")

scene = segment(frame)  # support plane removed, 1 cm depth gaps, regions of >= 200 pixels
print(f"{scene.n_regions} regions")
print("region  pixels  " + "  ".join(f"{n:>13}" for n in SIGNATURE_NAMES))
points = scene.xyz.reshape(-1, 3)
colours = scene.rgb.reshape(-1, 3)
for region in range(1, scene.n_regions + 1):
    idx = np.flatnonzero(scene.labels.ravel() == region)
    sig = compute_signature(points[idx], colours[idx])  # metres, m², HSV cylinder (x, y, v)
    print(f"{region:>6}  {idx.size:>6}  " + "  ".join(f"{v:>13.4g}" for v in sig))
