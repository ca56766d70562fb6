"""Fuzz targets of manifests, model files (whole, and their header), intrinsics, tables."""

from __future__ import annotations

import io
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._common import REPO, TEST_DATA, _scratch, allowed_errors

# --------------------------------------------------------------------------- manifests


class _Manifest:
    """The payload is a manifest CSV beside a few real files (UW crops, a PCD, a depth image)."""

    def __init__(self) -> None:
        self.folder = _scratch()
        for f in (TEST_DATA / "uw").glob("banana_1_1_10_*"):
            shutil.copy(f, self.folder / f.name)
        for f in (TEST_DATA / "uw").glob("apple_1_1_22_*"):
            shutil.copy(f, self.folder / f.name)
        _small_pcd(self.folder / "milk.pcd")
        _small_rgbd(self.folder)
        self.path = self.folder / "manifest.csv"

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf.datasets import load_manifest, load_samples

        self.path.write_bytes(data)
        try:
            manifest = load_manifest(self.path, strict=bool(data[-1:] == b"!"))
            objects, _ = load_samples(manifest)
        except allowed_errors():
            return
        for obj in objects:
            assert obj.points.ndim == 2 and obj.points.shape[1] == 3


def _small_pcd(path: Path) -> None:
    from rgbd_rbf.io import PointCloud, read_pcd, write_pcd

    cloud = read_pcd(TEST_DATA / "pcd" / "milk_color.pcd")
    flat = cloud.xyz.reshape(-1, 3)[:200]
    rgb = None if cloud.rgb is None else cloud.rgb.reshape(-1, 3)[:200]
    write_pcd(path, PointCloud(flat, rgb), data="binary")


def _small_rgbd(folder: Path) -> None:
    """Write a 40×32 crop of a real YCB depth frame and a colour image of that size."""
    from PIL import Image

    with Image.open(TEST_DATA / "images" / "000002-depth.png") as image:
        image.load()
        image.crop((300, 220, 340, 252)).save(folder / "scene_depth.png")
    with Image.open(TEST_DATA / "images" / "SUN_color.jpg") as image:
        image.load()
        image.convert("RGB").crop((300, 220, 340, 252)).save(folder / "scene.png")


def _manifest_seeds(extra: bool) -> list[bytes]:
    head = "path,label,object,view,split,region,color,intrinsics,depth_encoding,coords\n"
    rows = [
        "banana_1_1_10_crop.png,banana,banana_1,1_10,train,,,,,\n",
        "apple_1_1_22_crop.png,apple,apple_1,1_22,test,,,,,\n",
        "milk.pcd,milk,milk_1,0,train,,,,,camera\n",
        "scene_depth.png,thing,t,0,train,box:2:30:2:38,scene.png,kinect,ycb,\n",
    ]
    seeds = [(head + "".join(rows)).encode()]
    seeds += [(head + r).encode() for r in rows]
    seeds.append(b"path,label\nmilk.pcd,milk\n!")
    real = (REPO / "src/rgbd_rbf/datasets/sample/manifest.csv").read_bytes()
    seeds.append(real[:400])  # the shipped sample's header and rows (files absent here)
    return seeds


# --------------------------------------------------------------------------- model files


class _Model:
    def __init__(self) -> None:
        self.path = _scratch() / "model.npz"

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf import load_model

        self.path.write_bytes(data)
        try:
            model = load_model(self.path)
        except allowed_errors():
            return
        assert len(model.classes_) >= 1


def real_signatures() -> tuple[np.ndarray, np.ndarray]:
    """Signatures of the shipped real UW crops, and their labels (small training data)."""
    from rgbd_rbf.features import compute_signature
    from rgbd_rbf.io import read_uw_crop

    xs, ys = [], []
    for crop_path in sorted((TEST_DATA / "uw").glob("*_crop.png")):
        crop = read_uw_crop(crop_path, mask="optional")
        xs.append(compute_signature(crop.points, crop.colors))
        ys.append(crop_path.name.split("_")[0])
    return np.array(xs), np.array(ys)


def _model_seeds(extra: bool) -> list[bytes]:
    from rgbd_rbf import RBFSetClassifier, save_model

    x, y = real_signatures()
    tmp = _scratch() / "seed.npz"
    seeds = []
    variants: tuple[dict[str, Any], ...] = ({}, {"groups": [[0, 1, 2], list(range(3, 12))]},
                {"normalized": True, "outlier_label": "unknown"})  # fmt: skip
    for params in variants:
        save_model(RBFSetClassifier(**params).fit(x, y), tmp)
        seeds.append(tmp.read_bytes())
    buf = io.BytesIO()
    np.savez(buf, header=np.array([{"format": "rgbd-rbf-model"}], dtype=object))
    seeds.append(buf.getvalue())  # a pickle-bearing npz
    return seeds


class _ModelHeader:
    """The payload is the JSON header of a real saved model, its arrays kept as they are.

    Bytes fuzzed inside a zip rarely get past its CRC-32: this target reaches the header
    checks and the model rebuilding directly.
    """

    def __init__(self) -> None:
        self.path = _scratch() / "model.npz"
        self.arrays = _real_model_arrays()

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf import load_model

        arrays: dict[str, Any] = {**self.arrays, "header": np.frombuffer(data, dtype=np.uint8)}
        np.savez(self.path, **arrays)
        try:
            load_model(self.path)
        except allowed_errors():
            return


def _real_model_arrays() -> dict[str, np.ndarray]:
    from rgbd_rbf import RBFSetClassifier, save_model

    tmp = _scratch() / "seed.npz"
    save_model(RBFSetClassifier().fit(*real_signatures()), tmp)
    with np.load(tmp) as npz:
        return {name: npz[name] for name in npz.files}


def _model_header_seeds(extra: bool) -> list[bytes]:
    return [_real_model_arrays()["header"].tobytes()]


class _TextFile:
    """The payload is a text file given to ``reader`` (intrinsics JSON, feature tables)."""

    def __init__(self, name: str, reader: Callable[[Path], object]) -> None:
        self.path = _scratch() / name
        self.reader = reader

    def __call__(self, data: bytes) -> None:
        self.path.write_bytes(data)
        try:
            self.reader(self.path)
        except allowed_errors():
            return


def _read_intrinsics(path: Path) -> object:
    from rgbd_rbf.io import read_intrinsics

    return read_intrinsics(path)


def _read_table(path: Path) -> object:
    from rgbd_rbf.datasets import read_feature_table

    return read_feature_table(path)


def _intrinsics_seeds(extra: bool) -> list[bytes]:
    from rgbd_rbf.io import KINECT_V1, write_intrinsics

    tmp = _scratch() / "cam.json"
    write_intrinsics(tmp, KINECT_V1)
    return [(TEST_DATA / "images" / "camera_LOV.json").read_bytes(), tmp.read_bytes()]


def _table_seeds(extra: bool) -> list[bytes]:
    from rgbd_rbf.datasets import compute_features, load_sample_manifest

    table = compute_features(load_sample_manifest(), cache=False, progress=False)
    tmp = _scratch() / "features.csv"
    table.take(np.arange(min(len(table), 6))).save(tmp)
    return [tmp.read_bytes()]
