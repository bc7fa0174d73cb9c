"""The node's parameters: declared up front, refused with the reason, applied once accepted.

The parameters themselves (names, defaults, ranges, descriptions, when each applies) are
described once in sph_ros.bridge.parameters, and those of each body that `bodies` names in
sph_ros.bridge.body_parameters (declared once `bodies` is read, and for a name added later when
it is). Here they meet rclpy: overrides that cannot be
used are one start-up error listing each (wrong type, out of range, a misspelt name with the
closest ones), a set while running is checked in the on-set callback (which returns the reason
on refusal), and the post-set callback sends each accepted change where it applies.
"""
from __future__ import annotations

import difflib

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.parameter import Parameter

from sph_ros.bridge import body_parameters
from sph_ros.bridge.parameters import SPECS


class StartupError(ValueError):
    """A start-up parameter the node cannot run with; main() prints it as one line."""


class NodeParameters:
    """Every parameter of `node`, declared on construction (StartupError if an override cannot
    be used); `watch()` then routes accepted changes to the node's parts."""

    def __init__(self, node):
        self.node = node
        self.specs = dict(SPECS)       # every declared parameter's spec, the bodies' included
        reasons = []
        for spec in SPECS.values():
            reason = self._declare(spec)
            if reason:
                reasons.append(reason)
        # rclpy checks types and closed ranges on declare; choices and open bounds are ours
        reasons += [r for r in (s.check(self.value(s.name)) for s in SPECS.values()) if r]
        if not reasons:
            for name in self.value("bodies"):
                reasons += self._declare_body(name)
        if reasons:
            raise StartupError("; ".join(reasons))

    def _declare_body(self, name: str) -> list[str]:
        """Declare body `name`'s parameters; why they cannot be used, if so (each field's
        reason, else the core's for the whole body)."""
        specs = body_parameters.field_specs(name)
        reasons = []
        for spec in specs:     # known once declared (the whole body is checked after)
            reason = self._declare(spec)
            self.specs[spec.name] = spec
            reasons += [reason] if reason else []
        if not reasons:
            reasons += [r for r in (s.check(self.value(s.name)) for s in specs) if r]
        if not reasons:
            reason = self._check_body(name, {})
            reasons += [reason] if reason else []
        return reasons

    def _declared(self, name: str) -> bool:
        """Whether all of body `name`'s parameters are declared (not while they are being)."""
        return all(s.name in self.specs for s in body_parameters.field_specs(name))

    def _check_body(self, name: str, changes: dict) -> str | None:
        """Why body `name`, with `changes` to the current values, is no BodySpec, or None."""
        try:
            body_parameters.body_spec(name, {**self.values(), **changes}, 0.0)
        except ValueError as e:
            return str(e)
        return None

    def _declare(self, spec) -> str | None:
        """Declare one parameter; the reason its override cannot be used, if so (it is then
        declared with its default so the other checks can run)."""
        node = self.node
        try:
            node.declare_parameter(spec.name, spec.declared_default(), spec.descriptor())
            if spec.array_of is not None and not spec.default:
                self._set_empty(spec)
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
        node.declare_parameter(spec.name, spec.declared_default(), spec.descriptor(),
                               ignore_override=True)
        if spec.array_of is not None and not spec.default:
            self._set_empty(spec)
        return reason

    def _set_empty(self, spec) -> None:
        """An empty array parameter without an override holds [] (declared by type only)."""
        try:
            self.node.get_parameter(spec.name).value
        except ParameterUninitializedException:
            self.node.set_parameters([Parameter(spec.name, spec.declared_default(), [])])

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
            body = body_parameters.field_name(name)
            close = difflib.get_close_matches(name, list(self.specs), n=3, cutoff=0.6)
            if body and body[0] not in self.value("bodies") and not close:
                hint = f"{body[0]!r} is not among bodies {self.value('bodies')}: add it there"
            else:
                hint = f"did you mean {' or '.join(close)}?" if close else \
                    "sph_node --help lists the parameters"
            reasons.append(f"{name} is not a parameter of {node.get_name()} ({hint})")
        if reasons:
            raise StartupError("; ".join(reasons))

    def value(self, name: str):
        value = self.node.get_parameter(name).value
        return list(value) if self.specs[name].array_of is not None else value

    def values(self) -> dict:
        """Every parameter's current value (what a rebuild is built from, read on this thread),
        the bodies' included."""
        return {name: self.value(name) for name in self.specs}

    def watch(self) -> None:
        """From now on, check every set and apply what is accepted."""
        self.node.add_on_set_parameters_callback(self._on_set_parameters)
        self.node.add_post_set_parameters_callback(self._on_parameters_set)

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validation only (rclpy has already checked types, read-only and closed ranges); a
        body's changes are checked together, as the core's BodySpec."""
        changes = {}
        for p in params:
            spec = self.specs.get(p.name)
            value = list(p.value) if spec is not None and spec.array_of is not None else p.value
            reason = spec.check(value) if spec else None
            if reason:
                return SetParametersResult(successful=False, reason=reason)
            changes[p.name] = value
        bodies = {b[0] for b in map(body_parameters.field_name, changes) if b}
        for name in sorted(b for b in bodies if self._declared(b)):
            reason = self._check_body(name, changes)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _on_parameters_set(self, params) -> None:
        """Side effects of accepted parameters: live ones now or on the next frame."""
        node = self.node
        for p in params:
            spec = self.specs.get(p.name)
            if spec is None:
                continue
            if p.name == "bodies":   # a new name gets its parameters (with their defaults)
                for name in p.value:
                    if not self._declared(name):
                        self._declare_body(name)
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
