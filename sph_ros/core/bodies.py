"""The rigid bodies of a simulation and their boundary particles, as the Fluid uses them.

Boundary particles (body_shapes.py) are laid out once, in each body's frame; the Fluid puts them
after the wall images in its combined arrays (rows start..start + count, body_coupling.py) at
every step. The coupling follows the solver's time integration (rigid_body.py):

- every pair pass the Fluid runs adds the bodies' reaction to `force`, which so mirrors the
  pair part of the acceleration the liquid is about to be kicked with; kick(dt) turns it into
  an impulse (`force` is cleared where the liquid's acceleration is set anew,
  Fluid.non_pressure_acceleration);
- pair impulses (the artificial viscosity's sweep), DFSPH's solves and the clamp that keeps
  liquid particles out of a body add the impulses they give;
- explicit coupling (WCSPH): a free body takes what it was given at each kick, with its own body
  force over the same dt; added-mass coupling (DFSPH): it is given nothing until settle(dt) at
  the end of the step, and the liquid sees it move at its predicted velocity meanwhile.

Every impulse is also booked to the call's meter (the mean wrench over the last
step()/advance(), as the container's), and to the sub-step's totals about the container's
origin (the walls' momentum balance, wall_wrench.ImpulseMeter).
"""
from __future__ import annotations

import math

import numpy as np

from .body_coupling import clamp_out_of_bodies, place_rows, rows_near_bodies
from .body_shapes import MAX_VERTICES
from .neighbours import sort_by_cell
from .rigid_body import CONTACT_GAP, RigidBody


