"""Pinhole camera intrinsics: a frozen dataclass, the named presets, JSON files.

The pinhole model maps a camera-frame point ``(X, Y, Z)`` (metres, x right, y down, z forward)
to the pixel ``(u, v) = (fx·X/Z + cx, fy·Y/Z + cy)`` with ``u`` the column and ``v`` the row,
both 0-based. The paper (§II) uses a Kinect v1; its usual OpenNI calibration is
:data:`KINECT_V1`. The Washington RGB-D datasets use their own Kinect model,
:data:`UW_KINECT`. :data:`INTRINSICS_PRESETS` names both, and :func:`resolve_intrinsics` turns
a preset name, a JSON file or a :class:`CameraIntrinsics` into intrinsics: the one rule of the
CLI's ``--intrinsics`` and of a manifest's ``intrinsics`` column.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .._runtime.limits import check_nesting, check_range
from ..errors import FileFormatError, InputError
from ._files import atomic_write, check_readable

__all__ = [
    "INTRINSICS_PRESETS",
    "KINECT_V1",
    "UW_KINECT",
    "CameraIntrinsics",
    "read_intrinsics",
    "resolve_intrinsics",
    "write_intrinsics",
]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics of a depth (or registered RGB-D) camera.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels (> 0, finite).
    cx, cy : float
        Principal point in pixels, 0-based (column, row).
    width, height : int or None
        Image size in pixels, when known. :class:`~rgbd_rbf.io.Frame` checks it against the
        depth image.

    Examples
    --------
    >>> cam = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)
    >>> cam.matrix.tolist()
    [[525.0, 0.0, 319.5], [0.0, 525.0, 239.5], [0.0, 0.0, 1.0]]
    >>> CameraIntrinsics(-1.0, 525.0, 319.5, 239.5)
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: CameraIntrinsics: fx must be a finite number > 0, got -1.0
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int | None = None
    height: int | None = None

    def __post_init__(self) -> None:
        for name in ("fx", "fy"):
            _check_number(name, getattr(self, name), positive=True)
            check_range("focal length", getattr(self, name), f"CameraIntrinsics: {name}")
        for name in ("cx", "cy"):
            _check_number(name, getattr(self, name), positive=False)
            check_range("principal point", getattr(self, name), f"CameraIntrinsics: {name}")
        for name in ("width", "height"):
            value = getattr(self, name)
            if value is not None and (
                isinstance(value, bool) or not isinstance(value, int | np.integer) or value <= 0
            ):
                raise InputError(
                    f"CameraIntrinsics: {name} must be a positive integer or None, got {value!r}"
                )
            if value is not None:
                check_range("image size", value, f"CameraIntrinsics: {name}")

    @property
    def matrix(self) -> np.ndarray:
        """The 3×3 camera matrix ``K`` as float64."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def to_dict(self) -> dict[str, Any]:
        """Return the parameters as a plain dict (the JSON layout of :func:`write_intrinsics`).

        Examples
        --------
        >>> CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480).to_dict()
        {'fx': 525.0, 'fy': 525.0, 'cx': 319.5, 'cy': 239.5, 'width': 640, 'height': 480}
        """
        out: dict[str, Any] = {k: float(v) for k, v in asdict(self).items() if k[0] in "fc"}
        out["width"] = None if self.width is None else int(self.width)
        out["height"] = None if self.height is None else int(self.height)
        return out


def _check_number(name: str, value: object, *, positive: bool) -> None:
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    ok = ok and math.isfinite(float(value))  # type: ignore[arg-type]
    if ok and positive:
        ok = float(value) > 0  # type: ignore[arg-type]
    if not ok:
        need = "a finite number > 0" if positive else "a finite number"
        raise InputError(f"CameraIntrinsics: {name} must be {need}, got {value!r}")


#: The largest intrinsics JSON file read (bytes): a camera rig of many cameras is kilobytes.
MAX_INTRINSICS_BYTES = 16 << 20

#: Kinect v1 / OpenNI default calibration (PrimeSense), 640×480. mOSD and PCL's scene fit it
#: exactly (``../shared/data/README.md``).
KINECT_V1 = CameraIntrinsics(525.0, 525.0, 319.5, 239.5, 640, 480)

#: The Kinect model of the Washington RGB-D Object and Scenes datasets (UW's ``depthToCloud.m``):
#: f = 570.3 px, optical centre (320, 240) in UW's 1-based pixels, i.e. (319, 239) 0-based.
#: :mod:`rgbd_rbf.io.uw` back-projects its crops with these numbers.
UW_KINECT = CameraIntrinsics(570.3, 570.3, 319.0, 239.0, 640, 480)

#: Preset name → intrinsics: the names ``--intrinsics`` and a manifest's ``intrinsics``
#: column accept besides a JSON file (matched without regard to case).
INTRINSICS_PRESETS: Mapping[str, CameraIntrinsics] = MappingProxyType(
    {"kinect_v1": KINECT_V1, "uw": UW_KINECT}
)


