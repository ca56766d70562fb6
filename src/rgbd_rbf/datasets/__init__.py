"""Labelled RGB-D objects: manifests, the known real-data layouts, cached signatures, the sample.

Entry points (one per CLI command; no argparse here):

- ``rgbd-rbf manifest DIR --layout L -o OUT``:
  :func:`write_manifest_for_layout` ``(root, layout, out_path, *, split_rule="default",
  seed=0, regions="ground-truth") -> rows``; print :func:`format_split_counts` ``(rows)``.
  ``layout`` is one of :data:`LAYOUTS` (``mosd``, ``uw-objects``, ``uw-pcd``, ``uw-scenes-v1``,
  ``all``); ``split_rule`` one of :data:`SPLIT_RULES` (``default`` = the honest new-elevation /
  frame-block split, ``extrapolate``, ``random``); ``regions="segmented"`` (``--regions
  segmented``) takes the mOSD objects from each frame's default segmentation instead of its
  ground-truth masks (:mod:`rgbd_rbf.datasets.segmented`; :func:`missed_objects` lists the
  objects no region
  matches). Several manifests into one: :func:`combine_manifests`.
- ``rgbd-rbf features MANIFEST -o FILE [--workers N | --dask ADDRESS]``:
  :func:`compute_features` ``(manifest, *, settings=DEFAULT_SETTINGS, cache=True,
  progress=True, strict=False, n_jobs=None, client=None) -> FeatureTable`` (``n_jobs`` joblib
  processes or a Dask ``client``: the same table), then :meth:`FeatureTable.save` ``(FILE)``
  (CSV; read back with :func:`read_feature_table`). ``settings=PAPER_SETTINGS`` for the
  paper-faithful features.
- ``train`` / ``evaluate MANIFEST --split S``: ``compute_features(...).select(S)`` gives
  ``X (n, 12)`` and ``labels`` of one split (rule of :func:`select_split`: rows without a split
  are used by every split only when no row has one).
- Objects with their points (segmentation overlays, fusion): :func:`load_manifest` then
  :func:`load_samples` ``(manifest) -> (list[LabelledObject], ManifestReport)``.
- The shipped sample (``rgbd-rbf demo``): :func:`sample_path`, :func:`load_sample_manifest`.
- Synthetic signatures of a real model's size, for timing (no accuracy meaning):
  :func:`synthetic_clusters` ``(counts=PAPER_TRAINING_COUNTS, *, seed=0) -> (X, y)``.

The manifest format is documented in :mod:`rgbd_rbf.datasets.manifest`, the layouts and their
split rules in :mod:`rgbd_rbf.datasets.layouts` and :mod:`rgbd_rbf.datasets.splits`, the cache
in :mod:`rgbd_rbf.datasets.cache`, the table in :mod:`rgbd_rbf.datasets.table`.

Examples
--------
>>> from rgbd_rbf.datasets import compute_features, load_sample_manifest
>>> table = compute_features(load_sample_manifest(), cache=False, progress=False)
>>> train, test = table.select("train"), table.select("test")
>>> train.X.shape[1], len(train) + len(test) == len(table)
(12, True)
"""

from __future__ import annotations

import importlib
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names below are imported on first use (``__getattr__``)
    from .cache import (
        DEFAULT_SETTINGS,
        PAPER_SETTINGS,
        FeatureCache,
        FeatureSettings,
        FeatureTable,
        compute_features,
        default_cache_dir,
        read_feature_table,
    )
    from .instances import INSTANCE_CLUSTERS, instance_calibration_groups, pseudo_instances
    from .layouts import (
        LAYOUT_FOLDERS,
        LAYOUTS,
        combine_manifests,
        format_split_counts,
        layout_rows,
        missed_objects,
        split_counts,
        write_manifest_for_layout,
    )
    from .manifest import (
        BoxRegion,
        LabelRegion,
        Manifest,
        ManifestReport,
        ManifestRow,
        RowProblem,
        load_manifest,
        parse_region,
        select_split,
        write_manifest,
    )
    from .region_cells import SegmentRegion
    from .samples import LabelledObject, load_object, load_samples
    from .segmented import (
        BACKGROUND_LABEL,
        MATCH_IOU,
        REGION_SOURCES,
        RegionMatch,
        match_frame,
        match_regions,
    )
    from .splits import (
        SPLIT_RULES,
        Fold,
        Rotation,
        block_split,
        calibration_groups,
        leave_one_class_out,
        leave_one_instance_out,
        random_split,
        shift_rotations,
        turntable_videos,
    )
    from .synthetic import PAPER_TRAINING_COUNTS, synthetic_clusters

