"""Fixtures of the tests over real DDS: a private domain on the loopback, node processes.

Each test module gets a random ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``
(nothing leaves the machine, and parallel runs do not meet). The nodes run as processes
(``python -m rgbd_rbf node …``), as a robot runs them; the test process observes them with its
own rclpy context. Without rclpy the modules skip, saying why (``make test-ros`` runs them);
with ``RGBD_RBF_ROS_TESTS=required`` (set by ``make test-ros``) a skip is a failure.
"""

from __future__ import annotations

import os
import random
import signal
import warnings
from collections.abc import Iterator

import pytest
from _live import SKIP_REASON, NodeProcess, Observer

from rgbd_rbf.ros import fastdds_profile

# rclpy's rosidl_generator_py imports lark-parser 0.12, which imports the deprecated sre_parse
# and sre_constants: imported once here with that one warning silenced (warnings are errors)
try:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "module 'sre_.*' is deprecated", DeprecationWarning)
        import rosidl_generator_py  # noqa: F401
except ImportError:  # no ROS here: the modules skip
    pass


_SKIPPED: list[str] = []


def _required() -> bool:
    return os.environ.get("RGBD_RBF_ROS_TESTS") == "required"


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    """Note every skipped test: in the ROS run nothing here may skip."""
    if report.skipped and _required():
        _SKIPPED.append(report.nodeid)


def pytest_collectreport(report: pytest.CollectReport) -> None:
    """Note a module skipped at import (no rclpy)."""
    if report.skipped and _required():
        _SKIPPED.append(report.nodeid)


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    """The ROS run fails when anything skipped (`make test-ros` sets RGBD_RBF_ROS_TESTS)."""
    if _SKIPPED:
        print(f"\nROS run: {len(_SKIPPED)} skipped, which fails it: {_SKIPPED}")
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


@pytest.fixture(scope="module")
def ros_domain() -> Iterator[dict[str, str]]:
    """The environment of this module's processes: loopback discovery, a random domain."""
    keys = ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")
    saved = {k: os.environ.get(k) for k in keys}
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(1, 101))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # whole frames in shared memory, quick resends: a loaded machine loses no frame for seconds
    os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
    yield dict(os.environ)
    for key, value in saved.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="module")
def observer(ros_domain) -> Iterator[object]:
    """An rclpy node of the test process (its own context), spun by `Observer.spin_until`."""
    rclpy = pytest.importorskip("rclpy", reason=SKIP_REASON)
    obs = Observer(rclpy)
    yield obs
    obs.close()


@pytest.fixture(scope="module")
def start_node(ros_domain, tmp_path_factory):
    """Start node processes; every one still running at the end is stopped."""
    started: list[NodeProcess] = []
    folder = tmp_path_factory.mktemp("node-logs")

    def start(args: list[str]) -> NodeProcess:
        proc = NodeProcess(args, dict(os.environ), folder / f"node{len(started)}.log")
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.alive():
            proc.stop(signal.SIGKILL)
