"""The force and torque that the liquid exerts on its container, from the wall images.

Every force a wall exerts on the liquid is a pair force between a fluid particle and a wall
image (walls.py): pressure, Monaghan's artificial viscosity, laminar viscosity and near-pressure
all act through the same pair term (pressure_force.py). By Newton's third law the container
feels minus the sum of these pair forces; each is central (along r_ij), so its torque about a
point c is (r_i - c) x f with r_i the fluid particle's position. Fluid-fluid pairs cancel in
both sums, so the result also equals -sum_i m (a_i - b_i): the liquid's momentum balance with the
body force b (tested).

Each pair is booked to the wall its image was reflected across: an image across one wall to that
wall (both components: the tangential one cancels to round-off where the image pressure is
symmetric, as at rest; a body force along the wall leaves a small one), a corner image's x
component to its side wall and its y component to the floor or ceiling. The table of these
forces, one (x, y) row per wall, is `wall_forces()`; `wrench_dict` reports each wall's outward
normal component (positive: the liquid pushes the wall outward), the total force (every
component) and the torque.

Only fluid particles within the neighbour radius of a wall can have an image among their
neighbours (an image lies as far behind its wall as its source lies in front), and those are
exactly the images' sources, so the pass visits them alone.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .kernels import specialise
from .numba_config import JIT
from .pressure_force import pair_force
from .walls import BOTTOM, LEFT, RIGHT, TOP

# out[...] of the pass: the force on each wall (x, y), rows in WALLS order, then the torque
WALLS = ("left", "right", "bottom", "top")
TORQUE = 8
_OUTWARD = ((0, -1.0), (0, 1.0), (1, -1.0), (1, 1.0))   # (component, sign) of each wall's normal


def _wall_wrench(kid, with_av, with_nu):
    @njit(**JIT)
    def wall_wrench(pos, vel, rho, p, n, nbr, count, code, rows, mass, R, h, alpha, c0, nu,
                    cx, cy, out):
        """out += the forces on the walls (out[2 w], out[2 w + 1] for wall w in WALLS order) and
        their torque about (cx, cy) (out[8]) from the pair forces between the fluid particles in
        `rows` and the images among their neighbours (the pair term of pressure_force.py)."""
        eps = 0.01 * h * h
        k_av = c0 * h * mass
        last = alpha.shape[0] - 1          # alpha as in pressure_force.py
        images_end = n + code.shape[0]
        k_nu = 16.0 * nu * mass
        for r in range(rows.shape[0]):
            i = rows[r]
            xi, yi = pos[i, 0], pos[i, 1]
            ri = rho[i]
            ai = alpha[0] if last == 0 else alpha[i]
            pri = p[i] / (ri * ri)
            for k in range(count[i]):
                j = nbr[i, k]
                if j < n or j >= images_end:     # fluid, or a body's boundary particle
                    continue
                # force of the image on fluid particle i; the wall gets -f
                fx, fy = pair_force(pos, vel, rho, p, alpha, i, j, pri, ai, last, mass, R, eps,
                                    k_av, k_nu, kid, with_av, with_nu)
                cd = code[j - n]
                xw = 0 if cd & LEFT else (1 if cd & RIGHT else -1)
                yw = 2 if cd & BOTTOM else (3 if cd & TOP else -1)
                if xw >= 0 and yw >= 0:          # corner image: each wall its normal part
                    out[2 * xw] -= fx
                    out[2 * yw + 1] -= fy
                else:
                    w = xw if xw >= 0 else yw
                    out[2 * w] -= fx
                    out[2 * w + 1] -= fy
                out[TORQUE] -= (xi - cx) * fy - (yi - cy) * fx
    return wall_wrench


wall_wrench = specialise(_wall_wrench)


def wall_table(out: np.ndarray) -> np.ndarray:
    """(4, 2): the force on each wall [N/m], rows in WALLS order, columns (x, y)."""
    return out[:8].reshape(4, 2).copy()


def wrench_dict(out: np.ndarray) -> dict:
    """The pass's output as diagnostics: total force [N/m] in container axes, torque about the
    pivot [N m/m] counter-clockwise positive, and each wall's outward normal force [N/m]."""
    table = out[:8].reshape(4, 2)
    total = table.sum(axis=0)
    d = {"wall_force_x": float(total[0]), "wall_force_y": float(total[1]),
         "wall_torque": float(out[TORQUE])}
    for name, row, (axis, sign) in zip(WALLS, table, _OUTWARD):
        d[f"wall_force_{name}"] = float(sign * row[axis])
    return d


def image_sources(src: np.ndarray) -> np.ndarray:
    """The fluid particles that have an image (each once): the only ones with image neighbours."""
    return np.unique(src)


def empty_wrench() -> np.ndarray:
    return np.zeros(9)


