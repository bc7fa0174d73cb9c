"""The bodies' side of the Fluid's passes: what the Fluid runs, with rigid bodies, beside the
liquid's own passes. Each method is the coupling of one pass (body_coupling.py has the kernels,
bodies.py the bodies' state and the impulses' book-keeping, docs/bodies.md the model):

- the boundary particles' pressure, continued from the liquid's (with the hydrostatic term);
- the bodies' reaction to a pair pass (pressure, viscosities, near-pressure);
- the artificial viscosity's exact pair impulses with the boundary particles;
- the impulse of the stiffness a DFSPH solve pushed;
- the bodies' drift and the clamp that keeps the liquid out of them;
- a free body's kick (explicit coupling) or settle (added-mass coupling), with the container
  frame's body force at its centroid.

A Fluid without bodies has none of this (Fluid.body_passes is None), so none of it runs.
"""
from __future__ import annotations

import numpy as np

from .body_coupling import (body_reaction, boundary_pressure, stiffness_impulse,
                            viscous_impulses)

# The drift's clamp keeps the liquid this many spacings outside a body's surface, which lies
# half a spacing outside its first layer of boundary particles as a wall lies half a spacing
# outside the first row of images (the walls' clamp keeps fluid.WALL_INSET).
BODY_INSET = 0.25


class BodyPasses:
    """The coupling passes of `fluid` (a Fluid) with its `bodies` (bodies.Bodies). They read the
    Fluid's current arrays, neighbour list, config and frame at every call."""

    def __init__(self, fluid, bodies):
        self.fluid, self.bodies = fluid, bodies

    # ---- the boundary particles' values ---------------------------------------------------
    def boundary_values(self, p: np.ndarray, out: np.ndarray, hydrostatic: bool) -> None:
        """The boundary particles' rows of a per-particle value extended to them (`out`, as
        Fluid.with_ghosts builds it): a pressure continued from the liquid's around them
        (body_coupling.boundary_pressure) where the value is the hydrostatic pressure, else 0."""
        F, B = self.fluid, self.bodies
        if not hydrostatic:
            out[B.start:] = 0.0
            return
        cfg = F.config
        g = cfg.gravity
        field = (0.0, -g, 0.0, 0.0, 0.0, 0.0) if F.frame.inertial else \
            F.frame.body_force(g)[:6]
        boundary_pressure[F.density_kernel](
            F.all_pos, F.all_rho, p, B.rows, F.grid.nbr, F.grid.count, B.start,
            B.owner, cfg.support, field, B.accelerations(), B.twists(), B.poses(),
            cfg.clamp_negative_pressure, out)

    def base_alpha(self, alpha: np.ndarray) -> None:
        """A body's particles take the base artificial viscosity (as with the switch off)."""
        alpha[self.bodies.start:] = self.fluid.config.artificial_viscosity

    # ---- pair forces and impulses ---------------------------------------------------------
    def reaction(self, kid, with_av: bool, nu: float, p_all, alpha) -> None:
        """The bodies take minus the pair forces that the pass with these arguments gave the
        liquid (body_coupling.body_reaction)."""
        F, B = self.fluid, self.bodies
        cfg = F.config
        body_reaction[kid, with_av, nu > 0.0](
            F.all_pos, F.all_vel, F.all_rho, p_all, F.particles.n, B.rows,
            F.grid.nbr, F.grid.count, B.start, B.owner, cfg.mass, cfg.support, cfg.h,
            alpha, cfg.c0, nu, B.poses(), B.force)

    def viscous_impulses(self, vel: np.ndarray, dt: float, alpha, hot) -> None:
        """The artificial viscosity's pairs with a body's particles, which the sweep leaves out
        (a partner that does not move within it): serially, over the few particles beside a
        body; the bodies are given minus what the liquid took."""
        F, B = self.fluid, self.bodies
        cfg = F.config
        out = np.zeros_like(B.force)
        viscous_impulses[F.gradient_kernel](
            F.all_pos, F.all_rho, vel, F.all_vel, B.rows, F.grid.nbr,
            F.grid.count, B.start, B.owner, cfg.mass, cfg.support, cfg.h, alpha, cfg.c0, dt,
            hot, B.poses(), out)
        B.give(out)

    def solve_impulse(self, pressure: np.ndarray, before, dt: float) -> None:
        """A DFSPH solve raised the pressure it accumulates from `before` (None: from zero) to
        `pressure`: the bodies take the impulse of that stiffness, (p - p_before) / rho^2,
        pushed for dt through their pairs (body_coupling.stiffness_impulse)."""
        F, B = self.fluid, self.bodies
        P, cfg = F.particles, F.config
        dq = (pressure if before is None else pressure - before) / (P.rho * P.rho)
        out = np.zeros_like(B.force)
        stiffness_impulse[F.gradient_kernel](F.all_pos, B.rows, F.grid.nbr,
                                             F.grid.count, B.start, B.owner, dq, cfg.mass,
                                             cfg.support, dt, B.poses(), out)
        B.give(out)

    # ---- motion ---------------------------------------------------------------------------
    def drift(self, dt: float, wall_inset: float) -> None:
        """The bodies' drift, then the clamp that keeps the liquid BODY_INSET spacings outside
        them (and `wall_inset` [m] inside the walls)."""
        F, B = self.fluid, self.bodies
        dx = F.config.dx
        B.drift(dt, F.walls)
        B.clamp(F.particles.pos, F.particles.vel, F.walls, BODY_INSET * dx, wall_inset,
                F.config.mass)

    def kick(self, dt: float) -> None:
        """The bodies' side of the liquid's kick over dt (bodies.Bodies.kick)."""
        self.bodies.kick(dt, self.body_force, self.fluid.walls)

    def settle(self, dt: float) -> None:
        """The end of a step with the added-mass coupling: free bodies take the step's
        impulses (bodies.Bodies.settle); their rows carry the new predicted velocities."""
        F, B = self.fluid, self.bodies
        B.settle(dt, F.walls, self.body_force)
        B.write_rows(F.all_pos, F.all_vel, F.all_rho, F.config.rest_density)

    def body_force(self, body):
        """((b_x, b_y), torque) of the container frame's body force on a body: the acceleration
        of its centroid (frame.py's b(r, v) is linear in r and v) and the Euler torque
        -alpha I (centrifugal and Coriolis forces have none about the centroid)."""
        frame = self.fluid.frame
        g = self.fluid.config.gravity
        if frame.inertial:
            return (0.0, -g), 0.0
        b0x, b0y, kxx, kxy, kyx, kyy, two_omega = frame.body_force(g)
        (x, y), (vx, vy) = body.position, body.velocity
        return ((b0x + kxx * x + kxy * y + two_omega * vy, b0y + kyx * x + kyy * y
                 - two_omega * vx), -kxy * body.inertia)
