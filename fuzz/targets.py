"""One-input fuzz targets for every rgbd-rbf reader, and their seed corpora.

Each target is a function ``one_input(data: bytes) -> None`` that writes ``data`` to a file (in
a private scratch folder, on ``/dev/shm`` when it exists) and calls a reader on it. The target
lets through only what the project documents: :class:`rgbd_rbf.errors.RGBDRBFError` (the
``FileFormatError`` / ``ModelFileError`` / ``InputError`` family) and ``FileNotFoundError``.
Anything else escapes and is a crash — atheris (``fuzz/run.py``) and the smoke test
(``tests/reliability/test_fuzz_smoke.py``) both call these same functions.

Seeds are built from the real files shipped in ``tests/data`` (always) and, for the long runs,
from ``../shared/data`` (``extra=True``): small real files as they are, and crops / point
subsets of large real captures rewritten in every encoding the reader accepts, so that the
fuzzer starts from every code path while keeping inputs small (fast executions).
"""

from __future__ import annotations

import atexit
import io
import re
import shutil
import struct
import sys
import tempfile
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
TEST_DATA = REPO / "tests" / "data"
SHARED_DATA = REPO.parent / "shared" / "data"

# What a reader may raise: the project's documented errors, and a missing file.
_ALLOWED: tuple[type[BaseException], ...] = ()


def allowed_errors() -> tuple[type[BaseException], ...]:
    """Return the exception types a reader is documented to raise."""
    global _ALLOWED
    if not _ALLOWED:
        from rgbd_rbf.errors import RGBDRBFError

        _ALLOWED = (RGBDRBFError, FileNotFoundError)
    return _ALLOWED


def _scratch() -> Path:
    root = Path("/dev/shm") if Path("/dev/shm").is_dir() else None
    path = Path(tempfile.mkdtemp(prefix="rgbd-rbf-fuzz-", dir=root))
    # removed when the process exits normally (the test suite, smoke runs); libFuzzer ends
    # atheris runs with exit() from C, which may skip this: those leave their folders
    atexit.register(shutil.rmtree, path, ignore_errors=True)
    return path


