"""What the ROS tools (sph_ctl, sph_resize, sph_listen, sph_demo) share.

Each parses its own options after rclpy.utilities.remove_ros_args, so `--ros-args ...` still
reaches rclpy (remapping, namespaces, parameters).
"""
from __future__ import annotations

import argparse
import sys
import time

from rclpy.executors import ExternalShutdownException

from sph_ros.bridge import compat
from sph_ros.bridge.parameters import without_ros_args


def parse_options(parser: argparse.ArgumentParser, args) -> argparse.Namespace:
    """The tool's own options from `args` (default sys.argv, program name first), without the
    ROS arguments, which rclpy.init receives untouched."""
    argv = sys.argv if args is None else list(args)
    try:
        return parser.parse_args(without_ros_args(argv)[1:])
    except ValueError as e:
        parser.error(str(e))


def spin_until(executor, done, timeout: float, poll: float = 0.05) -> bool:
    """Spin until done() is true or `timeout` seconds pass; returns done()."""
    end = time.monotonic() + timeout
    while not done() and time.monotonic() < end:
        executor.spin_once(timeout_sec=poll)
    return done()


def run_node_tool(make_node, run, opts, args, interrupted: int) -> int:
    """rclpy.init, one node on a single-threaded executor, run(node, executor, opts); Ctrl-C or
    an external shutdown returns `interrupted`."""
    try:
        with compat.initialised(args), compat.destroyed(make_node()) as node, \
                compat.executor(node) as executor:
            return run(node, executor, opts)
    except (KeyboardInterrupt, ExternalShutdownException):
        return interrupted
