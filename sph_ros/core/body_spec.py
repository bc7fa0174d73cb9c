"""The description of a rigid body in the container: what a caller (or a parameters file) says
about it, validated on creation. Every field carries its description, unit and allowed range
next to it (the same field specs as SimConfig's), so one table checks Python callers and can
declare parameters.

    BodySpec(name="float", shape="box", size=(0.3, 0.15), kind="free", density=500.0,
             position=(1.0, 0.55))
    BodySpec.from_dict({"name": "paddle", "shape": "box", "size": [0.04, 0.5], ...})

Kinds: "fixed" (an obstacle at rest in the container frame), "driven" (its pose follows a
commanded twist at bounded accelerations; the liquid's force on it is reported), "free" (mass
and moment of inertia from its density and shape; moved by gravity, the liquid and the walls).
Positions, velocities and angles are in the container frame (x along the floor, y up, angles
counter-clockwise); `position` is the centroid's.
"""
from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from . import body_shapes
from .validation import allows, describe_allowed, is_finite_number

SHAPES = ("box", "circle", "polygon")
KINDS = ("fixed", "driven", "free")
NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")   # usable in a ROS topic name
MAX_SIZE = 1e4          # m: as large as the largest container (SimConfig.max_container_size)


def _num(default, lo, hi, unit, doc, *, lo_open=False):
    return field(default=default, metadata={"range": (lo, hi), "lo_open": lo_open, "unit": unit,
                                            "doc": doc})


def _choice(default, choices, doc):
    return field(default=default, metadata={"choices": tuple(choices), "doc": doc})


def _vector(default, doc, unit, length=2):
    return field(default=default, metadata={"vector": length, "unit": unit, "doc": doc})