@dataclass
class Target:
    """A reader under fuzzing: its name, its one-input function and its seed builder."""

    name: str
    one_input: Callable[[bytes], None]
    seeds: Callable[[bool], list[bytes]]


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
        mask = "optional" if data[0] & 1 else "require"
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
    variants = ({}, {"groups": [[0, 1, 2], list(range(3, 12))]},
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

        np.savez(self.path, **{**self.arrays, "header": np.frombuffer(data, dtype=np.uint8)})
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


# --------------------------------------------------------------------------- bags

_SAMPLE_DESK = REPO / "src/rgbd_rbf/datasets/sample/uw-scenes-v1/rgbd-dataset/desk/desk_1"


class _Bag:
    """A whole ROS 1 ``.bag`` file (RealSense recordings before librealsense 2.57 too)."""

    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.bag"

    def __call__(self, data: bytes) -> None:
        self.path.write_bytes(data)
        _read_all_frames(self.path)


def _read_all_frames(path: Path) -> None:
    """Read every frame of a recording, checking each; only documented errors pass."""
    from rgbd_rbf.io import read_bag_frames

    try:
        for stamp, frame in read_bag_frames(path):
            assert isinstance(stamp, float)
            assert frame.depth.dtype == np.float32 and frame.depth.ndim == 2
            if frame.color is not None:
                assert frame.color.dtype == np.uint8
                assert frame.color.shape == (*frame.depth.shape, 3)
    except allowed_errors():
        return


class _BagMcap:
    """A ROS 2 bag folder: the payload (after a first byte) is its ``.mcap`` storage file.

    The first byte picks the folder's ``metadata.yaml`` among those of the seeds (one per
    topic layout: the metadata lists the topics and their types, the storage file holds the
    schemas and messages), so that a mutated storage file is read against real metadata.
    """

    def __init__(self) -> None:
        self.folder = _scratch()
        self.layouts = _MCAP_LAYOUTS or _mcap_layouts()

    def __call__(self, data: bytes) -> None:
        if not data:
            return
        (self.folder / "metadata.yaml").write_text(self.layouts[data[0] % len(self.layouts)])
        (self.folder / "fuzz.mcap").write_bytes(data[1:])
        _read_all_frames(self.folder)


class _BagDb3:
    """A bare rosbag2 sqlite3 ``.db3`` file, as librealsense ≥ 2.57 records them.

    ``io._db3`` builds the bag's metadata from the file's own tables, so both the metadata
    path and rosbags' sqlite3 storage (messages, the ``message_definitions`` table) are fuzzed.
    """

    def __init__(self) -> None:
        self.path = _scratch() / "fuzz.db3"

    def __call__(self, data: bytes) -> None:
        self.path.write_bytes(data)
        _read_all_frames(self.path)


def _bag_frames(numbers: tuple[int, ...]) -> list:
    """18 × 24 crops of the shipped sample's real desk_1 frames, as the test bag writer wants."""
    from PIL import Image

    sys.path.insert(0, str(REPO / "tests"))
    from _bag_writer import RawFrame

    crop = (slice(200, 218), slice(300, 324))  # the desk top and an object edge: real depth
    frames = []
    for i, n in enumerate(numbers):
        with Image.open(_SAMPLE_DESK / f"desk_1_{n}_depth.png") as image:
            depth = np.asarray(image).astype(np.uint16)[crop]
        with Image.open(_SAMPLE_DESK / f"desk_1_{n}.png") as image:
            rgb = np.asarray(image.convert("RGB"), dtype=np.uint8)[crop]
        frames.append(RawFrame(1_000_000_000 + i * 33_333_333, depth.copy(), rgb.copy()))
    return frames


# the recordings each storage's seeds are written as (tests/_bag_writer.write_bag options)
_ROS1_VARIANTS: list[dict[str, object]] = [
    {},
    {"topics": "realsense", "depth_units": 0.001},
    {"color_encoding": "bgr8", "depth_encoding": "32FC1"},
    {"color_offset_ns": 5_000_000},
]
_ROS2_VARIANTS: list[dict[str, object]] = [
    *_ROS1_VARIANTS,
    {"compressed": "png"},
    {"compressed": "jpeg", "topics": "realsense", "depth_units": 0.0001},
    {"color_frame_id": "color"},  # not registered, no extrinsics: refused
]


def _written_bags(storage: str, extra: bool) -> list[Path]:
    """Small bags of real frames written by rosbags' own writer, one per variant."""
    sys.path.insert(0, str(REPO / "tests"))
    from _bag_writer import REALSENSE_TOPICS, ROS_TOPICS, write_bag

    frames = _bag_frames((25, 29, 61, 65) if extra else (25, 29))
    variants = _ROS1_VARIANTS if storage == "ros1" else _ROS2_VARIANTS
    folder = _scratch()
    paths = []
    for i, options in enumerate(variants):
        options = dict(options)
        options["topics"] = REALSENSE_TOPICS if options.get("topics") else ROS_TOPICS
        name = f"seed{i}.bag" if storage == "ros1" else f"seed{i}"
        paths.append(write_bag(folder / name, frames, storage=storage, **options))
    return paths


def _bag_seeds(extra: bool) -> list[bytes]:
    """Small ROS 1 bags of real frames: ROS and RealSense topic layouts, every encoding."""
    return [path.read_bytes() for path in _written_bags("ros1", extra)]


def _mcap_files(extra: bool) -> list[tuple[str, bytes]]:
    """(metadata.yaml text, .mcap bytes) of each written ROS 2 MCAP seed bag."""
    out = []
    for folder in _written_bags("mcap", extra):
        (storage,) = folder.glob("*.mcap")
        meta = (folder / "metadata.yaml").read_text()
        # the storage file is renamed fuzz.mcap in the fuzzing folder
        out.append((meta.replace(storage.name, "fuzz.mcap"), storage.read_bytes()))
    return out


# the distinct metadata.yaml texts of the MCAP seeds, in the order seeds are built (the short
# seeds first, then the long runs' 4-frame ones): shared by the target and its seeds
_MCAP_LAYOUTS: list[str] = []


def _mcap_layouts() -> list[str]:
    for extra in (False, True):
        for meta, _ in _mcap_files(extra):
            if meta not in _MCAP_LAYOUTS:
                _MCAP_LAYOUTS.append(meta)
    return _MCAP_LAYOUTS


def _mcap_seeds(extra: bool) -> list[bytes]:
    layouts = _mcap_layouts()
    return [bytes([layouts.index(meta)]) + raw for meta, raw in _mcap_files(extra)]


def _db3_seeds(extra: bool) -> list[bytes]:
    """Return the written sqlite3 seed bags' ``.db3`` files and the cut-down librealsense file."""
    seeds = []
    for folder in _written_bags("sqlite3", extra):
        (storage,) = folder.glob("*.db3")
        seeds.append(_compact_db3(storage))
    seeds.append(_compact_db3(_small_realsense_db3()))
    return seeds


def _compact_db3(path: Path) -> bytes:
    """Rewrite the database with 512-byte pages (sqlite's smallest, for small inputs)."""
    import sqlite3
    from contextlib import closing

    with closing(sqlite3.connect(path)) as db:
        db.execute("PRAGMA page_size = 512")
        db.execute("VACUUM")
    return path.read_bytes()


_REALSENSE_DB3 = TEST_DATA / "realsense" / "desk_rs.db3"
_RS_CROP = (slice(100, 118), slice(150, 174))  # rows, columns of the 240 × 320 recording


def _small_realsense_db3() -> Path:
    """``tests/data/realsense/desk_rs.db3`` (written by librealsense) with one 18 × 24 frame.

    Every topic keeps its first message; the two compressed images are cropped (PNG again,
    the depth's 12-byte compressedDepth header kept) and both CameraInfos say the crop's size
    and principal point, so the file still reads as a registered-by-extrinsics recording.
    """
    import sqlite3
    from contextlib import closing

    from PIL import Image
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    path = _scratch() / "rs.db3"
    shutil.copy(_REALSENSE_DB3, path)
    rows, cols = _RS_CROP
    with closing(sqlite3.connect(path)) as db:
        db.execute("DELETE FROM messages WHERE id NOT IN "
                   "(SELECT MIN(id) FROM messages GROUP BY topic_id)")  # fmt: skip
        kinds = dict(db.execute("SELECT id, type FROM topics"))
        for mid, tid, raw in list(db.execute("SELECT id, topic_id, data FROM messages")):
            msg = store.deserialize_cdr(raw, kinds[tid])
            if kinds[tid] == "sensor_msgs/msg/CompressedImage":
                blob = msg.data.tobytes()
                head = blob[: blob.index(b"\x89PNG")]
                with Image.open(io.BytesIO(blob[len(head) :])) as image:
                    image.load()
                    crop = image.crop((cols.start, rows.start, cols.stop, rows.stop))
                buf = io.BytesIO()
                crop.save(buf, format="PNG")
                msg.data = np.frombuffer(head + buf.getvalue(), dtype=np.uint8)
            elif kinds[tid] == "sensor_msgs/msg/CameraInfo":
                msg.height, msg.width = rows.stop - rows.start, cols.stop - cols.start
                msg.k, msg.p = msg.k.copy(), msg.p.copy()
                msg.k[2] -= cols.start
                msg.k[5] -= rows.start
                msg.p[2] -= cols.start
                msg.p[6] -= rows.start
            else:
                continue
            data = bytes(store.serialize_cdr(msg, kinds[tid]))
            db.execute("UPDATE messages SET data = ? WHERE id = ?", (data, mid))
        db.commit()
    return path


def speed_up_rosbags() -> None:
    """Memoize rosbags' pure code-generation steps, for the ``bag*`` fuzz targets only.

    Profiled uninstrumented, a seed bag took ~68 ms to read, 85 % of it in rosbags parsing
    the message definitions a bag embeds (its PEG parser) and generating, ``compile``-ing and
    ``exec``-ing Python source for the types and their (de)serializers — anew for every bag,
    as each reader gets a fresh type store. For the same text these give the same result, so
    the harness caches them: ``get_types_from_msg`` / ``get_types_from_idl`` by their
    arguments (successes only: a failing text is parsed again every time), and the ``exec``
    of generated source by the source text (the names it defined are copied into the new
    module). A mutated definition is a new text and takes the real path. Seeds read ~7×
    faster, mutated inputs ~6×. ROS 2 bags: rosbags reads ``metadata.yaml`` with ruamel's
    pure-Python YAML parser (~30 ms, most of an MCAP input's time); its ``load`` is memoized
    by the text too (a deep copy is returned each time).
    """
    import builtins
    import copy
    import functools

    import rosbags.highlevel.anyreader as anyreader
    import rosbags.rosbag2.reader as bag2_reader
    import rosbags.serde.utils as serde_utils
    import rosbags.typesys as typesys
    import rosbags.typesys.store as store

    if getattr(store, "exec", None) is not None:
        return  # installed already
    real_exec = builtins.exec
    cache: dict[str, dict[str, object]] = {}

    def cached_exec(code: object, namespace: dict[str, object] | None = None) -> None:
        if not isinstance(code, str) or namespace is None:
            real_exec(code, namespace)  # type: ignore[arg-type]
            return
        defined = cache.get(code)
        if defined is None:
            before = set(namespace)
            real_exec(code, namespace)
            defined = {k: v for k, v in namespace.items() if k not in before}
            if len(cache) >= 4096:
                cache.clear()
            cache[code] = defined
        else:
            namespace.update(defined)

    class CachedYAML:
        """rosbags' ``YAML(typ="safe")`` whose ``load`` is memoized by the text (deep copies)."""

        def __init__(self, **options: object) -> None:
            self.options = options

        def load(self, text: str) -> object:
            key = (text, tuple(sorted(self.options.items())))
            if key not in yaml_cache:
                if len(yaml_cache) >= 4096:
                    yaml_cache.clear()
                yaml_cache[key] = real_yaml(**self.options).load(text)
            return copy.deepcopy(yaml_cache[key])

    real_yaml = bag2_reader.YAML
    yaml_cache: dict[tuple[str, tuple[tuple[str, object], ...]], object] = {}
    bag2_reader.YAML = CachedYAML  # type: ignore[attr-defined,misc]
    serde_utils.exec = cached_exec  # type: ignore[attr-defined]
    store.exec = cached_exec  # type: ignore[attr-defined]
    # the names AnyReader calls, and rosbags.typesys' own (io._bagfile checks the type names
    # on rosbags' parse of the definitions before AnyReader parses them again)
    from_msg = functools.lru_cache(4096)(anyreader.get_types_from_msg)
    from_idl = functools.lru_cache(4096)(anyreader.get_types_from_idl)
    anyreader.get_types_from_msg = typesys.get_types_from_msg = from_msg  # type: ignore[assignment]
    anyreader.get_types_from_idl = typesys.get_types_from_idl = from_idl  # type: ignore[assignment]


# ------------------------------------------------------------- rosbags' definitions → code


class InjectedCode(BaseException):
    """rosbags was about to ``exec`` generated source that does more than define types."""


class ReboundName(Exception):
    """rosbags' generated source binds a name its own module uses (``T``, ``dataclass``...)."""


# the names rosbags' generated type module itself binds or uses (typesys/codegen.py)
_MODULE_NAMES = {"annotations", "dataclass", "TYPE_CHECKING", "T", "ClassVar", "np", "Typesdict",
                 "FIELDDEFS", "base"}  # fmt: skip


# what rosbags' generated type modules and (de)serializers call: every call in the code it
# generates for all its built-in ROS 1 Noetic and ROS 2 Humble types (collected by running it)
_CALLS = {
    "SerdeError", "append", "bytes", "byteswap", "check_sequence", "check_string", "cls",
    "decode", "deserialize_cdr_be", "deserialize_cdr_le", "deserialize_ros1", "encode",
    "frombuffer", "func", "get_msgdef", "len", "memoryview", "range", "view",
}  # fmt: skip
_PACK_CALL = re.compile(r"(un)?pack_[a-z0-9]+_(le|be)")


def _check_generated(code: str) -> None:
    """Raise :class:`InjectedCode` unless ``code`` only defines types and functions.

    Module level: imports, ``if TYPE_CHECKING:`` blocks, ``@dataclass`` classes without
    bases whose bodies are a docstring and annotated fields with constant values, plain
    function definitions, assignments of literals. Anywhere: only the calls rosbags' code
    generators write (``_CALLS``), and no name a bag could have smuggled in.
    """
    import ast

    try:
        tree = ast.parse(code)
    except SyntaxError as err:
        raise InjectedCode(f"generated source does not parse: {err}") from err
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and node.name in _MODULE_NAMES:
            raise ReboundName(f"class {node.name} rebinds a name of the generated module")
        if isinstance(node, ast.ClassDef):
            decorators = [ast.unparse(d) for d in node.decorator_list]
            if node.bases or node.keywords or decorators != ["dataclass"]:
                raise InjectedCode(f"class {node.name}: bases/decorators {decorators}")
            for item in node.body:
                ok = isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name)
                ok = ok or (isinstance(item, ast.Expr) and isinstance(item.value, ast.Constant))
                if not ok:
                    raise InjectedCode(f"class {node.name} body: {ast.unparse(item)[:80]}")
        elif not isinstance(
            node, ast.Import | ast.ImportFrom | ast.If | ast.FunctionDef | ast.Assign
            | ast.AnnAssign | ast.Expr,
        ):  # fmt: skip
            raise InjectedCode(f"module statement {ast.unparse(node)[:80]}")
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", None)
            if name not in _CALLS and not _PACK_CALL.fullmatch(str(name)):
                raise InjectedCode(f"call of {ast.unparse(func)[:80]}")


