"""PCL's supervoxels + LCCP as a comparison method for the segmentation benchmarks.

A small C++ program (``benchmarks/pcl_lccp/lccp_harness.cpp`` in the repository) is built
with the system's g++ against PCL 1.13's headers (Debian ``libpcl-dev``) and fed frames
through files in a work folder. It is a benchmark tool: nothing in the package needs PCL.

Examples
--------
>>> from pathlib import Path
>>> pcl_lccp_available(Path("/nonexistent/pcl"))
False
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from rgbd_rbf.errors import BuildError, InputError

__all__ = ["LccpHarness", "pcl_lccp_available"]

#: Where Debian's ``libpcl-dev`` puts PCL 1.13's headers.
PCL_INCLUDE = Path("/usr/include/pcl-1.13")
#: PCL libraries the harness links.
PCL_LIBRARIES = ("segmentation", "octree", "search", "kdtree", "features", "common")


def pcl_lccp_available(include: Path = PCL_INCLUDE) -> bool:
    """Whether PCL's headers and a C++ compiler are installed.

    Examples
    --------
    >>> pcl_lccp_available(Path("/nonexistent/pcl"))
    False
    """
    return include.is_dir() and shutil.which("g++") is not None


class LccpHarness:
    """The PCL harness, built once into ``workdir``, fed frames through files there.

    Parameters
    ----------
    source : Path
        The harness's C++ source.
    workdir : Path
        An existing folder for the program and the frames' files.
    include : Path, default `PCL_INCLUDE`
        PCL's header folder.

    Raises
    ------
    InputError
        When ``source`` or ``workdir`` does not exist.
    BuildError
        When g++ or PCL is missing, or the build fails (its first error line quoted).

    Examples
    --------
    >>> LccpHarness(Path("/no/harness.cpp"), Path("."))
    Traceback (most recent call last):
    ...
    rgbd_rbf.errors.InputError: /no/harness.cpp: the LCCP harness source does not exist
    """

    def __init__(self, source: Path, workdir: Path, include: Path = PCL_INCLUDE) -> None:
        if not Path(source).is_file():
            raise InputError(f"{source}: the LCCP harness source does not exist")
        if not Path(workdir).is_dir():
            raise InputError(f"{workdir}: the work folder does not exist")
        if not pcl_lccp_available(include):
            raise BuildError(
                f"PCL LCCP needs g++ and PCL's headers at {include} "
                "(apt-get install -y g++ libpcl-dev)"
            )
        self.workdir = Path(workdir)
        self.exe = self.workdir / "lccp_harness"
        cmd = [
            str(shutil.which("g++")),
            "-O2",
            "-std=c++17",
            f"-I{include}",
            "-I/usr/include/eigen3",
            str(source),
            "-o",
            str(self.exe),
            *(f"-lpcl_{m}" for m in PCL_LIBRARIES),
        ]
        done = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if done.returncode != 0:
            first = next((ln for ln in done.stderr.splitlines() if "error" in ln), done.stderr)
            raise BuildError(f"{source}: the LCCP harness did not build: {first.strip()}")

    def run(
        self,
        xyz: Sequence[NDArray[np.float32]],
        rgb: Sequence[NDArray[np.uint8]],
        valid: Sequence[NDArray[np.bool_]],
        params: Sequence[float],
        repeats: int = 1,
    ) -> tuple[list[NDArray[np.int32]], list[float]]:
        """Segment frames: ``(labels (H, W) int32 per frame, CPU ms per frame)``.

        Parameters
        ----------
        xyz : sequence of (H, W, 3) float32, metres
            Organized points per frame, NaN = none.
        rgb : sequence of (H, W, 3) uint8
            Colours per frame.
        valid : sequence of (H, W) bool
            The pixels given to PCL (e.g. off every support), with finite points.
        params : sequence of 10 numbers
            voxel, seed, colour, spatial and normal importance, concavity tolerance
            (degrees), smoothness, min segment (supervoxels), k-factor, sanity (0/1), in the
            order of PCL's ``example_lccp_segmentation``.
        repeats : int, default 1
            Runs per frame; the CPU ms are the minimum over them.

        Returns
        -------
        labels : list of (H, W) int32
            0 = no segment, else PCL's label + 1 (as the harness writes them).
        ms : list of float
            The harness's process CPU time of supervoxels + LCCP per frame, file I/O outside.

        Examples
        --------
        Where PCL is installed (building takes about half a minute, so not run here):

        >>> source = Path("benchmarks/pcl_lccp/lccp_harness.cpp")
        >>> harness = LccpHarness(source, Path("/tmp"))  # doctest: +SKIP
        >>> params = (0.0075, 0.02, 0.0, 1.0, 4.0, 20.0, 0.1, 0, 0, 1)
        >>> labels, ms = harness.run([xyz], [rgb], [valid], params)  # doctest: +SKIP
        """
        if len(params) != 10:
            raise InputError(f"params must hold the 10 LCCP parameters; got {len(params)}")
        lines, kept = [], []
        for k, (pts, col, ok) in enumerate(zip(xyz, rgb, valid, strict=True)):
            src, idx = self._write_frame(k, pts, col, ok)
            lines.append(f"{src} {self.workdir / f'out{k}.bin'}")
            kept.append(idx)
        args = [str(self.exe), *map(str, params), str(int(repeats))]
        out = subprocess.run(
            args, input="\n".join(lines), capture_output=True, text=True, check=True
        ).stdout
        ms = [float(line.split()[3]) for line in out.splitlines()]  # "IN wall n cpu"
        labels = []
        for k, (pts, idx) in enumerate(zip(xyz, kept, strict=True)):
            lab = np.zeros(pts.shape[0] * pts.shape[1], dtype=np.int32)
            lab[idx] = np.fromfile(self.workdir / f"out{k}.bin", dtype=np.int32)
            labels.append(lab.reshape(pts.shape[:2]))
        return labels, ms

    def _write_frame(
        self, k: int, xyz: NDArray[np.float32], rgb: NDArray[np.uint8], valid: NDArray[np.bool_]
    ) -> tuple[Path, NDArray[np.int64]]:
        """Write frame k's usable points as the harness reads them; return path and pixels."""
        ok = valid & np.isfinite(xyz).all(axis=2)
        idx = np.flatnonzero(ok)
        col = rgb.reshape(-1, 3)[idx].astype(np.uint32)
        rgba = (col[:, 0] << 16) | (col[:, 1] << 8) | col[:, 2] | np.uint32(255 << 24)
        rec = np.zeros(idx.size, dtype=[("p", "<f4", 3), ("c", "<u4")])
        rec["p"], rec["c"] = xyz.reshape(-1, 3)[idx], rgba
        src = self.workdir / f"in{k}.bin"
        with src.open("wb") as fh:
            fh.write(np.int32(idx.size).tobytes())
            fh.write(rec.tobytes())
        return src, idx