@dataclass(frozen=True)
class BodySpec:
    """A rigid body's description; ValueError on creation for any field out of its range."""

    name: str = field(default="body", metadata={
        "doc": "the body's name: a letter, then letters, digits or _ (at most 64)",
        "allowed": "a letter, then up to 63 letters, digits or _"})
    shape: str = _choice("box", SHAPES, "box (size = width, height), circle (size = radius) or "
                         "convex polygon (vertices)")
    kind: str = _choice("fixed", KINDS, "fixed obstacle, driven by a twist command, or free")
    size: tuple = field(default=(0.2, 0.2), metadata={
        "unit": "m", "doc": "box: (width, height); circle: (radius,)"})
    vertices: tuple = field(default=(), metadata={
        "unit": "m", "doc": "polygon: 3 to 16 (x, y) vertices of a convex polygon, or their "
                            "2 k coordinates in a row (the body's own frame; any origin)"})
    density: float = _num(1000.0, 1.0, 1e5, "kg/m^3", "free body: density (mass = density x "
                          "area per metre of depth)")
    position: tuple = _vector((0.0, 0.0), "start position of the centroid (container frame)",
                              "m")
    angle: float = _num(0.0, -100.0, 100.0, "rad", "start angle, counter-clockwise")
    velocity: tuple = _vector((0.0, 0.0), "start velocity of the centroid (free or driven)",
                              "m/s")
    angular_velocity: float = _num(0.0, -1e3, 1e3, "rad/s", "start angular velocity (free or "
                                   "driven)")
    max_speed: float = _num(5.0, 0.0, 1e3, "m/s", "driven: the largest commanded speed",
                            lo_open=True)
    max_angular_speed: float = _num(10.0, 0.0, 1e3, "rad/s", "driven: the largest commanded "
                                    "angular speed", lo_open=True)
    max_acceleration: float = _num(20.0, 0.0, 1e4, "m/s^2", "driven: the largest acceleration "
                                   "toward a commanded velocity", lo_open=True)
    max_angular_acceleration: float = _num(50.0, 0.0, 1e4, "rad/s^2", "driven: the largest "
                                           "angular acceleration", lo_open=True)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, self._checked(f, getattr(self, f.name)))
        self.make_shape()          # the shape's own checks (a polygon's convexity)
        if self.kind == "driven":
            speed = math.hypot(*self.velocity)
            if speed > self.max_speed:
                self._refuse("velocity", self.velocity, f"a speed in [0, {self.max_speed:g}] "
                             "m/s (max_speed)")
            if abs(self.angular_velocity) > self.max_angular_speed:
                self._refuse("angular_velocity", self.angular_velocity,
                             f"in [-{self.max_angular_speed:g}, {self.max_angular_speed:g}] "
                             "rad/s (max_angular_speed)")

    # ---- field checks -------------------------------------------------------------------
    def _refuse(self, name: str, value: Any, allowed: str):
        who = self.name if isinstance(self.name, str) else "body"
        raise ValueError(f"body {who!r}: {name} = {value!r} is not allowed: must be {allowed}")

    def _checked(self, f: dataclasses.Field, value: Any) -> Any:
        meta = f.metadata
        if f.name == "name":
            if not isinstance(value, str) or not NAME.match(value):
                self._refuse("name", value, meta["allowed"])
            return value
        if f.name == "size":
            return self._size(value)
        if f.name == "vertices":
            return self._vertices(value)
        if "vector" in meta:
            try:
                pair = tuple(value)
            except TypeError:
                pair = ()
            if len(pair) != meta["vector"] or not all(is_finite_number(v) for v in pair):
                self._refuse(f.name, value, f"a pair of finite numbers [{meta['unit']}] "
                             f"({meta['doc']})")
            return tuple(float(v) for v in pair)
        if not allows(meta, value):
            self._refuse(f.name, value, f"{describe_allowed(meta)} ({meta['doc']})")
        return float(value) if "range" in meta else value

    def _size(self, value):
        want = {"box": 2, "circle": 1, "polygon": 0}.get(self.shape, 0)
        if self.shape == "polygon":
            return ()
        if is_finite_number(value) and want == 1:
            value = (value,)
        try:
            size = tuple(value)
        except TypeError:
            size = ()
        what = "(width, height)" if want == 2 else "(radius,)"
        if len(size) != want or not all(is_finite_number(v) and 0.0 < v <= MAX_SIZE
                                        for v in size):
            self._refuse("size", value, f"{self.shape} size {what}, each in (0, {MAX_SIZE:g}] m")
        return tuple(float(v) for v in size)

    def _vertices(self, value):
        if self.shape != "polygon":
            return ()
        try:
            flat = np.asarray(value, dtype=np.float64).reshape(-1, 2)
        except (TypeError, ValueError):
            flat = np.zeros((0, 2))
        n = body_shapes.MAX_VERTICES
        if not 3 <= len(flat) <= n or not np.all(np.isfinite(flat)) \
                or np.abs(flat).max() > MAX_SIZE:
            self._refuse("vertices", value, f"3 to {n} finite (x, y) pairs within "
                         f"{MAX_SIZE:g} m (a convex polygon)")
        return tuple((float(x), float(y)) for x, y in flat)

    # ---- the shape ----------------------------------------------------------------------
    def make_shape(self) -> body_shapes.Shape:
        """The body's shape in its own frame (centred on its centroid)."""
        if self.shape == "circle":
            return body_shapes.circle(self.size[0])
        if self.shape == "box":
            return body_shapes.box(*self.size)
        try:
            return body_shapes.polygon(self.vertices)
        except ValueError as e:
            self._refuse("vertices", self.vertices, str(e))

    # ---- from a mapping (a parameters file) ---------------------------------------------------
    @classmethod
    def from_dict(cls, values: Mapping) -> "BodySpec":
        """A spec from a mapping of field names; unknown names raise ValueError listing the
        known ones."""
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise ValueError(f"unknown body field(s) {unknown}; known: {known}")
        return cls(**dict(values))


def spec_fields() -> list[dataclasses.Field]:
    """BodySpec's fields with their descriptions, units and ranges (for parameter tables)."""
    return list(dataclasses.fields(BodySpec))