class _RosbagsDefinition:
    """rosbags' path from an embedded message definition to ``exec``-ed Python, examined.

    Not a reader target: it calls rosbags' own functions as ``AnyReader.open`` does on a
    bag's definitions (``get_types_from_msg`` / ``get_types_from_idl``, then
    ``Typestore.register``, then each type's serializers), the payload being the definition
    text (first byte: ``ros2msg`` or ``ros2idl``). Every source rosbags ``exec``s is checked
    by :func:`_check_generated` first: code beyond type and function definitions
    (:class:`InjectedCode`) is always a crash. A TypesysError is rosbags refusing the text; any
    other error while rosbags generates code (a :class:`ReboundName` too) is a crash only if
    every type name passed ``io._bagfile``'s check, which refuses the others before rosbags
    sees them.
    """

    def __call__(self, data: bytes) -> None:
        """Examine one definition with rosbags' ``exec`` checked (restored afterwards)."""
        import builtins

        import rosbags.serde.utils as serde_utils
        import rosbags.typesys.store as store

        real_exec = builtins.exec

        def checked_exec(code: object, namespace: dict[str, object] | None = None) -> None:
            if isinstance(code, str):
                _check_generated(code)
            real_exec(code, namespace)  # type: ignore[arg-type]

        saved = {m: m.__dict__.get("exec") for m in (serde_utils, store)}
        for module in saved:
            module.exec = checked_exec  # type: ignore[attr-defined]
        try:
            self._examine(data)
        finally:
            for module, value in saved.items():
                if value is None:
                    del module.exec  # type: ignore[attr-defined]
                else:
                    module.exec = value  # type: ignore[attr-defined]

    def _examine(self, data: bytes) -> None:
        from rosbags.typesys import (
            Stores,
            TypesysError,
            get_types_from_idl,
            get_types_from_msg,
            get_typestore,
        )

        from rgbd_rbf.io._bagfile import _TYPE_NAME, _reader_errors, _referenced

        if not data:
            return
        try:
            text = data[1:].decode()
        except UnicodeDecodeError:
            return  # rosbags' storages hand it str: MCAP and sqlite3 decode first
        try:
            if data[0] & 1:
                typs = get_types_from_idl(text)
            else:
                typs = get_types_from_msg(text, "sensor_msgs/msg/Image")
        except TypesysError:
            return
        except RecursionError:
            return  # rosbags' recursive-descent parser on deeply nested text (a DoS, noted)
        names = set(typs)
        for _, (_, fields) in typs.items():
            names.update(_referenced(desc) for _, desc in fields)
        names.discard("")
        store = get_typestore(Stores.EMPTY)
        try:
            store.register(typs)
            for name in typs:
                store.get_msgdef(name)
        except (TypesysError, *_reader_errors()):
            return  # what io._bagfile turns into FileFormatError around rosbags' calls
        except Exception:  # ReboundName too; InjectedCode (a BaseException) always escapes
            if all(_TYPE_NAME.fullmatch(n) for n in names):
                raise  # reachable through read_bag_frames despite the name check
            return


