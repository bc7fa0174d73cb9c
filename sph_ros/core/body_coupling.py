"""The passes that couple rigid bodies to the liquid through their boundary particles.

A body's boundary particles (body_shapes.py) are rows of the Fluid's combined arrays after the
wall images: rows start..start + m, each with its body (`owner`) and its place in the body's
frame (`local`). They carry the body's rigid velocity v_c + omega x (x_b - c), the rest density,
zero pressure and stiffness, and they join the neighbour list like the images, so the density
sum, the pair forces and DFSPH's solves see them with no code of their own:

- density: a liquid particle next to a body sums the body's particles as it would sum liquid;
- pressure: a body particle carries the pressure of the liquid around it continued to its
  place (boundary_pressure: Adami, Hu & Adams 2012, "A generalized wall boundary condition for
  smoothed particle hydrodynamics", J. Comput. Phys. 231, eq. 27), as the wall images carry
  the hydrostatic continuation of their source's. Uniform pressure then pushes a liquid
  particle next to a body no more than one inside the liquid; with p_b = 0 (Akinci et al.'s
  pressure mirroring with factor one, "Versatile rigid-fluid coupling for incompressible SPH",
  ACM TOG 31(4), 2012) the liquid's own p_j terms are left unbalanced and press the first row
  into the body (measured: a tank's first row sat on the clamp, a quarter spacing from a
  fixed box, all round). In DFSPH's solves a body particle has stiffness 0 and takes no
  velocity change (SPlisHSPlasH's DFSPH boundary term, 1.0 p_i / rho_i^2), so the solves'
  matrix stays the symmetric Gram matrix of their continuity pass
  (solvers/dfsph/passes.py); the extrapolated pressure enters DFSPH through the warm start;
- continuity: (v_i - v_b) . grad W_ib with the body's velocity, so a moving body compresses the
  liquid in front of it and the solves push it away;
- viscosity: the pair terms with the body's velocity (a no-slip-like drag).

The body feels minus each pair force, at the liquid particle's line of action (the pair forces
are central, so (x_b - c) x f = (x_i - c) x f). The passes below sum these reactions per body
(force and torque about the body's centroid), visiting only the liquid particles that have body
particles among their neighbours (`rows`).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .body_shapes import surface_distance
from .kernels import kernel_dw_r, kernel_w, specialise
from .numba_config import JIT
from .pressure_force import pair_force


@njit(**JIT)
def place_rows(local, owner, poses, twists, start, all_pos, all_vel):
    """Rows start + r of all_pos, all_vel = body particle r at its body's pose
    (x, y, cos, sin) and rigid velocity (v_x, v_y, omega)."""
    for r in range(local.shape[0]):
        k = owner[r]
        c, s = poses[k, 2], poses[k, 3]
        dx = c * local[r, 0] - s * local[r, 1]
        dy = s * local[r, 0] + c * local[r, 1]
        all_pos[start + r, 0] = poses[k, 0] + dx
        all_pos[start + r, 1] = poses[k, 1] + dy
        all_vel[start + r, 0] = twists[k, 0] - twists[k, 2] * dy
        all_vel[start + r, 1] = twists[k, 1] + twists[k, 2] * dx


@njit(**JIT)
def rows_near_bodies(n, nbr, count, start):
    """The fluid particles with at least one body particle (index >= start) among their
    neighbours."""
    flags = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for k in range(count[i]):
            if nbr[i, k] >= start:
                flags[i] = True
                break
    return np.flatnonzero(flags)


def _boundary_pressure(kid):
    @njit(**JIT)
    def boundary_pressure(pos, rho, p, rows, nbr, count, start, owner, R, field, accel, twists,
                          poses, clamp, out):
        """out[start + b] = the pressure at body particle b continued from the liquid around
        it: (sum_f p_f W_bf + sum_f rho_f (g_b - a_b) . (x_b - x_f) W_bf) / sum_f W_bf (Adami
        et al. 2012, eq. 27), over the liquid particles in `rows` that have it as a
        neighbour; 0 for a particle no liquid reaches. g_b = b0 + K x_b is the container
        frame's body force there (field = b0x, b0y, kxx, kxy, kyx, kyy) and a_b the body's
        acceleration at the particle: accel[k] (centroid and angular acceleration) and the
        centripetal -omega^2 r of the angular velocity in twists[k]. Clamped at 0 with
        `clamp`."""
        m = out.shape[0] - start
        num = np.zeros(m)
        den = np.zeros(m)
        b0x, b0y, kxx, kxy, kyx, kyy = field
        for r in range(rows.shape[0]):
            i = rows[r]
            xi, yi = pos[i, 0], pos[i, 1]
            for kk in range(count[i]):
                j = nbr[i, kk]
                if j < start:
                    continue
                b = j - start
                k = owner[b]
                xj, yj = pos[j, 0], pos[j, 1]
                dx = xj - xi
                dy = yj - yi
                w = kernel_w(kid, math.sqrt(dx * dx + dy * dy), R)
                rx = xj - poses[k, 0]
                ry = yj - poses[k, 1]
                om = twists[k, 2]
                ax = accel[k, 0] - accel[k, 2] * ry - om * om * rx
                ay = accel[k, 1] + accel[k, 2] * rx - om * om * ry
                gx = b0x + kxx * xj + kxy * yj - ax
                gy = b0y + kyx * xj + kyy * yj - ay
                num[b] += (p[i] + rho[i] * (gx * dx + gy * dy)) * w
                den[b] += w
        for b in range(m):
            v = num[b] / den[b] if den[b] > 0.0 else 0.0
            out[start + b] = max(v, 0.0) if clamp else v
    return boundary_pressure


boundary_pressure = specialise(_boundary_pressure)


def _body_reaction(kid, with_av, with_nu):
    @njit(**JIT)
    def body_reaction(pos, vel, rho, p, n, rows, nbr, count, start, owner, mass, R, h, alpha,
                      c0, nu, poses, out):
        """out[k] += (F_x, F_y, torque about the centroid) on body k: minus the pair forces of
        pressure_force.py (pressure, artificial and laminar viscosity, with the same
        arguments) between the liquid particles in `rows` and the body's particles."""
        eps = 0.01 * h * h
        k_av = c0 * h * mass
        last = alpha.shape[0] - 1
        k_nu = 16.0 * nu * mass
        for r in range(rows.shape[0]):
            i = rows[r]
            xi, yi = pos[i, 0], pos[i, 1]
            ri = rho[i]
            ai = alpha[0] if last == 0 else alpha[i]
            pri = p[i] / (ri * ri)
            for kk in range(count[i]):
                j = nbr[i, kk]
                if j < start:
                    continue
                b = owner[j - start]
                # on liquid particle i; the body gets -f
                fx, fy = pair_force(pos, vel, rho, p, alpha, i, j, pri, ai, last, mass, R, eps,
                                    k_av, k_nu, kid, with_av, with_nu)
                out[b, 0] -= fx
                out[b, 1] -= fy
                out[b, 2] -= (xi - poses[b, 0]) * fy - (yi - poses[b, 1]) * fx
    return body_reaction


