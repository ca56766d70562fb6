"""Build the ROS 2 message packages that no wheel offers (``vision_msgs``, ``tf2_msgs``).

The live nodes (`rgbd_rbf.ros.node`) publish ``vision_msgs/msg/Detection3DArray`` and read
``tf2_msgs/msg/TFMessage``; rclpy can only publish or subscribe a type whose package is built.
PyPI has ROS 2 Jazzy's rclpy, its common message packages and its ``rosidl`` generators as
wheels, but not these two packages, so ``make ros`` builds them here from the definitions
rgbd-rbf ships (``rgbd_rbf/ros/msg/<package>/``, field for field as upstream), with cmake and a
C compiler, and installs them into the environment's prefix beside the wheels' packages.

Run as ``python -m rgbd_rbf.ros.build_interfaces [--prefix PREFIX]`` (default: the running
interpreter's ``sys.prefix``). A package already installed with the same definitions is left
alone (a digest of its files is kept in ``share/<package>/rgbd_rbf.digest``).
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from importlib import resources
from pathlib import Path

# the interface is `python -m rgbd_rbf.ros.build_interfaces` (`make ros`)
__all__ = ["PACKAGES", "package_digest"]

#: The message packages built, in dependency order.
PACKAGES = ("vision_msgs", "tf2_msgs")
_DIGEST = "rgbd_rbf.digest"


def _definitions(package: str) -> Path:
    return Path(str(resources.files("rgbd_rbf.ros") / "msg" / package))


def package_digest(package: str) -> str:
    """SHA-256 of a shipped package's files (definitions, CMakeLists, package.xml).

    Examples
    --------
    >>> len(package_digest("vision_msgs"))
    64
    """
    sha = hashlib.sha256()
    for path in sorted(_definitions(package).iterdir()):
        sha.update(path.name.encode() + b"\0" + path.read_bytes())
    return sha.hexdigest()


def _source_tree(package: str, into: Path) -> Path:
    """Lay the package out as rosidl expects: ``CMakeLists.txt``, ``package.xml``, ``msg/``."""
    src = into / package
    (src / "msg").mkdir(parents=True)
    for path in _definitions(package).iterdir():
        target = src / "msg" / path.name if path.suffix == ".msg" else src / path.name
        shutil.copyfile(path, target)
    return src


def _run(cmd: list[str], env: dict[str, str], what: str) -> None:
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        tail = "\n".join((done.stdout + done.stderr).strip().splitlines()[-25:])
        raise SystemExit(f"{what} failed ({' '.join(cmd[:2])} …):\n{tail}")


def _environment(prefix: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(
        p for p in (str(prefix), env.get("AMENT_PREFIX_PATH", "")) if p
    )
    env["PATH"] = os.pathsep.join((str(prefix / "bin"), env.get("PATH", "")))
    lib = [str(prefix / "lib"), *map(str, prefix.glob("lib/python*/site-packages/ros_*.libs"))]
    env["LD_LIBRARY_PATH"] = os.pathsep.join([*lib, env.get("LD_LIBRARY_PATH", "")])
    return env


def build_package(package: str, prefix: Path, python: str, *, jobs: int = 2) -> bool:
    """Configure, build and install one shipped package into ``prefix``.

    Returns False when the installed package already has the shipped definitions.
    """
    stamp = prefix / "share" / package / _DIGEST
    digest = package_digest(package)
    if stamp.is_file() and stamp.read_text().strip() == digest:
        return False
    cmake = shutil.which("cmake")
    if cmake is None:
        raise SystemExit("building ROS message packages needs cmake on PATH (apt install cmake)")
    env = _environment(prefix)
    with tempfile.TemporaryDirectory(prefix=f"rgbd-rbf-{package}-") as tmp:
        src, build = _source_tree(package, Path(tmp)), Path(tmp) / "build"
        configure = [
            cmake, "-S", str(src), "-B", str(build), f"-DCMAKE_INSTALL_PREFIX={prefix}",
            f"-DCMAKE_PREFIX_PATH={prefix}", f"-DPython3_EXECUTABLE={python}",
            "-DBUILD_TESTING=OFF", "-DCMAKE_BUILD_TYPE=Release",
        ]  # fmt: skip
        _run(configure, env, f"configuring {package}")
        _run([cmake, "--build", str(build), "-j", str(jobs)], env, f"building {package}")
        _run([cmake, "--install", str(build)], env, f"installing {package}")
    stamp.write_text(digest + "\n")
    return True


def main(argv: Sequence[str] | None = None) -> int:
    """Build every package of `PACKAGES` not yet installed with the shipped definitions."""
    parser = argparse.ArgumentParser(prog="python -m rgbd_rbf.ros.build_interfaces")
    parser.add_argument("--prefix", type=Path, default=Path(sys.prefix))
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    args = parser.parse_args(argv)
    prefix = args.prefix.resolve()
    for package in PACKAGES:
        built = build_package(package, prefix, sys.executable, jobs=args.jobs)
        print(f"{package}: {'built and installed' if built else 'up to date'} in {prefix}")
    return 0


if __name__ == "__main__":  # pragma: no cover - the command line
    raise SystemExit(main())
