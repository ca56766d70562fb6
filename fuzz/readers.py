"""Fuzz targets of the frame and object readers: PCD, PLY, depth/colour images, UW crops."""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import Literal

import numpy as np

from ._common import SHARED_DATA, TEST_DATA, _scratch, allowed_errors

# --------------------------------------------------------------------------- PCD


class _PCD:
    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.pcd"

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf.io import read_pcd

        self.path.write_bytes(data)
        try:
            cloud = read_pcd(self.path, require_points=False)
        except allowed_errors():
            return
        assert cloud.xyz.dtype == np.float32 and cloud.xyz.shape[-1] == 3


def _pcd_seeds(extra: bool) -> list[bytes]:
    from rgbd_rbf.io import PointCloud, read_pcd, write_pcd

    files = sorted((TEST_DATA / "pcd").glob("*.pcd"))
    if extra and SHARED_DATA.is_dir():
        files += sorted(SHARED_DATA.glob("pcl-test-kinect/*.pcd"))[:3]
        files += sorted(SHARED_DATA.glob("osd-mosd-pcl/learn/*.pcd"))[:1]
        files += sorted(SHARED_DATA.glob("uw-rgbd-object-pcd-cap1-tp2savi/**/*.pcd"))[:2]
    seeds: list[bytes] = []
    tmp = _scratch() / "seed.pcd"
    for f in files:
        raw = f.read_bytes()
        if len(raw) < 200_000:
            seeds.append(raw)  # a real file as it is
        cloud = read_pcd(f, require_points=False)
        # real points, small: a 6-row organized block, or the first 40 points
        if cloud.is_organized:
            r, c = cloud.height // 2, cloud.width // 2
            block = (slice(r, r + 6), slice(c, c + 8))
            fields = {k: v[block] for k, v in cloud.fields.items()}
            rgb = None if cloud.rgb is None else cloud.rgb[block]
            small = PointCloud(cloud.xyz[block], rgb, fields, cloud.viewpoint)
        else:
            fields = {k: v[:40] for k, v in cloud.fields.items()}
            rgb = None if cloud.rgb is None else cloud.rgb[:40]
            small = PointCloud(cloud.xyz[:40], rgb, fields, cloud.viewpoint)
        for kind in ("ascii", "binary", "binary_compressed"):
            write_pcd(tmp, small, data=kind)
            seeds.append(tmp.read_bytes())
    return seeds


# --------------------------------------------------------------------------- PLY


class _PLY:
    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.ply"

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf.io import read_ply

        self.path.write_bytes(data)
        try:
            cloud = read_ply(self.path, require_points=False)
        except allowed_errors():
            return
        assert cloud.xyz.dtype == np.float32 and cloud.xyz.ndim == 2


def _ply_seeds(extra: bool) -> list[bytes]:
    """Real point subsets (no PLY in ../shared/data) written as ASCII and binary PLY."""
    from rgbd_rbf.io import PointCloud, read_pcd, write_ply

    tmp = _scratch() / "seed.ply"
    seeds = []
    for name in ("milk_color.pcd", "cap_1_2_61.pcd"):
        cloud = read_pcd(TEST_DATA / "pcd" / name, require_points=False)
        flat = cloud.xyz.reshape(-1, 3)
        keep = np.flatnonzero(np.isfinite(flat).all(axis=1))[:30]
        rgb = None if cloud.rgb is None else cloud.rgb.reshape(-1, 3)[keep]
        for binary in (False, True):
            write_ply(tmp, PointCloud(flat[keep], rgb), binary=binary)
            seeds.append(tmp.read_bytes())
    # float colours and a face element: paths read_ply handles besides the writer's
    seeds.append(
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        b"property float z\nproperty float r\nproperty float g\nproperty float b\n"
        b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
        b"0 0 1 0.5 0.5 0.5\n0.1 0.2 1.5 1 0 0\n2 0 1\n"
    )
    return seeds


# --------------------------------------------------------------------------- images