body_reaction = specialise(_body_reaction)


def _stiffness_impulse(kid):
    @njit(**JIT)
    def stiffness_impulse(pos, rows, nbr, count, start, owner, dq, mass, R, dt, poses, out):
        """out[k] += the impulse (J_x, J_y, L about the centroid) on body k of a stiffness
        field dq (q = p / rho^2 per liquid particle) pushed through DFSPH's pressure pairs
        for dt: liquid particle i gets -dt m dq_i grad W_ib from each body particle b (whose
        own stiffness is 0), the body the opposite momentum, m dt m dq_i grad W_ib."""
        k_m = mass * mass * dt
        for r in range(rows.shape[0]):
            i = rows[r]
            qi = dq[i]
            if qi == 0.0:
                continue
            xi, yi = pos[i, 0], pos[i, 1]
            for kk in range(count[i]):
                j = nbr[i, kk]
                if j < start:
                    continue
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                c = k_m * qi * kernel_dw_r(kid, math.sqrt(dx * dx + dy * dy), R)
                b = owner[j - start]
                out[b, 0] += c * dx
                out[b, 1] += c * dy
                out[b, 2] += (xi - poses[b, 0]) * c * dy - (yi - poses[b, 1]) * c * dx
    return stiffness_impulse


stiffness_impulse = specialise(_stiffness_impulse)


