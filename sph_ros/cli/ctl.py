"""sph_ctl: control a running sph_node without the ros2 CLI.

    sph_ctl pause | resume | step | reset     call the node's services
    sph_ctl get NAME                          one parameter's value
    sph_ctl set NAME VALUE                    change a parameter (the node says when it applies)
    sph_ctl params                            every parameter: value, allowed range, when it applies
    sph_ctl status                            the node's latest /diagnostics
    sph_ctl watch SECONDS                     its real-time factor each second, then a summary

Exit status: 0 done, 1 the node refused or did not answer within --timeout, 2 a usage error.
"""
from __future__ import annotations

import argparse
import sys

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.node import Node
from std_srvs.srv import SetBool, Trigger

from sph_ros.bridge.diagnostics import status_name
from sph_ros.options import ToolParser, positive
from sph_ros.cli.rostools import parse_options, run_node_tool, spin_until

SERVICES = {   # command -> (service, type, request)
    "pause": ("pause", SetBool, lambda: SetBool.Request(data=True)),
    "resume": ("pause", SetBool, lambda: SetBool.Request(data=False)),
    "step": ("step", Trigger, Trigger.Request),
    "reset": ("reset", Trigger, Trigger.Request),
}
LEVELS = {DiagnosticStatus.OK: "OK", DiagnosticStatus.WARN: "WARN",
          DiagnosticStatus.ERROR: "ERROR", DiagnosticStatus.STALE: "STALE"}
TYPE_NAMES = {ParameterType.PARAMETER_BOOL: "bool", ParameterType.PARAMETER_INTEGER: "integer",
              ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
              ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
              ParameterType.PARAMETER_STRING_ARRAY: "string array"}


class NoAnswer(RuntimeError):
    """The node did not answer in time."""


class Refused(RuntimeError):
    """The node answered no."""


