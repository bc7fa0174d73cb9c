"""The rigid bodies declared in the node's parameters.

`bodies` (a string array) names them; each then has its own parameters under body.NAME:

    bodies: [obstacle, paddle]
    body.paddle.shape: box              # box or circle
    body.paddle.kind: driven            # fixed, driven or free
    body.paddle.size: [0.1, 0.5]        # box: [width, height]; circle: [radius]   [m]
    body.paddle.density: 1000.0         # free bodies [kg/m^3]
    body.paddle.pose: [0.6, 0.45, 0.0]  # [x, z, angle] in the container frame

Every field's range and description come from the core's BodySpec (body_spec.py), and a whole
body is checked by building its BodySpec, so the ROS interface refuses what the core refuses,
with the core's reason. They apply on ~/reset, like the scene, whose own bodies they join.

The pose is in the container frame as TF and the body topics give it (REP 103): x along the
floor from the pivot (the floor's centre when the scene is built), z up from the floor; the
angle is the rotation about the frame's y axis, as in the published orientation (the
simulation's counter-clockwise angle is its negative).
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Mapping

from sph_ros.bridge.parameters import ParamSpec, markdown_table as parameter_table
from sph_ros.core.body_spec import KINDS, MAX_SIZE, BodySpec
from sph_ros.core.validation import is_finite_number

PREFIX = "body"
SHAPES = ("box", "circle")      # a polygon's vertex list has no ROS parameter form here
_META = {f.name: f.metadata for f in dataclasses.fields(BodySpec)}
_ANGLE = _META["angle"]["range"]


def _numbers(value, what: str, counts: tuple) -> tuple:
    """`value` as floats: finite numbers, as many as one of `counts`."""
    try:
        out = tuple(value)
    except TypeError:
        out = ()
    if len(out) not in counts or not all(is_finite_number(v) for v in out):
        how_many = " or ".join(str(c) for c in counts)
        raise ValueError(f"{what} = {value!r} is not allowed: must be {how_many} finite numbers")
    return tuple(float(v) for v in out)


def check_size(value, what: str = "size") -> None:
    size = _numbers(value, what, (1, 2))
    if not all(0.0 < v <= MAX_SIZE for v in size):
        raise ValueError(f"{what} = {list(size)} is not allowed: each must be in (0, "
                         f"{MAX_SIZE:g}] m")


def check_pose(value, what: str = "pose") -> None:
    x, z, angle = _numbers(value, what, (3,))
    lo, hi = _ANGLE
    if not lo <= angle <= hi:
        raise ValueError(f"{what} angle = {angle!r} rad is not allowed: must be in [{lo:g}, "
                         f"{hi:g}] rad")


def _doubles(value) -> list:
    """A double array from an integer one ([1, 2] on the command line)."""
    if isinstance(value, (list, tuple)) and all(isinstance(v, int) and not isinstance(v, bool)
                                                for v in value):
        return [float(v) for v in value]
    raise ValueError(f"{value!r} is not an array of numbers")


def field_specs(name: str) -> tuple[ParamSpec, ...]:
    """The parameters of the body `name`, as the node declares them."""
    p = f"{PREFIX}.{name}."
    density = _META["density"]
    return (
        ParamSpec(p + "shape", "box", "the body's shape: box (size = [width, height]) or "
                  "circle (size = [radius])", "reset", choices=SHAPES),
        ParamSpec(p + "kind", "fixed", "fixed (an obstacle at rest in the container), driven "
                  "(follows twists on body/NAME/cmd) or free (moved by gravity, the liquid "
                  "and the walls)", "reset", choices=KINDS),
        ParamSpec(p + "size", (0.2, 0.2), "box: [width, height]; circle: [radius]", "reset",
                  unit="m", allowed=f"box: 2 numbers, circle: 1, each in (0, {MAX_SIZE:g}] m",
                  parse=functools.partial(check_size, what=p + "size"), coerce=_doubles, array_of=float),
        ParamSpec(p + "density", 1000.0, "density of a free body (mass = density x area per "
                  "metre of depth)", "reset", range=density["range"], unit=density["unit"]),
        ParamSpec(p + "pose", (0.0, 0.0, 0.0), "start pose [x, z, angle] in the container "
                  "frame: the centroid [m] (x = 0 at the floor's centre, z = 0 on the floor) "
                  "and the rotation about y [rad] (as in body/NAME/pose)", "reset",
                  allowed=f"3 finite numbers, the angle in [{_ANGLE[0]:g}, {_ANGLE[1]:g}] rad",
                  parse=functools.partial(check_pose, what=p + "pose"), coerce=_doubles, array_of=float),
    )


def field_name(parameter: str) -> tuple[str, str] | None:
    """(body, field) of a body.NAME.FIELD parameter name, None for any other name."""
    parts = parameter.split(".")
    if len(parts) == 3 and parts[0] == PREFIX:
        return parts[1], parts[2]
    return None


def body_spec(name: str, values: Mapping, container_width: float) -> BodySpec:
    """The BodySpec of body `name` from parameter values (body.NAME.* keys), its pose taken
    from the container frame (pivot at the floor's centre of a container `container_width`
    wide) to the core's container coordinates; ValueError (the core's reason) if not allowed."""
    p = f"{PREFIX}.{name}."
    x, z, angle = (float(v) for v in values[p + "pose"])
    return BodySpec(name=name, shape=values[p + "shape"], kind=values[p + "kind"],
                    size=tuple(float(v) for v in values[p + "size"]),
                    density=float(values[p + "density"]),
                    position=(x + 0.5 * container_width, z), angle=-angle)


def declared_bodies(values: Mapping, container_width: float) -> list[BodySpec]:
    """Every body `values["bodies"]` names, as BodySpec (body_spec)."""
    return [body_spec(name, values, container_width) for name in values.get("bodies", ())]


def markdown_table() -> str:
    """The docs' table of one body's parameters (NAME standing for the body's name)."""
    return parameter_table(field_specs("NAME"))
