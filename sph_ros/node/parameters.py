"""The node's parameters: declared up front, refused with the reason, applied once accepted.

The parameters themselves (names, defaults, ranges, descriptions, when each applies) are
described once in sph_ros.bridge.parameters. Here they meet rclpy: overrides that cannot be
used are one start-up error listing each (wrong type, out of range, a misspelt name with the
closest ones), a set while running is checked in the on-set callback (which returns the reason
on refusal), and the post-set callback sends each accepted change where it applies.
"""
from __future__ import annotations

import difflib

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

from sph_ros.bridge.parameters import SPECS


class StartupError(ValueError):
    """A start-up parameter the node cannot run with; main() prints it as one line."""


class NodeParameters:
    """Every parameter of `node`, declared on construction (StartupError if an override cannot
    be used); `watch()` then routes accepted changes to the node's parts."""

    def __init__(self, node):
        self.node = node
        reasons = []
        for spec in SPECS.values():
            reason = self._declare(spec)
            if reason:
                reasons.append(reason)
        # rclpy checks types and closed ranges on declare; choices and open bounds are ours
        reasons += [r for r in (s.check(self.value(s.name)) for s in SPECS.values()) if r]
        if reasons:
            raise StartupError("; ".join(reasons))

    def _declare(self, spec) -> str | None:
        """Declare one parameter; the reason its override cannot be used, if so (it is then
        declared with its default so the other checks can run)."""
        node = self.node
        try:
            node.declare_parameter(spec.name, spec.default, spec.descriptor())
            return None
        except InvalidParameterTypeException:
            value = _override(node, spec.name)
            reason = None
            if spec.coerce is not None:
                try:
                    node.declare_parameter(spec.name, spec.coerce(value), spec.descriptor(),
                                           ignore_override=True)
                    return None
                except ValueError as e:
                    reason = str(e)
            if reason is None:
                given = _kind(value)
                hint = " (write 1.0, not 1)" if given == "integer" and \
                    isinstance(spec.default, float) else ""
                reason = (f"{spec.name} := {_as_typed(value)} is {_article(given)}, expected "
                          f"{spec.describe_range()}{hint}")
        except InvalidParameterValueException:
            reason = (f"{spec.name} := {_as_typed(_override(node, spec.name))} is not allowed: "
                      f"must be {spec.describe_range()}")
        node.declare_parameter(spec.name, spec.default, spec.descriptor(), ignore_override=True)
        return reason

    def check_overrides(self, names) -> None:
        """StartupError naming each -p NAME:=VALUE (or parameter file entry) among `names` that
        names no parameter: a misspelt name would otherwise be ignored without a word. Called
        once the publishers have declared their qos_overrides.* parameters."""
        node, reasons = self.node, []
        for name in names:
            if node.has_parameter(name):
                continue
            if name.startswith("qos_overrides."):
                known = sorted(n for n in node.get_parameters_by_prefix("qos_overrides"))
                reasons.append(f"{name} is not a QoS override of {node.get_name()} (it takes "
                               f"qos_overrides.{known[0]} and the like: topic, publisher, "
                               "history, depth or reliability)" if known else
                               f"{name}: {node.get_name()} takes no QoS overrides")
                continue
            close = difflib.get_close_matches(name, list(SPECS), n=3, cutoff=0.6)
            hint = f"did you mean {' or '.join(close)}?" if close else \
                "sph_node --help lists the parameters"
            reasons.append(f"{name} is not a parameter of {node.get_name()} ({hint})")
        if reasons:
            raise StartupError("; ".join(reasons))

    def value(self, name: str):
        return self.node.get_parameter(name).value

    def values(self) -> dict:
        """Every parameter's current value (what a rebuild is built from, read on this thread)."""
        return {name: self.value(name) for name in SPECS}

    def watch(self) -> None:
        """From now on, check every set and apply what is accepted."""
        self.node.add_on_set_parameters_callback(self._on_set_parameters)
        self.node.add_post_set_parameters_callback(self._on_parameters_set)

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validation only (rclpy has already checked types, read-only and closed ranges)."""
        for p in params:
            spec = SPECS.get(p.name)
            reason = spec.check(p.value) if spec else None
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, params) -> None:
        """Side effects of accepted parameters: live ones now or on the next frame."""
        node = self.node
        for p in params:
            spec = SPECS.get(p.name)
            if spec is None:
                continue
            if spec.when == "reset":
                node.get_logger().info(f"{p.name} = {p.value!r} applies on ~/reset")
            elif spec.sim_field:
                node.inputs.pending_config[p.name] = p.value
            elif p.name in ("frame_rate", "real_time_factor"):
                node.retime(self.value("frame_rate"), self.value("real_time_factor"))
            elif p.name in ("frame_id", "container_frame_id", "frame_prefix"):
                node.rename_frames()
            elif p.name == "rerun_rate":
                node.recorder.rate = p.value


def _override(node, name: str):
    """The value a -p NAME:=VALUE override (or a parameter file) gave, of whatever type: read
    through a dynamically typed declaration that is withdrawn again at once."""
    value = node.declare_parameter(name, None, ParameterDescriptor(dynamic_typing=True)).value
    node.undeclare_parameter(name)
    return value


def _kind(value) -> str:
    """What ROS made of a value written on the command line."""
    for t, word in ((bool, "bool"), (int, "integer"), (float, "double"), (str, "string")):
        if isinstance(value, t):
            return word
    return "list"


def _as_typed(value) -> str:
    """A value written as on the command line (true, 1, 1.0, text)."""
    if isinstance(value, bool):
        return str(value).lower()
    return value if isinstance(value, str) else repr(value)


def _article(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word
