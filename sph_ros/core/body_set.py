"""A simulation's rigid bodies as its public API sees them: their names and descriptions, their
states, wrenches and outlines, the commands and twist programs of driven bodies, the container
sizes that keep clear of them, and their diagnostics. Simulation composes one (`body_set`) and
offers these as its body_* methods; the coupling to the liquid is the Fluid's (bodies.py,
body_passes.py).
"""
from __future__ import annotations

import numpy as np

from .body_checks import BodyState, check_placement, check_twist
from .body_program import TwistProgram
from .rigid_body import CONTACT_GAP


class BodySet:
    """The bodies of `bodies` (bodies.Bodies, or None for a simulation without bodies), and
    the twist programs running on them."""

    def __init__(self, bodies):
        self.bodies = bodies
        self.programs: dict[str, tuple] = {}   # name -> (TwistProgram, start time, index)

    def __bool__(self) -> bool:
        return bool(self.bodies)

    @property
    def names(self) -> tuple:
        """The names of the rigid bodies, in the order they were given."""
        B = self.bodies
        return tuple(b.name for b in B.items) if B else ()

    def body(self, name: str):
        """The rigid_body.RigidBody called `name`; ValueError naming the bodies if none is."""
        B = self.bodies
        if not B or name not in B.index:
            raise ValueError(f"unknown body {name!r}; the bodies are {list(self.names)}")
        return B.items[B.index[name]]

    def check_placement(self, config, container, positions) -> None:
        """Every body fits the container and the liquid at its start (body_checks)."""
        if self.bodies:
            check_placement(self.bodies.items, config, container, positions)

    # ---- state ----------------------------------------------------------------------------
    def spec(self, name: str):
        return self.body(name).spec

    def state(self, name: str) -> BodyState:
        """Pose, twist and the liquid's mean wrench over the last step()/advance() call, in the
        container frame."""
        b = self.body(name)
        fx, fy, tz = self.wrench(name)
        return BodyState(name, b.kind, (float(b.position[0]), float(b.position[1])),
                         float(b.angle), (float(b.velocity[0]), float(b.velocity[1])),
                         float(b.angular_velocity), (fx, fy), tz)

    def wrench(self, name: str) -> tuple:
        """(F_x [N/m], F_y [N/m], torque about the centroid [N m/m]) of the liquid on the body,
        averaged over the last step()/advance() call."""
        self.body(name)
        return self.bodies.mean_wrench(self.bodies.index[name])

    def outline(self, name: str) -> np.ndarray:
        return self.body(name).outline()

    @property
    def area(self) -> float:
        """The bodies' area [m^2] (what the container holds besides the liquid)."""
        return sum(b.shape.area for b in self.bodies.items) if self.bodies else 0.0

    # ---- commands -------------------------------------------------------------------------
    def set_motion(self, name: str, velocity, angular_velocity, acceleration,
                   angular_acceleration) -> None:
        """A driven body's twist command (body_checks.check_twist); ends its program."""
        body = self.body(name)
        v, w, a, al = check_twist(body, velocity, angular_velocity, acceleration,
                                  angular_acceleration)
        body.command(v, w, a, al)
        self.programs.pop(name, None)

    def set_program(self, name: str, program: TwistProgram, now: float) -> None:
        """Run a driven body through `program` from simulated time `now`; each of its commands
        is checked as set_motion checks one."""
        body = self.body(name)
        if not isinstance(program, TwistProgram):
            raise ValueError(f"body {name!r}: a program must be a TwistProgram, got {program!r}")
        for _, v, w in program.steps:
            check_twist(body, v, w, None, None)
        self.programs[name] = (program, now, None)

    def run_programs(self, now: float) -> None:
        """Issue every program's command that the clock (`now`) has reached."""
        for name, (program, t0, last) in list(self.programs.items()):
            index = program.index_at(now - t0)
            if index != last:
                _, v, w = program.steps[index[1]]
                body = self.body(name)
                body.command(*check_twist(body, v, w, None, None))
                self.programs[name] = (program, t0, index)

    # ---- the container around them --------------------------------------------------------
    def fit_container(self, W: float, H: float, reason, config):
        """(W, H, reason) raised where the walls would cut through a body: fixed and driven
        bodies keep their place (the walls stop a spacing beyond them), a free body must fit
        with its wall gap on each side."""
        if not self.bodies:
            return W, H, reason
        W0, H0 = W, H
        for b in self.bodies.items:
            x0, y0, x1, y1 = b.extent()
            if b.kind == "free":
                gap = 2.0 * CONTACT_GAP * config.dx
                W, H = max(W, x1 - x0 + gap), max(H, y1 - y0 + gap)
            else:
                W, H = max(W, x1 + config.dx), max(H, y1 + config.dx)
        if (W, H) == (W0, H0):
            return W, H, reason
        why = f"clamped to {W:.4g} x {H:.4g} m: the walls may not cut through a body"
        return W, H, (reason + "; " + why) if reason else why

    # ---- the clock's calls ------------------------------------------------------------------
    def start_call(self) -> None:
        """A step()/advance() call begins: the wrench meters start from zero."""
        if self.bodies:
            self.bodies.start_call()

    def start_substep(self, now: float) -> None:
        if self.programs:
            self.run_programs(now)
        if self.bodies:
            self.bodies.start_substep()

    def end_substep(self, dt: float) -> None:
        if self.bodies:
            self.bodies.duration += dt

    def snapshot(self):
        return dict(self.programs)

    def restore(self, snap) -> None:
        self.programs = dict(snap)

    # ---- diagnostics ----------------------------------------------------------------------
    def diagnostics(self) -> dict:
        """body_corrections, and each body's pose, twist and wrench as body_NAME_KEY (none
        without bodies)."""
        if not self.bodies:
            return {}
        d = {"body_corrections": self.bodies.corrections}
        for name in self.names:
            st = self.state(name)
            for key, value in (("x", st.position[0]), ("y", st.position[1]),
                               ("angle", st.angle), ("vx", st.velocity[0]),
                               ("vy", st.velocity[1]), ("angular_velocity", st.angular_velocity),
                               ("force_x", st.force[0]), ("force_y", st.force[1]),
                               ("torque", st.torque)):
                d[f"body_{name}_{key}"] = value
        return d
