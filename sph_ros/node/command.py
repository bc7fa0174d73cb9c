"""sph_node's command line: --help, --print-params, --params-file, then the node until a signal.

main() runs it and returns the exit status; run(), the console script, leaves at once after it.
"""
from __future__ import annotations

import argparse
import os
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

from sph_ros.bridge import body_parameters, compat
from sph_ros.bridge.parameters import PARAMS_FILE, SPECS, ros_type_name, without_ros_args
from sph_ros.node import sim_node
from sph_ros.node.parameters import StartupError
from sph_ros.node.sim_node import SphSim


def help_text() -> str:
    """What `sph_node --help` prints: the interface, every parameter, how to set them."""
    def row(s):
        default = list(s.default) if s.array_of is not None else s.default
        return (f"  {s.name} ({ros_type_name(s.ros_type)}, default {default!r}, {s.when}): "
                f"{s.doc}; {s.describe_range()}")
    rows = [row(s) for s in SPECS.values()]
    rows += ["", "each body named in bodies (NAME standing for its name):"]
    rows += [row(s) for s in body_parameters.field_specs("NAME")]
    head, interface = sim_node.__doc__.split("\n\n")[:2]
    return "\n".join([
        "usage: sph_node [--help] [--print-params] [--params-file FILE] [--ros-args ...]",
        "", head, "", interface, "",
        "options:",
        "  -h, --help            this text, then exit",
        "  --print-params        print the packaged parameter file (YAML), then exit",
        "  --params-file FILE    read parameters from FILE (same as --ros-args --params-file)",
        "",
        "parameters: -p NAME:=VALUE after --ros-args, or while running `sph_ctl set NAME VALUE`",
        "(live: next frame; reset: on ~/reset; startup: read-only once running). Doubles need",
        "a decimal point (1.0, not 1).",
        *rows,
        "",
        "examples:",
        "  sph_node --ros-args -p dx:=0.04 -p rerun:=save:run.rrd",
        "  sph_node --print-params > my.yaml && sph_node --params-file my.yaml",
        "  sph_node --ros-args -r __ns:=/tank1 -p use_sim_time:=true",
    ])


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sph_node", add_help=False)
    p.add_argument("-h", "--help", action="store_true")
    p.add_argument("--print-params", action="store_true")
    p.add_argument("--params-file", metavar="FILE")
    return p


def parse_arguments(argv: list[str]):
    """The node's own options (outside the ROS arguments) and the arguments for rclpy.init."""
    opts, unknown = build_parser().parse_known_args(_without_ros_args(argv)[1:])
    if unknown:
        raise StartupError(f"unknown option(s) {' '.join(unknown)}; see sph_node --help")
    ros_args = list(argv)
    if opts.params_file:
        if not os.path.isfile(opts.params_file):
            raise StartupError(f"--params-file {opts.params_file}: no such file")
        ros_args += ["--ros-args", "--params-file", opts.params_file]
        _without_ros_args(ros_args)   # the file parses, or rclpy.init would fail on it
    return opts, ros_args


def _without_ros_args(argv: list[str]) -> list[str]:
    try:
        return without_ros_args(argv)
    except ValueError as e:
        raise StartupError(str(e)) from None


def _spin(node: SphSim) -> None:
    try:
        rclpy.spin(node)
    except (_rclpy.RCLError, RuntimeError):
        # a signal can shut the context down while the executor waits or takes: it then fails
        # to build its wait set (RCLError) or to take a message ("Unable to convert call
        # argument", RuntimeError; each seen in the process tests). That is a shutdown, not an
        # error, once the context is no longer ok.
        if node.context.ok():
            raise


def interrupted(error: BaseException) -> bool:
    """Whether `error` is a Ctrl-C in disguise: a KeyboardInterrupt raised while numba's
    compiled code called back into Python (it then returns with the exception set, which
    Python reports as a SystemError caused by it; seen in the process tests)."""
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return True
        error = error.__cause__ or error.__context__
    return False


def main(args=None) -> int:
    argv = sys.argv if args is None else list(args)
    try:
        opts, ros_args = parse_arguments(argv)
    except StartupError as e:
        print(f"sph_node: {e}", file=sys.stderr)
        return 2
    if opts.help:
        print(help_text())
        return 0
    if opts.print_params:
        print(f"# {PARAMS_FILE}")
        print(PARAMS_FILE.read_text(), end="")
        return 0
    node = None
    try:
        with compat.initialised(ros_args):
            try:
                node = SphSim()
            except StartupError as e:
                print(f"sph_node: {e}", file=sys.stderr)
                return 2
            except _rclpy.RCLError:   # a signal between its last check and a publisher
                if rclpy.ok():
                    raise
                raise ExternalShutdownException() from None
            with compat.destroyed(node):
                _spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except SystemError as e:
        if not interrupted(e):
            raise
    if node is None:
        print("sph_node: stopped while starting (preparing the solver or opening the "
              "recording); nothing was recorded")
    elif node.recorder is not None and node.recorder.kind == "save":
        print(f"sph_node: recording finalised in {node.recorder.target}")
    return 0


def run() -> None:
    """The console script: main(), then leave at once. Everything is closed by then (node,
    recording, ROS); the interpreter's own teardown of what numba, rerun and rclpy loaded took
    seconds more on a busy 2-core machine (and waits for a compile still running on a worker
    thread), which a Ctrl-C should not wait for."""
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