def _image_call(path: Path, selector: int) -> None:
    from rgbd_rbf.io import DEPTH_ENCODINGS, read_color, read_depth, read_rgbd

    encodings = list(DEPTH_ENCODINGS)
    encoding = encodings[selector % len(encodings)]
    which = (selector // len(encodings)) % 3
    if which == 0:
        depth = read_depth(path, encoding)
        assert depth.dtype == np.float32 and depth.ndim == 2
    elif which == 1:
        color = read_color(path)
        assert color.dtype == np.uint8 and color.ndim == 3 and color.shape[2] == 3
    else:
        read_rgbd(path, path, depth_encoding=encoding)


class _Image:
    """First byte: which reader (depth / colour / rgbd) and which depth encoding."""

    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.img"

    def __call__(self, data: bytes) -> None:
        if not data:
            return
        self.path.write_bytes(data[1:])
        try:
            _image_call(self.path, data[0])
        except allowed_errors():
            return


def _image_seeds(extra: bool) -> list[bytes]:
    """Small crops of real depth/colour captures in PNG, PGM/PPM, TIFF and JPEG."""
    from PIL import Image

    from rgbd_rbf.io import DEPTH_ENCODINGS

    n_enc = len(DEPTH_ENCODINGS)
    enc = {name: i for i, name in enumerate(DEPTH_ENCODINGS)}
    sources = [
        ("000002-depth.png", "ycb"), ("TUM_depth.png", "tum"), ("SUN_depth.png", "sun"),
        ("NYU_depth.pgm", "nyu"), ("frame_20121214T142255.814212_depth.tiff", "mm"),
    ]  # fmt: skip
    seeds = []
    for name, encoding in sources:
        with Image.open(TEST_DATA / "images" / name) as image:
            image.load()
            crop = image.crop((300, 200, 324, 218))
            fmt = image.format
        buf = io.BytesIO()
        crop.save(buf, format=fmt if fmt != "MPO" else "JPEG")
        seeds.append(bytes([enc[encoding]]) + buf.getvalue())
    with Image.open(TEST_DATA / "images" / "SUN_color.jpg") as image:
        image.load()
        crop = image.convert("RGB").crop((300, 200, 324, 218))
    for fmt in ("JPEG", "PNG", "PPM", "TIFF"):
        buf = io.BytesIO()
        crop.save(buf, format=fmt)
        seeds.append(bytes([n_enc]) + buf.getvalue())  # read_color
        seeds.append(bytes([2 * n_enc]) + buf.getvalue())  # read_rgbd (fails: not depth)
    buf = io.BytesIO()
    Image.fromarray(np.linspace(0.5, 2.0, 24 * 18, dtype=np.float32).reshape(18, 24)).save(
        buf, format="TIFF"
    )
    seeds.append(bytes([enc["m"]]) + buf.getvalue())
    if extra:
        seeds.append(bytes([enc["tum"]]) + (TEST_DATA / "images" / "TUM_depth.png").read_bytes())
    return seeds


# --------------------------------------------------------------------------- UW crops

_UW_VIEW = "apple_1_1_100"
_UW_KINDS = ("crop.png", "depthcrop.png", "maskcrop.png", "loc.txt")


class _UWCrop:
    """The payload replaces one sibling of a real view; its first byte sets the mask option.

    One target per sibling (not a selector byte): libFuzzer keeps only seeds that add
    coverage, and four unchanged real files all take the same path.
    """

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.folder = _scratch()
        self.originals = {k: (TEST_DATA / "uw" / f"{_UW_VIEW}_{k}").read_bytes() for k in _UW_KINDS}
        for name, raw in self.originals.items():
            (self.folder / f"v_{name}").write_bytes(raw)

    def __call__(self, data: bytes) -> None:
        from rgbd_rbf.io import read_uw_crop

        if not data:
            return
        mask: Literal["require", "optional"] = "optional" if data[0] & 1 else "require"
        target = self.folder / f"v_{self.kind}"
        target.write_bytes(data[1:])
        try:
            crop = read_uw_crop(self.folder / "v_crop.png", mask=mask)
        except allowed_errors():
            return
        finally:
            target.write_bytes(self.originals[self.kind])
        assert crop.points.shape == (crop.colors.shape[0], 3)


def _uw_seeds(kind: str) -> Callable[[bool], list[bytes]]:
    def seeds(extra: bool) -> list[bytes]:
        views = [_UW_VIEW, "banana_1_1_10", "bowl_1_2_1"]
        out = []
        for view in views:  # other real views' files: same size only for the first
            path = TEST_DATA / "uw" / f"{view}_{kind}"
            if path.is_file():
                out.append(bytes([0]) + path.read_bytes())
        if kind == "loc.txt":
            out += [b"\x01300,200\n", b"\x00 1 , 1 "]
        return out

    return seeds