def resolve_intrinsics(
    spec: CameraIntrinsics | str | os.PathLike[str] | None, base: Path | None = None
) -> CameraIntrinsics:
    """Return the intrinsics a preset name, a JSON file or a `CameraIntrinsics` stands for.

    Parameters
    ----------
    spec : CameraIntrinsics, str, path-like or None
        Intrinsics (returned as they are); a name of :data:`INTRINSICS_PRESETS` (any case);
        a JSON file read with :func:`read_intrinsics`; None or ``""`` for :data:`KINECT_V1`.
    base : Path, optional
        Folder a relative JSON path is relative to (a manifest's folder); default the current
        folder.

    Returns
    -------
    CameraIntrinsics

    Raises
    ------
    FileNotFoundError
        ``spec`` is neither a preset nor an existing file (the message lists the presets).
    FileFormatError
        The JSON file holds no intrinsics.

    Examples
    --------
    >>> resolve_intrinsics("uw")
    CameraIntrinsics(fx=570.3, fy=570.3, cx=319.0, cy=239.0, width=640, height=480)
    >>> resolve_intrinsics(None) == KINECT_V1
    True
    >>> resolve_intrinsics("kinect_v2")
    Traceback (most recent call last):
    ...
    FileNotFoundError: kinect_v2: no such file (intrinsics are a preset: kinect_v1, uw; ...
    """
    if isinstance(spec, CameraIntrinsics):
        return spec
    if spec is None or os.fspath(spec) == "":
        return KINECT_V1
    preset = INTRINSICS_PRESETS.get(os.fspath(spec).lower())
    if preset is not None:
        return preset
    path = Path(spec)
    path = path if path.is_absolute() or base is None else base / path
    if not os.path.lexists(path):
        raise FileNotFoundError(
            f"{path}: no such file (intrinsics are a preset: {', '.join(INTRINSICS_PRESETS)}; "
            "or a JSON file)"
        )
    return read_intrinsics(path)


def read_intrinsics(path: str | os.PathLike[str]) -> CameraIntrinsics:
    """Read camera intrinsics from a JSON file.

    Three layouts are understood:

    * ours (:func:`write_intrinsics`): ``{"fx", "fy", "cx", "cy", "width", "height"}``;
    * Open3D's ``PinholeCameraIntrinsic``: ``{"width", "height", "intrinsic_matrix": [9
      numbers]}``, the 3×3 matrix stored column-major;
    * a ``"rig"`` of cameras as in PoseCNN's ``camera.json``: the first camera's
      ``params = [fu, fv, u0, v0, ...]`` (distortion terms are ignored).

    Parameters
    ----------
    path : str or path-like
        The JSON file.

    Returns
    -------
    CameraIntrinsics

    Raises
    ------
    FileFormatError
        The file is not JSON or has none of the layouts above.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "cam.json"
    >>> _ = p.write_text(json.dumps({"width": 640, "height": 480,
    ...     "intrinsic_matrix": [525, 0, 0, 0, 525, 0, 319.5, 239.5, 1]}))
    >>> read_intrinsics(p)
    CameraIntrinsics(fx=525.0, fy=525.0, cx=319.5, cy=239.5, width=640, height=480)
    """
    p = check_readable(path, what="an intrinsics JSON file", max_bytes=MAX_INTRINSICS_BYTES)
    try:
        text = p.read_text(encoding="utf-8")
        check_nesting(text, p)  # json recurses once per level: a deep one is a RecursionError
        doc = json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise FileFormatError(p, f"not a JSON intrinsics file: {err}") from err
    if not isinstance(doc, dict):
        raise FileFormatError(p, f"expected a JSON object, got {type(doc).__name__}")
    try:
        return _from_doc(doc)
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise FileFormatError(
            p,
            "expected intrinsics as {fx, fy, cx, cy[, width, height]}, Open3D's "
            f"{{width, height, intrinsic_matrix}} or a camera rig; could not use it ({err})",
        ) from err


def _from_doc(doc: dict[str, Any]) -> CameraIntrinsics:
    if "intrinsic_matrix" in doc:
        k = [float(v) for v in doc["intrinsic_matrix"]]
        if len(k) != 9:
            raise ValueError(f"intrinsic_matrix has {len(k)} numbers, expected 9")
        # column-major: K[0,0]=k[0], K[1,1]=k[4], K[0,2]=k[6], K[1,2]=k[7]
        return CameraIntrinsics(k[0], k[4], k[6], k[7], _size(doc, "width"), _size(doc, "height"))
    if "rig" in doc:
        model = doc["rig"]["camera"][0]["camera_model"]
        fu, fv, u0, v0 = (float(v) for v in model["params"][:4])
        return CameraIntrinsics(fu, fv, u0, v0, _size(model, "width"), _size(model, "height"))
    fx, fy, cx, cy = (float(doc[k]) for k in ("fx", "fy", "cx", "cy"))
    return CameraIntrinsics(fx, fy, cx, cy, _size(doc, "width"), _size(doc, "height"))


def _size(doc: dict[str, Any], key: str) -> int | None:
    value = doc.get(key)
    if value is None:
        return None
    number = float(value)
    if not math.isfinite(number) or number != int(number):  # int(inf) would overflow
        raise ValueError(f"{key} must be an integer, got {value!r}")
    return int(number)


def write_intrinsics(path: str | os.PathLike[str], intrinsics: CameraIntrinsics) -> Path:
    """Write intrinsics as JSON (our layout), atomically.

    Parameters
    ----------
    path : str or path-like
        Destination ``.json`` file.
    intrinsics : CameraIntrinsics
        What to write.

    Returns
    -------
    pathlib.Path
        The written file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "kinect.json"
    >>> _ = write_intrinsics(p, KINECT_V1)
    >>> read_intrinsics(p) == KINECT_V1
    True
    """
    if not isinstance(intrinsics, CameraIntrinsics):
        raise InputError(
            f"write_intrinsics: intrinsics must be a CameraIntrinsics, "
            f"got {type(intrinsics).__name__}"
        )
    text = json.dumps(intrinsics.to_dict(), indent=2) + "\n"
    return atomic_write(path, lambda f: f.write(text.encode("utf-8")))