def _definition_seeds(extra: bool) -> list[bytes]:
    """Return the definitions rosbags' writer embeds in the seed bags (msg), and IDL ones."""
    import sqlite3
    from contextlib import closing

    seeds = []
    for folder in _written_bags("sqlite3", False)[:1] + _written_bags("sqlite3", False)[4:5]:
        (storage,) = folder.glob("*.db3")
        with closing(sqlite3.connect(storage)) as db:
            rows = db.execute("SELECT encoded_message_definition FROM message_definitions")
            seeds += [b"\x00" + text.encode() for (text,) in rows]
    idl = (
        "module builtin_interfaces { module msg { struct Time { int32 sec; uint32 nanosec; };"
        " }; };\nmodule std_msgs { module msg { struct Header {"
        " builtin_interfaces::msg::Time stamp; string frame_id; }; }; };\n"
        "module sensor_msgs { module msg { module Image_Constants { const uint8 BIG = 1; };"
        " struct Image { std_msgs::msg::Header header; uint32 height; uint32 width;"
        " string<8> encoding; sequence<uint8, 16> data; double k[9]; }; }; };"
    )
    seeds += [b"\x01" + idl.encode(), b"\x01struct T { long x; };"]
    return sorted(set(seeds))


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


# --------------------------------------------------------------------------- mutations


