"""``node`` and ``fuse-node``: the live ROS 2 nodes (need ``make ros`` or a system ROS 2).

Everything after ``--ros-args`` goes to ROS as it is (remapping ``-r``, parameters ``-p``,
``--params-file``, ``--log-level``).
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any, NoReturn

from ._common import EXIT_CODES
from ._paths import PathRoles


def register(sub: Any) -> None:
    """Add the ``node`` and ``fuse-node`` subcommands."""
    p = sub.add_parser(
        "node",
        help="ROS 2 node 'rgbd_rbf': recognize color/image + depth/image, publish detections",
        epilog="ROS arguments follow --ros-args, e.g.\n"
        "  --ros-args -r color/image:=/camera/color/image_raw -p fixed_frame:=odom\n"
        "(parameters: see docs/robots.md)\n\n" + EXIT_CODES,
    )
    p.add_argument("-m", "--model", default="", metavar="MODEL", help="the model parameter")
    p.set_defaults(func=cmd_node, paths=PathRoles(inputs=("model",)))
    f = sub.add_parser(
        "fuse-node",
        help="ROS 2 node 'rgbd_rbf_fusion': fuse several robots' detections in one fixed frame",
        epilog="e.g. --ros-args -p robots:=[robot1,robot2] -p fixed_frame:=map\n\n" + EXIT_CODES,
    )
    f.add_argument("-m", "--model", default="", metavar="MODEL", help="for its class names")
    f.set_defaults(func=cmd_fuse_node, paths=PathRoles(inputs=("model",)))


def cmd_node(args: argparse.Namespace) -> int:
    """Run ``rgbd_rbf`` until SIGINT / SIGTERM."""
    from rgbd_rbf.ros.node import run_node

    return _exit_now(run_node(args.model, getattr(args, "ros_args", [])))


def cmd_fuse_node(args: argparse.Namespace) -> int:
    """Run ``rgbd_rbf_fusion`` until SIGINT / SIGTERM."""
    from rgbd_rbf.ros.fuse_node import run_fuse_node

    return _exit_now(run_fuse_node(args.model, getattr(args, "ros_args", [])))


def _exit_now(code: int) -> NoReturn:
    """End the process as soon as the node has shut down cleanly (its context closed).

    The DDS library's exit-time teardown takes about a second more, and a node must stop
    within one of SIGINT / SIGTERM; nothing is left to write by then.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
