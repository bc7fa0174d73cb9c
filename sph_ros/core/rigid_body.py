"""One rigid body's state and motion in the container frame: pose (centroid, angle), twist, and
for each kind how it moves.

- fixed: never moves;
- driven: the kinematics of a commanded twist reached at bounded accelerations (the container's
  own, frame.ContainerFrame, with the pivot at the centroid), stopped at the walls;
- free: Newton-Euler. mass = density x area, moment of inertia = density x polar moment (per
  metre of depth); the force of the container frame (gravity and the frame's motion, frame.py)
  acts on the centroid, and its Euler term -alpha I turns it (centrifugal and Coriolis forces
  have no torque about the centroid).

Two integrations of a free body, one per coupling (bodies.py):
- explicit (WCSPH): kick(dt, F, tau) with the liquid's force of the current state, as the liquid
  is kicked; momentum is exchanged pair by pair, to round-off;
- added-mass corrected (DFSPH): the liquid is solved for a body moving at a predicted velocity U
  (its last increment repeated), and then

      (M + A) (V' - V) = J + M b dt + A (U - V)        and the same for the rotation,

  with J the liquid's impulse over the step and A an estimate of the added mass. An implicit
  pressure solve answers a body's acceleration at once with an added-mass force -m_a a, so the
  plain update (A = 0) multiplies an error in the predicted increment by -m_a / M every step
  and diverges for bodies lighter than the liquid they move (Causin, Gerbeau & Nobile 2005);
  with A the factor is (A - m_a) / (M + A), below 1 in size for any A > (m_a - M) / 2. The
  correction changes no state of equilibrium (there V' = V = U), and its momentum defect
  A (U - V') telescopes over the steps to A times the difference of the first and last
  increments. It is the added-mass correction of Banks, Henshaw & Sjogreen (J. Comput. Phys.
  245, 2013) and the AMP schemes of Banks et al. (J. Comput. Phys. 343, 2017), with A from
  potential flow: an ellipse with half axes (a, b) has the added masses rho pi b^2 and
  rho pi a^2 along its axes and rho pi (a^2 - b^2)^2 / 8 for the rotation (Lamb,
  Hydrodynamics, sec. 72). A takes ADDED_MASS_FACTOR x these for the body's half extents,
  so that a wall or the floor beside the body, which raise the added mass, stay inside the
  stable range.

Contact with the walls (free bodies): the body's surface is kept CONTACT_GAP dx from every wall
(so that liquid caught between them still fits, at the walls' and the body's clamp distances).
At the corners (a circle's extreme points) within CONTACT_REACH dx of that gap, inelastic
impulses with Coulomb friction let the body approach a wall only as far as the gap in the next
step (speculative contact: a body resting on the floor neither sinks into it nor hovers over
it), and its pose is moved back out of any overlap.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .body_shapes import CIRCLE
from .body_spec import BodySpec
from .frame import ContainerFrame
from .numba_config import JIT

CONTACT_STEP = 0.5        # explicit coupling: dt <= this x 1 / (the body's frequency on the
                          # weakly compressible liquid's stiffness)
ADDED_MASS_FACTOR = 1.5   # A = this x the potential-flow added mass of the body's half extents
ROTATION_FLOOR = 0.05     # A's rotational part is at least this share of a circle's
                          # rho pi r^4 / 8 with r the larger half extent: a circle's potential
                          # flow gives it none, its boundary particles' viscous drag does
CONTACT_GAP = 0.5         # x dx: the gap a free body keeps from the walls
FRICTION = 0.3            # Coulomb friction of a free body on the walls
CONTACT_ITERATIONS = 10   # sequential impulse sweeps over a body's contact points
CONTACT_REACH = 0.5       # x dx: corners this close to the gap are contacts


@njit(**JIT)
def sequential_impulses(arms, normals, wall_v, allowed, v, w, inv_m, inv_i, friction,
                        iterations):
    """Contact impulses on a body moving at (v, w) (v is changed in place): at each contact
    (arm r from the centroid, wall normal n, wall velocity, allowed normal speed) the normal
    impulse brings the relative normal speed up to the allowed one and Coulomb friction stops
    the sliding, each contact's accumulated normal impulse kept >= 0 and its friction within
    `friction` times it (sequential impulses). Returns (w, J_x, J_y, L)."""
    k = arms.shape[0]
    held = np.zeros((k, 2))
    jx = jy = L = 0.0
    for _ in range(iterations):
        for c in range(k):
            rx, ry = arms[c, 0], arms[c, 1]
            nx, ny = normals[c, 0], normals[c, 1]
            tx, ty = -ny, nx
            for axis in range(2):
                ax, ay = (nx, ny) if axis == 0 else (tx, ty)
                relx = v[0] - w * ry - wall_v[c, 0]
                rely = v[1] + w * rx - wall_v[c, 1]
                arm = rx * ay - ry * ax
                u = relx * ax + rely * ay - (allowed[c] if axis == 0 else 0.0)
                p = held[c, axis] - u / (inv_m + arm * arm * inv_i)
                if axis == 0:
                    p = max(p, 0.0)
                else:
                    p = max(-friction * held[c, 0], min(friction * held[c, 0], p))
                d = p - held[c, axis]
                held[c, axis] = p
                v[0] += d * ax * inv_m
                v[1] += d * ay * inv_m
                w += d * arm * inv_i
                jx += d * ax
                jy += d * ay
                L += d * arm
    return w, jx, jy, L


def _rot(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


class RigidBody:
    """State of one body. Vectors are container-frame numpy pairs; angles counter-clockwise."""

    def __init__(self, spec: BodySpec, rest_density: float, dx: float):
        self.spec, self.name, self.kind = spec, spec.name, spec.kind
        self.dx = float(dx)                 # the particle spacing of the simulation
        self.shape = spec.make_shape()
        self.position = np.array(spec.position, dtype=np.float64)
        self.angle = float(spec.angle)
        moving = spec.kind != "fixed"
        self.velocity = np.array(spec.velocity if moving else (0.0, 0.0), dtype=np.float64)
        self.angular_velocity = float(spec.angular_velocity) if moving else 0.0
        self.mass = spec.density * self.shape.area if spec.kind == "free" else math.inf
        self.inertia = spec.density * self.shape.polar_moment if spec.kind == "free" else math.inf
        S, R = self.shape.surface_moments()
        self.surface = (float(np.linalg.eigvalsh(S).max()), R)   # its largest axis, turning
        a, b = self.shape.half_extents
        r = max(a, b)
        self.added_mass = ADDED_MASS_FACTOR * rest_density * math.pi * np.array([b * b, a * a])
        self.added_inertia = ADDED_MASS_FACTOR * rest_density * math.pi / 8.0 * max(
            (a * a - b * b) ** 2, ROTATION_FLOOR * r ** 4)
        # the velocity the liquid sees during a step (added-mass coupling), and the last
        # increment of a free body's velocity
        self.seen_velocity = self.velocity.copy()
        self.seen_angular_velocity = self.angular_velocity
        # over the last velocity update (a driven body's: its command ramp's)
        self.acceleration = np.zeros(2)
        self.angular_acceleration = 0.0
        self.motion = None
        if spec.kind == "driven":
            self.motion = ContainerFrame((0.0, 0.0))
            self.motion.place(position=tuple(self.position), angle=self.angle,
                              velocity=tuple(self.velocity),
                              angular_velocity=self.angular_velocity)

    # ---- state ------------------------------------------------------------------------
    def snapshot(self):
        motion = self.motion.snapshot() if self.motion is not None else None
        return (self.position.copy(), self.angle, self.velocity.copy(), self.angular_velocity,
                self.seen_velocity.copy(), self.seen_angular_velocity, self.acceleration.copy(),
                self.angular_acceleration, motion)

    def restore(self, snap) -> None:
        (p, self.angle, v, self.angular_velocity, u, self.seen_angular_velocity, a,
         self.angular_acceleration, motion) = snap
        self.position, self.velocity, self.seen_velocity = p.copy(), v.copy(), u.copy()
        self.acceleration = a.copy()
        if motion is not None:
            self.motion.restore(motion)

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Container-frame positions of body-frame points."""
        return self.position + np.asarray(local) @ _rot(self.angle).T

    def to_body(self, points: np.ndarray) -> np.ndarray:
        return (np.asarray(points, dtype=np.float64) - self.position) @ _rot(self.angle)

    def outline(self) -> np.ndarray:
        """The surface as a closed polygon in the container frame."""
        return self.to_world(self.shape.outline())

    def extent(self) -> tuple:
        """(x_min, y_min, x_max, y_max) of the body in the container frame."""
        pts = self._support_points()
        return (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()),
                float(pts[:, 1].max()))

    def _support_points(self) -> np.ndarray:
        """The points that touch a wall first: a polygon's corners, a circle's four extremes."""
        if self.shape.kind == CIRCLE:
            r = self.shape.radius
            return self.position + np.array([[-r, 0.0], [r, 0.0], [0.0, -r], [0.0, r]])
        return self.to_world(self.shape.vertices)

    def stiffness_step_limit(self, sound_speed: float, rest_density: float, h: float) -> float:
        """The largest step of the explicit coupling with a weakly compressible liquid. Pushed
        by d into the liquid, a body compresses a layer about h deep over the surface facing
        it, which pushes back with rho0 c0^2 (d / h) per area: a spring K = rho0 c0^2 S / h
        (S = the integral of n n^T over the surface; for a rotation K = rho0 c0^2 R / h, R the
        integral of (r x n)^2), whose frequency sqrt(K / M) an explicit step must resolve like
        any other. It exceeds the liquid's own, c0 / h, only for a body lighter than a layer
        h thick around it (measured: a box of 0.01 rho0, 0.3 x 0.2 m at dx = 0.04 m, lighter
        than one liquid particle, blew up at the sound-speed step; 0.05 rho0 did not)."""
        if self.kind != "free" or sound_speed <= 0.0:
            return math.inf
        S, R = self.surface
        stiff = rest_density * sound_speed ** 2 / h
        dt = CONTACT_STEP * math.sqrt(self.mass / (stiff * S))
        return min(dt, CONTACT_STEP * math.sqrt(self.inertia / (stiff * R))) if R > 0.0 else dt

    @property
    def speed_bound(self) -> float:
        """The fastest speed of a point of the body (centroid speed + |omega| circumradius)."""
        return (float(np.hypot(*self.velocity))
                + abs(self.angular_velocity) * self.shape.circumradius)

    # ---- driven ---------------------------------------------------------------------
    def command(self, velocity, angular_velocity, acceleration, angular_acceleration) -> None:
        self.motion.command(velocity, angular_velocity, acceleration, angular_acceleration)
        self._sync_motion()

    def _sync_motion(self) -> None:
        m = self.motion
        self.position = np.array(m.position, dtype=np.float64)
        self.angle = m.angle
        self.velocity = np.array(m.velocity, dtype=np.float64)
        self.angular_velocity = m.angular_velocity
        self.acceleration = np.array(m.acceleration, dtype=np.float64)
        self.angular_acceleration = m.angular_acceleration

    # ---- the pose over a step ---------------------------------------------------------
    def drift(self, dt: float, walls, gap: float, use_seen: bool):
        """Move the body over dt: a driven one along its command (stopped at the walls), a free
        one at its velocity (at the predicted one with the added-mass coupling), then out of
        any wall overlap. Returns the walls' impulse on a free body, (J_x, J_y, L)."""
        if self.kind == "fixed":
            return 0.0, 0.0, 0.0
        if self.kind == "driven":
            self.motion.advance(dt)
            self._sync_motion()
            self._stop_driven_at_walls(walls)
            return 0.0, 0.0, 0.0
        v = self.seen_velocity if use_seen else self.velocity
        w = self.seen_angular_velocity if use_seen else self.angular_velocity
        self.position = self.position + dt * v
        self.angle = math.remainder(self.angle + dt * w, 2.0 * math.pi)
        self._push_out_of_walls(walls, gap)
        return self.resolve_contacts(walls, gap, dt) if not use_seen else (0.0, 0.0, 0.0)

    def _overlaps(self, walls, gap: float) -> np.ndarray:
        """How far the body reaches into the gap before each wall (left, right, bottom, top)."""
        x0, y0, x1, y1 = self.extent()
        W, H = walls.size
        return np.array([gap - x0, x1 - (W - gap), gap - y0, y1 - (H - gap)])

    def _push_out_of_walls(self, walls, gap: float) -> None:
        over = np.maximum(self._overlaps(walls, gap), 0.0)
        self.position = self.position + np.array([over[0] - over[1], over[2] - over[3]])

    def _stop_driven_at_walls(self, walls) -> None:
        """A driven body commanded into a wall stops at it: pose moved back, its velocity and
        commanded velocity toward that wall set to zero."""
        over = self._overlaps(walls, 0.0)
        if not np.any(over > 0.0):
            return
        m = self.motion
        shift = np.maximum(over, 0.0)
        px, py = m.position
        m.position = (px + shift[0] - shift[1], py + shift[2] - shift[3])
        vel, cmd = list(m.velocity), list(m.commanded_velocity)
        for axis, (low, high) in enumerate(((over[0], over[1]), (over[2], over[3]))):
            if low > 0.0:
                vel[axis], cmd[axis] = max(vel[axis], 0.0), max(cmd[axis], 0.0)
            if high > 0.0:
                vel[axis], cmd[axis] = min(vel[axis], 0.0), min(cmd[axis], 0.0)
        m.velocity, m.commanded_velocity = tuple(vel), tuple(cmd)
        self._sync_motion()

    # ---- contact with the walls (free bodies) -----------------------------------------
    def _contact_points(self, walls, gap: float, dt: float) -> list:
        """(arm from the centroid, wall normal, wall velocity, allowed normal speed) of each
        support point within CONTACT_REACH dx of the gap before a wall; the allowed speed
        closes what is left of the gap in dt (negative: an approach)."""
        W, H = walls.size
        vW, vH = walls.velocity
        reach = gap + CONTACT_REACH * self.dx
        out = []
        for p in self._support_points():
            for normal, wall_v, dist in (((1.0, 0.0), (0.0, 0.0), p[0]),
                                         ((-1.0, 0.0), (vW, 0.0), W - p[0]),
                                         ((0.0, 1.0), (0.0, 0.0), p[1]),
                                         ((0.0, -1.0), (0.0, vH), H - p[1])):
                if dist <= reach:
                    allowed = -max(dist - gap, 0.0) / dt if dt > 0.0 else 0.0
                    out.append((p - self.position, np.array(normal), np.array(wall_v), allowed))
        return out

    def resolve_contacts(self, walls, gap: float, dt: float, velocity=None,
                         angular_velocity=None, record: bool = True):
        """Inelastic impulses with Coulomb friction at the support points near a wall, so that
        none comes closer to it than `gap` within dt (sequential_impulses). On the body's own
        velocity (returns the walls' impulse (J_x, J_y, L about the centroid)), or on a given
        one, returned changed (no impulse counted: a prediction)."""
        v = self.velocity.copy() if velocity is None else np.array(velocity, dtype=np.float64)
        w = self.angular_velocity if angular_velocity is None else float(angular_velocity)
        contacts = self._contact_points(walls, gap, dt)
        J = (0.0, 0.0, 0.0)
        if contacts:
            arms, normals, wall_v, allowed = (np.array(c) for c in zip(*contacts))
            w, jx, jy, L = sequential_impulses(arms, normals, wall_v, allowed, v, w,
                                               1.0 / self.mass, 1.0 / self.inertia, FRICTION,
                                               CONTACT_ITERATIONS)
            J = (jx, jy, L)
        if velocity is not None or not record:
            return v, w
        self.velocity, self.angular_velocity = v, w
        return J

    # ---- free bodies: velocity updates ------------------------------------------------
    def kick(self, dt: float, force, torque: float, body_force, body_torque: float) -> None:
        """Explicit: v += dt (F / M + b), omega += dt (tau + tau_b) / I."""
        self.velocity = self.velocity + dt * (np.asarray(force) / self.mass + body_force)
        self.angular_velocity += dt * (torque + body_torque) / self.inertia

    def take_impulse(self, jx: float, jy: float, l: float) -> None:
        self.velocity = self.velocity + np.array([jx, jy]) / self.mass
        self.angular_velocity += l / self.inertia

    def settle(self, dt: float, impulse, body_force, body_torque: float, walls, gap: float):
        """The added-mass corrected update over a step in which the liquid saw the body move at
        seen_velocity and gave it `impulse` (J_x, J_y, L); then the wall contacts, and the next
        step's prediction (this increment repeated, kept off the walls). Returns the walls'
        impulse and the correction's momentum defect A (U - V') (its linear part, and its
        angular part about the centroid)."""
        R = _rot(self.angle)
        A = R @ np.diag(self.added_mass) @ R.T
        rhs = (np.array(impulse[:2]) + self.mass * dt * np.asarray(body_force)
               + A @ (self.seen_velocity - self.velocity))
        dv = np.linalg.solve(self.mass * np.eye(2) + A, rhs)
        dw = ((impulse[2] + dt * body_torque + self.added_inertia
               * (self.seen_angular_velocity - self.angular_velocity))
              / (self.inertia + self.added_inertia))
        self.velocity = self.velocity + dv
        self.angular_velocity += dw
        defect = (A @ (self.seen_velocity - self.velocity),
                  self.added_inertia * (self.seen_angular_velocity - self.angular_velocity))
        if dt > 0.0:
            self.acceleration, self.angular_acceleration = dv / dt, dw / dt
        contact = self.resolve_contacts(walls, gap, dt)
        self.seen_velocity, self.seen_angular_velocity = self.resolve_contacts(
            walls, gap, dt, self.velocity + dv, self.angular_velocity + dw, record=False)
        return contact, defect