class Bodies:
    def __init__(self, specs, config, added_mass: bool):
        self.items = [RigidBody(s, config.rest_density, config.dx) for s in specs]
        self.index = {b.name: k for k, b in enumerate(self.items)}
        self.added_mass = bool(added_mass)
        self.dx = config.dx
        self.rest_density = config.rest_density
        # layers as deep as a liquid particle at the surface sees, and one more
        depth = config.support + config.dx
        local = [b.shape.boundary_particles(config.dx, depth) for b in self.items]
        self.local = np.ascontiguousarray(np.vstack(local))
        self.owner = np.concatenate([np.full(len(p), k, dtype=np.int64)
                                     for k, p in enumerate(local)])
        self.start = 0                          # their first row in the combined arrays
        self.rows = np.zeros(0, dtype=np.int64)  # liquid particles with body neighbours
        B = len(self.items)
        self.force = np.zeros((B, 3))           # reaction to the current pair accelerations
        self.pending = np.zeros((B, 3))         # impulses given and not yet taken
        self.corrections = 0                    # liquid particles the clamp moved, in total
        # the added-mass correction's momentum defect, in total (rigid_body.py): a free body's
        # momentum is its start's + the liquid's and walls' impulses + body force + this
        self.defect = np.zeros((len(self.items), 3))
        self._ref = self.poses()                # poses at the last neighbour build
        tables = [b.shape.distance_table() for b in self.items]
        self.kinds = np.array([t[0] for t in tables], dtype=np.int64)
        self.radii = np.array([t[1] for t in tables])
        self.verts = np.array([t[2] for t in tables]).reshape(B, MAX_VERTICES, 2)
        self.nverts = np.array([t[3] for t in tables], dtype=np.int64)
        # the clamp's constants: each body's reach, and 1 / mass, 1 / inertia (0: unyielding)
        self._reach = np.array([b.shape.circumradius for b in self.items])
        self._inv_mass = np.array([1.0 / b.mass for b in self.items])
        self._inv_inertia = np.array([1.0 / b.inertia for b in self.items])
        self.start_call()
        self.start_substep()

    def __len__(self) -> int:
        return len(self.items)

    @property
    def count(self) -> int:
        """Boundary particles of all bodies."""
        return self.local.shape[0]

    # ---- poses and rows -----------------------------------------------------------------
    def poses(self) -> np.ndarray:
        """(B, 4): x, y, cos, sin of each body."""
        return np.array([(b.position[0], b.position[1], math.cos(b.angle), math.sin(b.angle))
                         for b in self.items])

    def twists(self) -> np.ndarray:
        """(B, 3): v_x, v_y, omega of each body as the liquid sees it now (a free body's
        predicted velocity with the added-mass coupling)."""
        seen = self.added_mass
        out = np.empty((len(self.items), 3))
        for k, b in enumerate(self.items):
            free = seen and b.kind == "free"
            v = b.seen_velocity if free else b.velocity
            out[k] = (v[0], v[1], b.seen_angular_velocity if free else b.angular_velocity)
        return out

    def accelerations(self) -> np.ndarray:
        """(B, 3): a_x, a_y, angular acceleration of each driven body (its command's), zero for
        the others, for the boundary pressure (which adds every body's centripetal
        -omega^2 r). A free body's own acceleration is left out: it follows from that
        pressure, and fed back (explicitly) it raises the pressure on the body's leading face
        by rho0 a dx, a gain of rho0 dx (perimeter) / M on its next acceleration, over 10 for a
        box of 0.05 rho0 (which diverged in 10 steps with it)."""
        return np.array([(b.acceleration[0], b.acceleration[1], b.angular_acceleration)
                         if b.kind == "driven" else (0.0, 0.0, 0.0) for b in self.items])

    def grid(self, radius: float):
        """The boundary particles at the current poses sorted into cells (the neighbour list's
        third grid: sorted positions, cell_start, geometry); their rows follow this order."""
        pos = np.empty((self.count, 2))
        vel = np.empty((self.count, 2))
        place_rows(self.local, self.owner, self.poses(), self.twists(), 0, pos, vel)
        order, cell_start, geometry = sort_by_cell(pos, radius, self.count)
        self.local = np.ascontiguousarray(self.local[order])
        self.owner = np.ascontiguousarray(self.owner[order])
        return np.ascontiguousarray(pos[order]), cell_start, geometry

    def built(self, start: int, nbr: np.ndarray, count: np.ndarray) -> None:
        """The neighbour list (nbr, count) was built with the boundary particles from row
        `start` on."""
        self.start = start
        self.rows = rows_near_bodies(count.shape[0], nbr, count, start)
        self._ref = self.poses()

    def travel(self) -> float:
        """The furthest any boundary particle moved since the last neighbour build."""
        now = self.poses()
        out = 0.0
        for k, b in enumerate(self.items):
            turn = abs(math.atan2(now[k, 3] * self._ref[k, 2] - now[k, 2] * self._ref[k, 3],
                                  now[k, 2] * self._ref[k, 2] + now[k, 3] * self._ref[k, 3]))
            out = max(out, math.hypot(now[k, 0] - self._ref[k, 0], now[k, 1] - self._ref[k, 1])
                      + turn * b.shape.circumradius)
        return out

    def write_rows(self, all_pos, all_vel, all_rho, rest_density: float) -> None:
        """The boundary particles' rows at the current poses and velocities."""
        place_rows(self.local, self.owner, self.poses(), self.twists(), self.start, all_pos,
                   all_vel)
        all_rho[self.start:] = rest_density

    def step_limit(self, sound_speed: float, h: float) -> float:
        """The explicit coupling's step limit (rigid_body.RigidBody.stiffness_step_limit);
        none with the added-mass coupling."""
        if self.added_mass:
            return math.inf
        return min(b.stiffness_step_limit(sound_speed, self.rest_density, h)
                   for b in self.items)

    @property
    def max_speed(self) -> float:
        """The fastest point of any body [m/s] (for the CFL limit)."""
        return max(b.speed_bound for b in self.items)

    # ---- impulses -------------------------------------------------------------------------
    def give(self, impulse: np.ndarray) -> None:
        """The liquid gave each body (J_x, J_y, L about its centroid)."""
        self.pending += impulse
        self._book(impulse, self.liquid)

    def _book(self, impulse: np.ndarray, meter: np.ndarray) -> None:
        """Into the call's per-body meter, and the sub-step's totals about the origin."""
        meter += impulse
        sub = self.sub_liquid if meter is self.liquid else self.sub_contact
        for k, b in enumerate(self.items):
            jx, jy, l = impulse[k]
            sub += (jx, jy, l + b.position[0] * jy - b.position[1] * jx)

    def kick(self, dt: float, body_force, walls) -> None:
        """The liquid's force of the current pair passes over dt; with the explicit coupling a
        free body takes it (and anything given since the last kick) now, with its own body
        force over dt, and then the walls' contact impulses. `body_force(body)` ->
        ((b_x, b_y), torque)."""
        self.give(dt * self.force)
        if self.added_mass:
            return
        gap = CONTACT_GAP * self.dx
        for k, b in enumerate(self.items):
            if b.kind == "free":
                v, w = b.velocity, b.angular_velocity
                b.take_impulse(*self.pending[k])
                bf, tau = body_force(b)
                b.kick(dt, (0.0, 0.0), 0.0, bf, tau)
                self._contact(b, b.resolve_contacts(walls, gap, dt))
                if dt > 0.0:
                    b.acceleration = (b.velocity - v) / dt
                    b.angular_acceleration = (b.angular_velocity - w) / dt
        self.pending[:] = 0.0

    def drift(self, dt: float, walls) -> None:
        gap = CONTACT_GAP * self.dx
        for b in self.items:
            self._contact(b, b.drift(dt, walls, gap, self.added_mass))

    def _contact(self, body, impulse) -> None:
        if any(impulse):
            k = self.index[body.name]
            one = np.zeros_like(self.force)
            one[k] = impulse
            self._book(one, self.contact)

    def settle(self, dt: float, walls, body_force) -> None:
        """Added-mass coupling, at the end of a step: each free body takes the step's impulses
        (rigid_body.RigidBody.settle)."""
        gap = CONTACT_GAP * self.dx
        for k, b in enumerate(self.items):
            if b.kind == "free":
                bf, tau = body_force(b)
                contact, (dp, dl) = b.settle(dt, self.pending[k], bf, tau, walls, gap)
                self._contact(b, contact)
                self.defect[k] += (dp[0], dp[1], dl)
        self.pending[:] = 0.0

    def clamp(self, pos, vel, walls, inset: float, wall_inset: float, mass: float) -> int:
        """Keep the liquid `inset` outside every body (body_coupling.clamp_out_of_bodies)."""
        out = np.zeros_like(self.force)
        W, H = walls.size
        moved = clamp_out_of_bodies(pos, vel, self.poses(), self.twists(), self.kinds,
                                    self.radii, self.verts, self.nverts, self._reach + inset,
                                    inset, W, H, wall_inset, mass, self._inv_mass,
                                    self._inv_inertia, out)
        if moved:
            self.give(out)
            self.corrections += moved
        return moved

    # ---- meters -------------------------------------------------------------------------
    def start_call(self) -> None:
        """A step()/advance() call begins: its wrench meters start from zero."""
        B = len(self.items)
        self.liquid = np.zeros((B, 3))       # impulse of the liquid on each body
        self.contact = np.zeros((B, 3))      # impulse of the walls on each free body
        self.duration = 0.0

    def start_substep(self) -> None:
        self.sub_liquid = np.zeros(3)        # (J_x, J_y, L about the container origin)
        self.sub_contact = np.zeros(3)

    def mean_wrench(self, k: int) -> tuple:
        """(F_x, F_y, torque about the centroid) of the liquid on body k, averaged over the
        last call."""
        if self.duration <= 0.0:
            return 0.0, 0.0, 0.0
        f = self.liquid[k] / self.duration
        return float(f[0]), float(f[1]), float(f[2])

    # ---- divergence guard -----------------------------------------------------------------
    def snapshot(self):
        return ([b.snapshot() for b in self.items], self.force.copy(), self.pending.copy(),
                self.corrections, self.defect.copy())

    def restore(self, snap) -> None:
        states, force, pending, self.corrections, defect = snap
        for b, s in zip(self.items, states):
            b.restore(s)
        self.force, self.pending, self.defect = force.copy(), pending.copy(), defect.copy()
