"""The node's ROS parameters, described once.

Every SimConfig field becomes a parameter with the same name, description and range as the
dataclass metadata (so the ROS interface cannot drift from the core's own validation), next to
the node's own settings. Each parameter says when it takes effect:

    live     on the next frame
    reset    when ~/reset rebuilds the simulation (it changes the particle set or the solver)
    startup  read-only after the node has started
"""
from __future__ import annotations

import dataclasses
import functools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                ParameterType)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.parameter import Parameter
from rclpy.utilities import remove_ros_args

from sph_ros.bridge.rerun_log import parse_sink
from sph_ros.bridge.transforms import AUTO_PREFIX, check_frame_name, check_prefix
from sph_ros.core import SCENES, SimConfig
from sph_ros.core.body_spec import NAME as BODY_NAME
from sph_ros.core.config import check_field, describe_range, field_spec
from sph_ros.core.validation import allows, describe_allowed
from sph_ros.core.simulation import REBUILD_FIELDS

# The node's defaults hold 60 Hz in real time with headroom on a 2-core machine (sph_run
# --warm-up reports the worst one-second window); the core's own defaults aim at accuracy.
NODE_DEFAULTS = {"dx": 0.045, "solver": "dfsph"}
NODE_DX = NODE_DEFAULTS["dx"]
# The parameter file, shipped inside the package so every kind of install has it.
PARAMS_FILE = Path(__file__).resolve().parents[1] / "config" / "params.yaml"

WHEN = {"live": "takes effect on the next frame",
        "reset": "applies on ~/reset (rebuilds the simulation)",
        "startup": "read-only once the node runs"}


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: object
    doc: str
    when: str                      # live | reset | startup
    range: tuple | None = None     # (lo, hi) for numbers
    unit: str = ""
    lo_open: bool = False
    integer: bool = False
    choices: tuple | None = None
    sim_field: bool = False        # a SimConfig field (validated by the core's check_field)
    allowed: str = ""              # how to describe the allowed values, where no range says it
    parse: Callable | None = None  # raises ValueError for a malformed text value
    # what a value ROS typed otherwise becomes (the command line reads `off` as the bool
    # false); raises ValueError with the reason when it means nothing here
    coerce: Callable | None = None
    array_of: type | None = None   # str or float: a string or double array parameter

    def declared_default(self):
        """The default as rclpy declares it: an empty array only by its type (rclpy cannot
        type an empty list; NodeParameters sets it to [] once declared)."""
        if self.array_of is not None and not self.default:
            return Parameter.Type.STRING_ARRAY if self.array_of is str else \
                Parameter.Type.DOUBLE_ARRAY
        return list(self.default) if self.array_of is not None else self.default

    def _spec(self) -> dict:
        """This parameter's allowed values in the core's field-spec form (core/validation.py)."""
        return {"choices": self.choices, "range": self.range, "unit": self.unit,
                "lo_open": self.lo_open, "integer": self.integer, "allowed": self.allowed,
                "bool": isinstance(self.default, bool)}

    def describe_range(self) -> str:
        if self.sim_field:
            return describe_range(field_spec(self.name))
        return describe_allowed(self._spec())

    def check(self, value) -> str | None:
        """Why `value` is not allowed, or None. Types and closed ranges are also checked by
        rclpy from the descriptor; this adds open bounds, choices and the core's own rules."""
        if self.sim_field:
            try:
                check_field(field_spec(self.name), value)
            except ValueError as e:
                return str(e)
            return None
        if self.parse is not None:
            try:
                self.parse(value)
            except ValueError as e:
                return str(e)
        if not allows(self._spec(), value):
            return f"{self.name} = {value!r} is not allowed: must be {self.describe_range()}"
        return None

    @property
    def ros_type(self) -> int:
        if self.array_of is not None:
            return ParameterType.PARAMETER_STRING_ARRAY if self.array_of is str else \
                ParameterType.PARAMETER_DOUBLE_ARRAY
        return _ros_type(self.default)

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(
            name=self.name, type=self.ros_type, read_only=self.when == "startup",
            description=f"{self.doc}; {WHEN[self.when]}",
            additional_constraints=self.describe_range())
        if self.range is not None and not isinstance(self.default, bool) \
                and self.array_of is None:
            lo, hi = self.range
            if self.integer:
                d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            else:
                d.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                             to_value=float(hi), step=0.0)]
        return d