# public name -> the submodule defining it; importing the package imports none of them, so a
# command that needs one class (``classify`` reading a model's FeatureSettings) does not pay
# for manifests, layouts, splits and the feature cache
_EXPORTS = {
    "BACKGROUND_LABEL": "segmented",
    "BoxRegion": "manifest",
    "DEFAULT_SETTINGS": "cache",
    "FeatureCache": "cache",
    "FeatureSettings": "cache",
    "FeatureTable": "cache",
    "Fold": "splits",
    "INSTANCE_CLUSTERS": "instances",
    "LAYOUTS": "layouts",
    "LAYOUT_FOLDERS": "layouts",
    "LabelRegion": "manifest",
    "LabelledObject": "samples",
    "MATCH_IOU": "segmented",
    "Manifest": "manifest",
    "ManifestReport": "manifest",
    "ManifestRow": "manifest",
    "PAPER_SETTINGS": "cache",
    "PAPER_TRAINING_COUNTS": "synthetic",
    "REGION_SOURCES": "segmented",
    "RegionMatch": "segmented",
    "Rotation": "splits",
    "RowProblem": "manifest",
    "SPLIT_RULES": "splits",
    "SegmentRegion": "region_cells",
    "block_split": "splits",
    "calibration_groups": "splits",
    "turntable_videos": "splits",
    "combine_manifests": "layouts",
    "compute_features": "cache",
    "default_cache_dir": "cache",
    "format_split_counts": "counts",
    "instance_calibration_groups": "instances",
    "layout_rows": "layouts",
    "leave_one_class_out": "splits",
    "leave_one_instance_out": "splits",
    "load_manifest": "manifest",
    "load_object": "samples",
    "load_samples": "samples",
    "match_frame": "segmented",
    "match_regions": "segmented",
    "missed_objects": "layouts",
    "parse_region": "manifest",
    "pseudo_instances": "instances",
    "random_split": "splits",
    "read_feature_table": "cache",
    "select_split": "manifest",
    "shift_rotations": "splits",
    "split_counts": "counts",
    "synthetic_clusters": "synthetic",
    "write_manifest": "manifest",
    "write_manifest_for_layout": "layouts",
}
_SUBMODULES = (
    "cache",
    "instances",
    "layouts",
    "manifest",
    "region_cells",
    "samples",
    "segmented",
    "splits",
    "synthetic",
)


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f".{name}", __name__)
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS, *_SUBMODULES})


__all__ = [
    "BACKGROUND_LABEL",
    "DEFAULT_SETTINGS",
    "INSTANCE_CLUSTERS",
    "LAYOUTS",
    "LAYOUT_FOLDERS",
    "MATCH_IOU",
    "PAPER_SETTINGS",
    "PAPER_TRAINING_COUNTS",
    "REGION_SOURCES",
    "SPLIT_RULES",
    "BoxRegion",
    "FeatureCache",
    "FeatureSettings",
    "FeatureTable",
    "Fold",
    "LabelRegion",
    "LabelledObject",
    "Manifest",
    "ManifestReport",
    "ManifestRow",
    "RegionMatch",
    "Rotation",
    "RowProblem",
    "SegmentRegion",
    "block_split",
    "calibration_groups",
    "combine_manifests",
    "compute_features",
    "default_cache_dir",
    "format_split_counts",
    "instance_calibration_groups",
    "layout_rows",
    "leave_one_class_out",
    "leave_one_instance_out",
    "load_manifest",
    "load_object",
    "load_sample_manifest",
    "load_samples",
    "match_frame",
    "match_regions",
    "missed_objects",
    "parse_region",
    "pseudo_instances",
    "random_split",
    "read_feature_table",
    "sample_path",
    "select_split",
    "shift_rotations",
    "split_counts",
    "synthetic_clusters",
    "turntable_videos",
    "write_manifest",
    "write_manifest_for_layout",
]


def sample_path() -> Path:
    """Return the folder of the real sample shipped inside the package (see its ``SOURCE.md``).

    Examples
    --------
    >>> (sample_path() / "manifest.csv").is_file()
    True
    """
    return Path(str(resources.files("rgbd_rbf.datasets") / "sample"))


def load_sample_manifest(*, strict: bool = True) -> Manifest:
    """Read the shipped sample's manifest (UW turntable crops and desk_1 frames, with splits).

    Examples
    --------
    >>> manifest = load_sample_manifest()
    >>> manifest.labels[:4]
    ['apple', 'ball', 'banana', 'bowl']
    """
    from .manifest import load_manifest

    return load_manifest(sample_path() / "manifest.csv", strict=strict)