def _viscous_impulses(kid):
    @njit(**JIT)
    def viscous_impulses(pos, rho, vel, all_vel, rows, nbr, count, start, owner, mass, R, h,
                         alpha, c0, dt, hot, poses, out):
        """Monaghan's artificial viscosity between liquid particles in `rows` and body
        particles as exact pair impulses (viscosity_switch._block_impulses for a partner that
        does not move within the sweep): an approaching pair's u = (v_i - v_b) . r_ib decays
        as u exp(-lam dt), lam = -(alpha_i + alpha_b) c0 h m F r^2 / ((r^2 + 0.01 h^2)
        (rho_i + rho_b)), F = (dW/dr) / r, all of it in v_i; out[k] += the body's impulse.
        `hot` as in the sweep (empty: every particle)."""
        eps = 0.01 * h * h
        k = -c0 * h * mass * dt
        last = alpha.shape[0] - 1
        every = hot.shape[0] == 0
        for r in range(rows.shape[0]):
            i = rows[r]
            if not every and hot[i] == 0:
                continue
            xi, yi, ri = pos[i, 0], pos[i, 1], rho[i]
            ai = alpha[0] if last == 0 else alpha[i]
            for kk in range(count[i]):
                j = nbr[i, kk]
                if j < start:
                    continue
                a_ij = ai + alpha[min(j, last)]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r2 = dx * dx + dy * dy
                if a_ij <= 0.0 or r2 <= 0.0:
                    continue
                u = (vel[i, 0] - all_vel[j, 0]) * dx + (vel[i, 1] - all_vel[j, 1]) * dy
                if u >= 0.0:
                    continue
                lam_dt = k * a_ij * kernel_dw_r(kid, math.sqrt(r2), R) * (
                    r2 / ((r2 + eps) * (ri + rho[j])))
                f = u * (math.exp(-lam_dt) - 1.0) / r2
                vel[i, 0] += f * dx
                vel[i, 1] += f * dy
                b = owner[j - start]
                jx = -mass * f * dx
                jy = -mass * f * dy
                out[b, 0] += jx
                out[b, 1] += jy
                out[b, 2] += (xi - poses[b, 0]) * jy - (yi - poses[b, 1]) * jx
    return viscous_impulses


viscous_impulses = specialise(_viscous_impulses)


@njit(**JIT)
def clamp_out_of_bodies(pos, vel, poses, twists, kinds, radii, verts, nverts, reach, inset,
                        W, H, wall_inset, mass, inv_mass, inv_inertia, out):
    """Keep every liquid particle `inset` outside each body's surface: a particle found
    closer is moved out along the surface normal to that distance (and no further than
    wall_inset from the walls), and an inelastic impulse along the normal stops its approach
    to the body's point velocity, shared by the reduced mass of the pair (inv_mass,
    inv_inertia: 0 for a body that does not yield); out[k] += body k's impulse (J_x, J_y, L),
    the opposite of the particle's momentum change. Returns the number of particles moved."""
    moved = 0
    for i in range(pos.shape[0]):
        for b in range(poses.shape[0]):
            dx = pos[i, 0] - poses[b, 0]
            dy = pos[i, 1] - poses[b, 1]
            if dx * dx + dy * dy > reach[b] * reach[b]:
                continue
            c, s = poses[b, 2], poses[b, 3]
            lx = c * dx + s * dy                   # into the body frame
            ly = -s * dx + c * dy
            d, nx, ny = surface_distance(lx, ly, kinds[b], radii[b], verts[b], nverts[b])
            if d >= inset:
                continue
            wx = c * nx - s * ny                   # the normal back in the container frame
            wy = s * nx + c * ny
            x = min(max(pos[i, 0] + (inset - d) * wx, wall_inset), W - wall_inset)
            y = min(max(pos[i, 1] + (inset - d) * wy, wall_inset), H - wall_inset)
            pos[i, 0] = x
            pos[i, 1] = y
            rx = x - poses[b, 0]
            ry = y - poses[b, 1]
            vbx = twists[b, 0] - twists[b, 2] * ry
            vby = twists[b, 1] + twists[b, 2] * rx
            vn = (vel[i, 0] - vbx) * wx + (vel[i, 1] - vby) * wy
            moved += 1
            if vn < 0.0:
                arm = rx * wy - ry * wx
                k = 1.0 / (1.0 / mass + inv_mass[b] + arm * arm * inv_inertia[b])
                vel[i, 0] -= k / mass * vn * wx
                vel[i, 1] -= k / mass * vn * wy
                jx = k * vn * wx                   # the body takes what the particle lost
                jy = k * vn * wy
                out[b, 0] += jx
                out[b, 1] += jy
                out[b, 2] += rx * jy - ry * jx
    return moved