@njit(**JIT)
def moments(pos, vel, cx, cy):
    """(sum v_x, sum v_y, sum (r - c) x v, sum x, sum y): momentum and angular momentum about c
    per unit mass, and the first moment of position."""
    px = py = lz = sx = sy = 0.0
    for i in range(pos.shape[0]):
        x, y, vx, vy = pos[i, 0], pos[i, 1], vel[i, 0], vel[i, 1]
        px += vx
        py += vy
        lz += (x - cx) * vy - (y - cy) * vx
        sx += x
        sy += y
    return px, py, lz, sx, sy


@njit(**JIT)
def force_moments(pos, acc, cx, cy):
    """(sum a_x, sum a_y, sum (r - c) x a)."""
    fx = fy = tz = 0.0
    for i in range(pos.shape[0]):
        fx += acc[i, 0]
        fy += acc[i, 1]
        tz += (pos[i, 0] - cx) * acc[i, 1] - (pos[i, 1] - cy) * acc[i, 0]
    return fx, fy, tz


class ImpulseMeter:
    """The wrench on the container averaged over the sub-steps of one step()/advance() call,
    from the liquid's momentum balance: the walls' impulse over a sub-step is the change of the
    liquid's momentum (and angular momentum about the pivot) minus the impulse of the body and
    interaction forces. Fluid-fluid pair forces cancel, and being central so do their torques,
    so this is the images' pair forces summed over the sub-step, for either solver: the
    implicit solves' corrections and the drift clamp's contacts count with the rest. The
    external impulse follows the integrator: dt (E_n + E_n+1) / 2 for kick-drift-kick, dt E_n
    where the step applies the start-of-step force for the whole step. With rigid bodies the
    impulse the liquid gave them is taken off (it is theirs, not the walls'), and the walls'
    contact impulses on free bodies are added (bodies.py books both per sub-step)."""

    def __init__(self):
        self.impulse = np.zeros(3)        # (J_x, J_y, angular impulse) on the walls, per mass
        self.duration = 0.0
        self.mean = np.zeros(3)
        self._scratch = np.zeros((0, 2))
        self._cached = None        # (key, moments, external) at the end of the last sub-step

    def start(self) -> None:
        self.impulse[:] = 0.0
        self.duration = 0.0

    def before(self, sim) -> None:
        key = self._key(sim)
        if self._cached is not None and self._cached[0] == key:
            # the end of the previous sub-step, when nothing changed since
            self._before, self._external = self._cached[1], self._cached[2]
        else:
            self._before = self._moments(sim)
            self._external = self._external_moments(sim, self._before)

    def after(self, sim, dt: float, trapezoid: bool) -> None:
        a = self._moments(sim)
        b, e = self._before, self._external
        e1 = self._external_moments(sim, a)
        if trapezoid:
            e = tuple(0.5 * (x + y) for x, y in zip(e, e1))
        for k in range(3):   # on the walls: minus the walls' impulse on the liquid
            self.impulse[k] -= (a[k] - b[k]) - dt * e[k]
        bodies = sim.fluid.bodies
        if bodies:
            # the liquid's momentum also went to the bodies, and free bodies push on the walls
            cx, cy = sim.frame.pivot
            for jx, jy, l0 in (bodies.sub_liquid, bodies.sub_contact):
                self.impulse -= np.array([jx, jy, l0 - (cx * jy - cy * jx)]) / sim.config.mass
        self.duration += dt
        self.mean = self.impulse * (sim.config.mass / self.duration)
        self._cached = (self._key(sim), a, e1)

    @staticmethod
    def _key(sim):
        """What the moments and external forces depend on besides the particles, which change
        only in a sub-step (restoring a snapshot sets an older step count)."""
        return (sim.steps, sim.particles.n, sim.frame.snapshot(), sim.interaction, sim.config)

    @staticmethod
    def _moments(sim):
        P = sim.particles
        cx, cy = sim.frame.pivot
        return moments(P.pos, P.vel, cx, cy)

    def _external_moments(self, sim, m):
        """Sums of the body and interaction accelerations and their torque about the pivot at
        the current state (m: its moments)."""
        P, cfg = sim.particles, sim.config
        cx, cy = sim.frame.pivot
        n = P.n
        if sim.interaction is None:
            if sim.frame.inertial:
                g = cfg.gravity
                return 0.0, -g * n, -(m[3] - n * cx) * g
            bx, by, kxx, kxy, _, _, two_omega = sim.frame.body_force(cfg.gravity)
            if kxx == 0.0 and kxy == 0.0 and two_omega == 0.0:   # uniform: tilted, accelerating
                return bx * n, by * n, (m[3] - n * cx) * by - (m[4] - n * cy) * bx
        if self._scratch.shape[0] != n:
            self._scratch = np.empty((n, 2))
        sim.body_acceleration(self._scratch)
        return force_moments(P.pos, self._scratch, cx, cy)
