"""The registry of fuzz targets: one per reader, by name (``fuzz/run.py <name>``)."""

from __future__ import annotations

from collections.abc import Callable

from ._common import Target, allowed_errors, mutate, zip_members
from .bags import _Bag, _bag_seeds, _BagDb3, _BagMcap, _db3_seeds, _mcap_seeds, speed_up_rosbags
from .datasets import (
    _intrinsics_seeds,
    _Manifest,
    _manifest_seeds,
    _Model,
    _model_header_seeds,
    _model_seeds,
    _ModelHeader,
    _read_intrinsics,
    _read_table,
    _table_seeds,
    _TextFile,
    real_signatures,
)
from .msgdef import _definition_seeds, _RosbagsDefinition
from .readers import (
    _PCD,
    _PLY,
    _UW_KINDS,
    _Image,
    _image_seeds,
    _pcd_seeds,
    _ply_seeds,
    _uw_seeds,
    _UWCrop,
)

__all__ = [
    "TARGETS",
    "Target",
    "allowed_errors",
    "mutate",
    "real_signatures",
    "speed_up_rosbags",
    "zip_members",
]


# --------------------------------------------------------------------------- registry


TARGETS: dict[str, Callable[[], Target]] = {
    "pcd": lambda: Target("pcd", _PCD(), _pcd_seeds),
    "ply": lambda: Target("ply", _PLY(), _ply_seeds),
    "image": lambda: Target("image", _Image(), _image_seeds),
    **{
        f"uw-{kind.split('.')[0]}": (
            lambda kind=kind: Target(f"uw-{kind}", _UWCrop(kind), _uw_seeds(kind))
        )
        for kind in _UW_KINDS
    },
    "manifest": lambda: Target("manifest", _Manifest(), _manifest_seeds),
    "model": lambda: Target("model", _Model(), _model_seeds),
    "model-header": lambda: Target("model-header", _ModelHeader(), _model_header_seeds),
    "intrinsics": lambda: Target(
        "intrinsics", _TextFile("cam.json", _read_intrinsics), _intrinsics_seeds
    ),
    "feature-table": lambda: Target(
        "feature-table", _TextFile("features.csv", _read_table), _table_seeds
    ),
    "bag": lambda: Target("bag", _Bag(), _bag_seeds),
    "bag-mcap": lambda: Target("bag-mcap", _BagMcap(), _mcap_seeds),
    "bag-db3": lambda: Target("bag-db3", _BagDb3(), _db3_seeds),
    "rosbags-msgdef": lambda: Target("rosbags-msgdef", _RosbagsDefinition(), _definition_seeds),
}
