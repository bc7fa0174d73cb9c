"""The checks of rigid bodies against the simulation they join, and of the twist commands a
driven body takes. Every refusal is a ValueError that names the body, the value and what is
allowed; nothing is changed by a refused call.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .body_spec import BodySpec
from .validation import is_finite_number

# a body's outline may touch a wall (an obstacle on the floor) but not cross it
_TOUCH = 1e-9


@dataclass(frozen=True)
class BodyState:
    """A body at one instant, in the container frame: centroid position [m], angle [rad],
    velocity [m/s], angular velocity [rad/s], and the liquid's force [N/m] and torque about the
    centroid [N m/m] averaged over the last step()/advance() call."""
    name: str
    kind: str
    position: tuple
    angle: float
    velocity: tuple
    angular_velocity: float
    force: tuple
    torque: float


def check_specs(specs) -> tuple:
    """The bodies as a tuple of BodySpec (mappings are read with BodySpec.from_dict); distinct
    names."""
    out = []
    for s in specs:
        out.append(s if isinstance(s, BodySpec) else BodySpec.from_dict(s))
    names = [s.name for s in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"body names must be distinct: {twice} used more than once")
    return tuple(out)


def min_thickness(config) -> float:
    """The thinnest a body may be: liquid on both sides, half a spacing off each surface, must
    stay out of each other's kernel support, (2 smoothing_ratio - 1) dx."""
    return config.support - config.dx


def check_placement(bodies, config, container, positions) -> None:
    """Each body thick enough for the kernel, inside the container, clear of the others, and
    no liquid particle inside one. `bodies`: rigid_body.RigidBody objects at their start pose."""
    W, H = container
    thin = min_thickness(config)
    for b in bodies:
        t = 2.0 * b.shape.inradius
        if t < thin * (1.0 - 1e-9):
            raise ValueError(f"body {b.name!r} is {t:.4g} m thick, under the {thin:.4g} m that "
                             f"(2 smoothing_ratio - 1) dx requires at dx = {config.dx:g} m: the "
                             "liquid on either side would see through it; make it thicker or "
                             "dx smaller")
        x0, y0, x1, y1 = b.extent()
        if x0 < -_TOUCH or y0 < -_TOUCH or x1 > W + _TOUCH or y1 > H + _TOUCH:
            raise ValueError(f"body {b.name!r} reaches [{x0:.4g}, {x1:.4g}] x [{y0:.4g}, "
                             f"{y1:.4g}] m, outside the container [0, {W:g}] x [0, {H:g}] m")
    for i, a in enumerate(bodies):
        for b in bodies[i + 1:]:
            if _overlap(a, b):
                raise ValueError(f"bodies {a.name!r} and {b.name!r} overlap at their start "
                                 "poses")
    pos = np.asarray(positions, dtype=np.float64)
    for b in bodies:
        inside = int(np.count_nonzero(b.shape.signed_distance(b.to_body(pos)) < 0.0))
        if inside:
            raise ValueError(f"{inside} liquid particle(s) start inside body {b.name!r}: leave "
                             "its area free (scenes.outside_bodies drops them)")


def _overlap(a, b) -> bool:
    """Whether two convex bodies overlap: a point of either outline inside the other."""
    for p, q in ((a, b), (b, a)):
        if np.any(q.shape.signed_distance(q.to_body(p.outline())) < -_TOUCH):
            return True
    return False


def check_twist(body, velocity, angular_velocity, acceleration, angular_acceleration):
    """A driven body's twist command validated against its spec's bounds; returns
    ((v_x, v_y), omega, acceleration, angular acceleration) as floats (None: the bound)."""
    spec = body.spec
    if body.kind != "driven":
        raise ValueError(f"body {body.name!r} is {body.kind}: only a driven body takes a twist "
                         "command")
    try:
        vx, vy = velocity
    except (TypeError, ValueError):
        raise ValueError(f"body {body.name!r}: velocity must be a pair (v_x, v_y) in m/s, got "
                         f"{velocity!r}") from None
    vx = _finite(body, "velocity x", vx, "m/s")
    vy = _finite(body, "velocity y", vy, "m/s")
    if math.hypot(vx, vy) > spec.max_speed:
        raise ValueError(f"body {body.name!r}: speed |({vx:g}, {vy:g})| = "
                         f"{math.hypot(vx, vy):.6g} m/s is not allowed: must be in "
                         f"[0, {spec.max_speed:g}] m/s (BodySpec.max_speed)")
    w = _finite(body, "angular velocity", angular_velocity, "rad/s")
    if abs(w) > spec.max_angular_speed:
        raise ValueError(f"body {body.name!r}: angular velocity = {w!r} rad/s is not allowed: "
                         f"must be in [-{spec.max_angular_speed:g}, {spec.max_angular_speed:g}]"
                         " rad/s (BodySpec.max_angular_speed)")
    a = _bound(body, "acceleration", acceleration, spec.max_acceleration, "m/s^2",
               "max_acceleration")
    al = _bound(body, "angular acceleration", angular_acceleration,
                spec.max_angular_acceleration, "rad/s^2", "max_angular_acceleration")
    return (vx, vy), w, a, al


def _finite(body, name, v, unit) -> float:
    if not is_finite_number(v):
        raise ValueError(f"body {body.name!r}: {name} = {v!r} {unit} must be a finite number")
    return float(v)


def _bound(body, name, v, top, unit, field) -> float:
    if v is None:
        return float(top)
    v = _finite(body, name, v, unit)
    if not 0.0 < v <= top:
        raise ValueError(f"body {body.name!r}: {name} = {v!r} {unit} is not allowed: must be in "
                         f"(0, {top:g}] {unit} (BodySpec.{field})")
    return v