def build_parser() -> argparse.ArgumentParser:
    p = ToolParser(prog="sph_ctl", description=__doc__.split("\n\n")[0],
                                epilog=__doc__.split("\n\n", 1)[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--node", default="sph_sim", metavar="NAME",
                   help="the node: a fully qualified name (/tank1/sph_sim), or one relative "
                        "to this tool's namespace (default: sph_sim, so `--ros-args -r "
                        "__ns:=/tank1` reaches /tank1/sph_sim)")
    p.add_argument("--timeout", type=positive, default=5.0, metavar="SECONDS",
                   help="how long to wait for the node to answer (default: 5)")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help_text in (("pause", "stop the simulated clock (frames still publish)"),
                            ("resume", "run again"), ("step", "one frame, while paused"),
                            ("reset", "rebuild the scene from the current parameters"),
                            ("params", "list every parameter"),
                            ("status", "print the latest diagnostics")):
        sub.add_parser(name, help=help_text)
    sub.add_parser("watch", help="follow the real-time factor").add_argument(
        "seconds", type=positive, help="how long to watch")
    sub.add_parser("get", help="print a parameter").add_argument("name")
    s = sub.add_parser("set", help="set a parameter")
    s.add_argument("name")
    s.add_argument("value", help="true/false, a number or text; typed like the parameter")
    return p


def typed_value(text: str, ros_type: int) -> ParameterValue:
    """The text as a ParameterValue of the parameter's own type; ValueError if it is not one.
    A whole number is a fine double here (ROS itself would refuse 1 for a double)."""
    name = TYPE_NAMES.get(ros_type)
    if ros_type == ParameterType.PARAMETER_BOOL:
        low = text.strip().lower()
        if low not in ("true", "false"):
            raise ValueError(f"{text!r} is not a bool: write true or false")
        return ParameterValue(type=ros_type, bool_value=low == "true")
    if ros_type == ParameterType.PARAMETER_INTEGER:
        try:
            return ParameterValue(type=ros_type, integer_value=int(text))
        except ValueError:
            raise ValueError(f"{text!r} is not an integer") from None
    if ros_type == ParameterType.PARAMETER_DOUBLE:
        try:
            return ParameterValue(type=ros_type, double_value=float(text))
        except ValueError:
            raise ValueError(f"{text!r} is not a number") from None
    if ros_type == ParameterType.PARAMETER_STRING:
        return ParameterValue(type=ros_type, string_value=text)
    if ros_type == ParameterType.PARAMETER_DOUBLE_ARRAY:
        try:
            return ParameterValue(type=ros_type,
                                  double_array_value=[float(x) for x in _items(text)])
        except ValueError:
            raise ValueError(f"{text!r} is not a list of numbers: write [0.1, 0.2]") from None
    if ros_type == ParameterType.PARAMETER_STRING_ARRAY:
        return ParameterValue(type=ros_type, string_array_value=_items(text))
    raise ValueError(f"parameters of type {name or ros_type} cannot be set from sph_ctl")


def value_text(v: ParameterValue) -> str:
    if v.type == ParameterType.PARAMETER_BOOL:
        return str(v.bool_value).lower()
    if v.type == ParameterType.PARAMETER_INTEGER:
        return str(v.integer_value)
    if v.type == ParameterType.PARAMETER_DOUBLE:
        return f"{v.double_value:g}"
    if v.type == ParameterType.PARAMETER_STRING:
        return v.string_value
    if v.type == ParameterType.PARAMETER_DOUBLE_ARRAY:
        return "[" + ", ".join(f"{x:g}" for x in v.double_array_value) + "]"
    if v.type == ParameterType.PARAMETER_STRING_ARRAY:
        return "[" + ", ".join(v.string_array_value) + "]"
    return "(not set)"


def _items(text: str) -> list[str]:
    """The items of a list written [a, b] or a, b (brackets optional)."""
    inner = text.strip()
    if inner.startswith("[") and inner.endswith("]"):
        inner = inner[1:-1]
    return [x.strip() for x in inner.replace(",", " ").split() if x.strip()]


class SimController(Node):
    """Service and parameter clients of one sph_sim node, each call bounded by a timeout."""

    def __init__(self, target: str, timeout: float, **node_kwargs):
        super().__init__("sph_ctl", **node_kwargs)
        self.target = resolve_node_name(target, self.get_namespace())
        self.timeout = timeout
        self.executor_ = None
        self.diagnostics = None

    def call(self, service: str, srv_type, request):
        name = f"{self.target}/{service}"
        client = self.create_client(srv_type, name)
        try:
            if not spin_until(self.executor_, client.service_is_ready, self.timeout):
                raise NoAnswer(f"no node answers on {name} within {self.timeout:g} s (is "
                               "sph_node running, with the same ROS_DOMAIN_ID? --node names "
                               "another node)")
            future = client.call_async(request)
            if not spin_until(self.executor_, future.done, self.timeout):
                raise NoAnswer(f"{name} did not reply within {self.timeout:g} s")
            return future.result()
        finally:
            self.destroy_client(client)

    def describe(self, names: list[str]):
        return self.call("describe_parameters", DescribeParameters,
                         DescribeParameters.Request(names=names)).descriptors

    def get(self, names: list[str]):
        return self.call("get_parameters", GetParameters,
                         GetParameters.Request(names=names)).values

    def names(self) -> list[str]:
        return list(self.call("list_parameters", ListParameters,
                              ListParameters.Request()).result.names)

    def set(self, name: str, value: ParameterValue):
        (result,) = self.call("set_parameters", SetParameters, SetParameters.Request(
            parameters=[Parameter(name=name, value=value)])).results
        return result

    def watch(self, seconds: float, on_status) -> int:
        """Call on_status(status) for each of the node's diagnostics for `seconds` from the
        first one, which it waits for up to the timeout (discovery takes seconds on a busy
        machine); returns how many arrived."""
        mine = status_name(self.target)
        seen = [0]

        def on_diagnostics(msg: DiagnosticArray):
            for status in msg.status:
                if status.name == mine:
                    seen[0] += 1
                    on_status(status)

        sub = self.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
        try:
            if spin_until(self.executor_, lambda: seen[0] > 0, self.timeout):
                spin_until(self.executor_, lambda: False, seconds)
        finally:
            self.destroy_subscription(sub)
        return seen[0]

    def wait_for_diagnostics(self) -> DiagnosticStatus:
        mine = status_name(self.target)
        found = []

        def on_diagnostics(msg: DiagnosticArray):
            found.extend(s for s in msg.status if s.name == mine)

        sub = self.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 10)
        try:
            if not spin_until(self.executor_, lambda: found, self.timeout):
                raise NoAnswer(f"no diagnostics from {self.target} on /diagnostics within "
                               f"{self.timeout:g} s (it publishes once a second while it runs)")
        finally:
            self.destroy_subscription(sub)
        return found[-1]


def resolve_node_name(name: str, namespace: str) -> str:
    """A node's fully qualified name: `name` as it is when absolute, else in `namespace`."""
    name = name.strip().rstrip("/")
    if name.startswith("/"):
        return name
    return f"{namespace.rstrip('/')}/{name}"