def _ros_type(value) -> int:
    if isinstance(value, bool):
        return ParameterType.PARAMETER_BOOL
    if isinstance(value, int):
        return ParameterType.PARAMETER_INTEGER
    if isinstance(value, float):
        return ParameterType.PARAMETER_DOUBLE
    return ParameterType.PARAMETER_STRING


_TYPE_NAMES = {ParameterType.PARAMETER_BOOL: "bool", ParameterType.PARAMETER_INTEGER: "integer",
               ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
               ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
               ParameterType.PARAMETER_STRING_ARRAY: "string array"}


def ros_type_name(ros_type: int) -> str:
    """'double', 'integer', ... for a ParameterType value (as a user would call it)."""
    return _TYPE_NAMES.get(ros_type, "value of another type")


# The core describes its fields in simulation axes (y up); the ROS interface publishes in REP 103
# axes, where the simulation's y is z.
ROS_AXES_DOC = {"gravity": "gravity magnitude, acting along -z of frame_id (the simulation's -y)"}


def _from_sim_field(f: dataclasses.Field) -> ParamSpec:
    md = f.metadata
    default = NODE_DEFAULTS.get(f.name, f.default)
    if "range" in md and not md.get("integer"):
        default = float(default)    # ROS parameters are typed: a double must start as a float
    when = "reset" if f.name in REBUILD_FIELDS else "live"
    doc = ROS_AXES_DOC.get(f.name, md["doc"])
    return ParamSpec(f.name, default, doc, when, range=md.get("range"),
                     unit=md.get("unit", ""), lo_open=md.get("lo_open", False),
                     integer=md.get("integer", False), choices=md.get("choices"), sim_field=True)


def _sink_from_bool(value) -> str:
    """`rerun:=false` (or off, no: ROS reads them all as the bool false) means no recording;
    true names no place for one."""
    if value is False:
        return "off"
    raise ValueError(f"rerun := {str(value).lower()} does not say where the recording goes: "
                     "expected off, save:PATH, spawn or connect:URL")


def check_body_names(names) -> None:
    """ValueError unless `names` are distinct body names usable in topic and frame names."""
    bad = [n for n in names if not isinstance(n, str) or not BODY_NAME.match(n)]
    if bad:
        raise ValueError(f"bodies {list(names)!r}: {bad!r} not allowed: each must be a letter, "
                         "then up to 63 letters, digits or _")
    twice = sorted({n for n in names if list(names).count(n) > 1})
    if twice:
        raise ValueError(f"bodies {list(names)!r}: {twice} named more than once")


def _one_name(value):
    """`bodies := paddle` (a string, not a list) says what to write instead."""
    raise ValueError(f"bodies := {value!r} is not a list of names: write [{value}]")


def _frame(name: str):
    return functools.partial(check_frame_name, what=name)


NODE_PARAMS = (
    ParamSpec("scene", "dam_break", "initial condition", "reset", choices=tuple(SCENES)),
    ParamSpec("container_width", 0.0, "initial container width (0 = the scene's own)", "reset",
              range=(0.0, 1e4), unit="m"),
    ParamSpec("container_height", 0.0, "initial container height (0 = the scene's own)", "reset",
              range=(0.0, 1e4), unit="m"),
    ParamSpec("frame_rate", 60.0, "frames per wall-clock second (timer rate)", "live",
              range=(1.0, 1000.0), unit="Hz"),
    ParamSpec("real_time_factor", 1.0,
              "simulated seconds per wall-clock second; each frame advances period x this", "live",
              range=(0.0, 100.0), lo_open=True),
    ParamSpec("frame_id", "world", "the fixed world frame: of the published cloud (with "
              "cloud_frame world), the container's outline and pose, the parent of the "
              "container's frame in TF, and of incoming twists and pokes", "live",
              allowed="a frame name (no leading '/')", parse=_frame("frame_id")),
    ParamSpec("frame_prefix", AUTO_PREFIX, "prefix of the frame this node broadcasts "
              "(container_frame_id): auto = the node's namespace (tank1/ under /tank1, none at "
              "the root), anything else as it is ('' for none)", "live",
              allowed="auto, '' or the start of a frame name", parse=check_prefix),
    ParamSpec("publish_clock", True, "publish the simulated time on clock (/clock in the root "
              "namespace) for nodes with use_sim_time", "startup"),
    ParamSpec("rerun", "off", "where the rerun recording goes", "startup",
              allowed="off (or false), save:PATH (.rrd file), spawn (a viewer) or connect:URL",
              parse=parse_sink, coerce=_sink_from_bool),
    ParamSpec("rerun_rate", 30.0, "rerun logs per simulated second", "live",
              range=(0.0, 1000.0), unit="Hz", lo_open=True),
    ParamSpec("bodies", (), "names of the rigid bodies added to the scene, each described by "
              "its body.NAME.* parameters (docs/bodies.md)", "reset",
              allowed="distinct names: a letter, then up to 63 letters, digits or _",
              parse=check_body_names, coerce=_one_name, array_of=str),
)