def mutate(data: bytes, rng: np.random.Generator, seeds: list[bytes]) -> bytes:
    """One random mutation in libFuzzer's spirit (no coverage feedback), for the smoke test."""
    buf = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        op = int(rng.integers(0, 8))
        n = len(buf)
        if op == 0 and n:  # flip a bit
            i = int(rng.integers(0, n))
            buf[i] ^= 1 << int(rng.integers(0, 8))
        elif op == 1 and n:  # random byte
            buf[int(rng.integers(0, n))] = int(rng.integers(0, 256))
        elif op == 2 and n:  # truncate
            del buf[int(rng.integers(0, n)) :]
        elif op == 3 and n:  # delete a chunk
            i = int(rng.integers(0, n))
            del buf[i : i + int(rng.integers(1, 64))]
        elif op == 4:  # insert random bytes
            i = int(rng.integers(0, n + 1))
            buf[i:i] = rng.integers(0, 256, int(rng.integers(1, 16)), dtype=np.uint8).tobytes()
        elif op == 5 and n >= 4:  # an interesting 32-bit integer
            i = int(rng.integers(0, n - 3))
            value = int(rng.choice([0, 1, 0x7FFFFFFF, 0xFFFFFFFF, 0x80000000, 65535, 1 << 20]))
            buf[i : i + 4] = struct.pack("<I", value)
        elif op == 6:  # a number in a text header made huge, negative or odd
            _mutate_number(buf, rng)
        elif op == 7 and seeds:  # splice with another seed
            other = seeds[int(rng.integers(0, len(seeds)))]
            i, j = int(rng.integers(0, n + 1)), int(rng.integers(0, len(other) + 1))
            buf = buf[:i] + bytearray(other[j:])
    return bytes(buf)


def _mutate_number(buf: bytearray, rng: np.random.Generator) -> None:
    head = bytes(buf[:4096])
    starts = [i for i in range(len(head)) if head[i : i + 1].isdigit()
              and (i == 0 or not head[i - 1 : i].isdigit())]  # fmt: skip
    if not starts:
        return
    i = starts[int(rng.integers(0, len(starts)))]
    j = i
    while j < len(buf) and buf[j : j + 1].isdigit():
        j += 1
    choice = [b"1000000000000", b"0", b"-1", b"4294967297", b"99999", b"1e9", b"nan"]
    buf[i:j] = choice[int(rng.integers(0, len(choice)))]


def zip_members(data: bytes) -> list[str]:
    """Names in a zip archive (helper for the model corpus), [] when not a zip."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            return zf.namelist()
    except zipfile.BadZipFile:
        return []