def known_parameter(ctl: SimController, name: str):
    """(descriptor, value) of a declared parameter, or Refused naming the known ones."""
    found = ctl.describe([name])   # empty for an undeclared name
    if not found or found[0].type == ParameterType.PARAMETER_NOT_SET:
        known = ", ".join(n for n in sorted(ctl.names()) if n != "use_sim_time")
        raise Refused(f"{ctl.target} has no parameter {name!r}; it has {known}")
    (v,) = ctl.get([name])
    return found[0], v


def run_command(ctl: SimController, opts) -> int:
    cmd = opts.command
    if cmd in SERVICES:
        service, srv_type, request = SERVICES[cmd]
        r = ctl.call(service, srv_type, request())
        print(f"{cmd}: {r.message}" if r.success else f"sph_ctl: {cmd} refused: {r.message}",
              file=sys.stdout if r.success else sys.stderr)
        return 0 if r.success else 1
    if cmd == "get":
        d, v = known_parameter(ctl, opts.name)
        print(f"{opts.name} = {value_text(v)}")
        return 0
    if cmd == "set":
        d, before = known_parameter(ctl, opts.name)
        try:
            value = typed_value(opts.value, d.type)
        except ValueError as e:
            print(f"sph_ctl: {opts.name}: {e}; allowed: {d.additional_constraints or 'any'}",
                  file=sys.stderr)
            return 2
        result = ctl.set(opts.name, value)
        if not result.successful:
            allowed = f" (allowed: {d.additional_constraints})" if d.additional_constraints \
                else ""
            raise Refused(f"{opts.name} = {opts.value} refused: {result.reason}{allowed}; it "
                          f"stays {value_text(before)}")
        when = d.description.rsplit("; ", 1)[-1] if "; " in d.description else ""
        print(f"{opts.name} = {value_text(value)}" + (f" ({when})" if when else ""))
        return 0
    if cmd == "params":
        names = sorted(n for n in ctl.names() if n != "use_sim_time")
        descriptors, values = ctl.describe(names), ctl.get(names)
        width = max(len(n) for n in names)
        for n, d, v in zip(names, descriptors, values):
            print(f"{n:<{width}}  {value_text(v):<10}  {TYPE_NAMES.get(d.type, '?'):<7}  "
                  f"{d.additional_constraints or 'any'}  -- {d.description}")
        return 0
    if cmd == "watch":
        return watch(ctl, opts.seconds)
    status = ctl.wait_for_diagnostics()   # "status"
    print(f"{status.name}: {LEVELS.get(status.level, status.level)}: {status.message}")
    width = max((len(kv.key) for kv in status.values), default=0)
    for kv in status.values:
        print(f"  {kv.key:<{width}}  {kv.value}")
    return 0


def watch(ctl: SimController, seconds: float) -> int:
    """One line per diagnostics window, then the slowest window and how many fell short."""
    factors = []

    def line(status: DiagnosticStatus):
        v = {kv.key: kv.value for kv in status.values}
        factors.append(float(v.get("real_time_factor", "nan")))
        print(f"t = {float(v.get('time', 'nan')):8.2f} s  {factors[-1]:.3f}x real time  "
              f"frame {float(v.get('frame_work_ms', 'nan')):6.2f} ms  "
              f"dropped {v.get('dropped_frames', '?')}  {LEVELS.get(status.level, '?')}: "
              f"{status.message}", flush=True)

    if ctl.watch(seconds, line) == 0:
        raise NoAnswer(f"no diagnostics from {ctl.target} on /diagnostics within "
                       f"{ctl.timeout:g} s")
    # a window is measured between frame starts, so timer jitter alone moves it by < 0.5 %
    short = sum(f < 0.995 for f in factors)
    print(f"{len(factors)} windows: factor min {min(factors):.3f}, mean "
          f"{sum(factors) / len(factors):.3f}; {short} below 0.995")
    return 0


def main(args=None) -> int:
    opts = parse_options(build_parser(), args)

    def run(ctl, executor, opts):
        ctl.executor_ = executor
        try:
            return run_command(ctl, opts)
        except (NoAnswer, Refused) as e:
            print(f"sph_ctl: {e}", file=sys.stderr)
            return 1

    return run_node_tool(lambda: SimController(opts.node, opts.timeout), run, opts, args,
                         interrupted=130)


if __name__ == "__main__":
    raise SystemExit(main())