# the moving container's topics (bridge/motion.py)
MOTION_PARAMS = (
    ParamSpec("container_frame_id", "container",
              "the container's frame, after frame_prefix: of the wall wrench, child of frame_id "
              "in TF (origin at the container's pivot, x along the floor, z up its left wall)",
              "live", allowed="a frame name (no leading '/')",
              parse=_frame("container_frame_id")),
    ParamSpec("cloud_frame", "world", "frame of the published cloud: world (frame_id) or "
              "container (container_frame_id)", "live", choices=("world", "container")),
    ParamSpec("motion_timeout", 0.5, "simulated seconds without a container_motion message "
              "after which the container ramps to rest (a driven body without a "
              "body/NAME/cmd likewise)", "live", range=(0.0, 3600.0), unit="s", lo_open=True),
    ParamSpec("motion_stop_acceleration", 2.0, "deceleration of that ramp to rest (linear in "
              "m/s^2 and angular in rad/s^2; capped by the SimConfig bounds, a body's by its "
              "own)", "live", range=(0.0, 1e4), unit="m/s^2", lo_open=True),
    ParamSpec("container_depth", 1.0, "depth of the container across the plane; the wrench "
              "is the 2-D one per metre times this", "live", range=(0.0, 1e3), unit="m",
              lo_open=True),
    ParamSpec("poke_radius", 0.2, "radius of the poke's reach (at most max_container_size: "
              "a larger one pokes with that)", "live", range=(0.0, 1e4),
              unit="m", lo_open=True),
    ParamSpec("poke_strength", 50.0, "acceleration at the poke's centre (> 0 pushes the liquid "
              "away, < 0 draws it in)", "live", range=(-1e4, 1e4), unit="m/s^2"),
    ParamSpec("poke_timeout", 0.2, "simulated seconds a poke acts after its last message", "live",
              range=(0.0, 3600.0), unit="s", lo_open=True),
)


SPECS = {s.name: s for s in NODE_PARAMS + MOTION_PARAMS
         + tuple(_from_sim_field(f) for f in dataclasses.fields(SimConfig))}
SIM_FIELDS = tuple(s.name for s in SPECS.values() if s.sim_field)


def markdown_table(specs=None) -> str:
    """The parameter table of the docs (Markdown): of `specs`, by default every parameter."""
    rows = ["| parameter | default | allowed | applies | description |",
            "|---|---|---|---|---|"]
    for s in SPECS.values() if specs is None else specs:
        default = list(s.default) if s.array_of is not None else s.default
        allowed = s.describe_range().removeprefix("a number in ")   # a range says it
        cells = (f"`{s.name}`", f"`{default!r}`", allowed, s.when, s.doc)
        rows.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(rows)


ROS_ARGS_HELP = "expected --ros-args -p NAME:=VALUE or --params-file FILE (a ROS parameter YAML)"


def without_ros_args(argv: list[str]) -> list[str]:
    """argv without its ROS arguments; ValueError, in one line, when rcl cannot parse them (a
    flag with nothing after it, a parameter file that is not valid YAML)."""
    try:
        return remove_ros_args(argv)
    except _rclpy.RCLError as e:
        text = re.sub(r",? at \S+:\d+", "", str(e)).replace("Failed to parse ROS arguments: ", "")
        raise ValueError(f"bad ROS arguments: {text.rstrip('.')}; {ROS_ARGS_HELP}") from None
