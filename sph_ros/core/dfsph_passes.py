"""numba passes of the divergence-free SPH solver (solvers/dfsph.py).

Bender & Koschier, "Divergence-free smoothed particle hydrodynamics", SCA 2015 (BK15), and
"Divergence-free SPH for incompressible and highly viscous fluids", IEEE TVCG 23(3), 2017 (BK17).

Notation (as in the other passes: i < n fluid, j over the neighbour list, fluid and wall images):

    g_ij      = dW/dr(r_ij) (x_i - x_j) / r_ij       kernel gradient, g_ji = -g_ij bit for bit
    m         particle mass (forces);  m_rho = m / S  the density sum's mass (S: lattice sum,
              density.py), so the continuity sums below are the time derivative of that sum
    D rho_i/Dt = m_rho sum_j (v_i - v_j) . g_ij      (an image moves as its source reflected
              about the wall, walls.make_ghosts; it is evaluated on the fly here)

A stiffness kappa (m^2/s^2, kappa = p / rho) acts through BK's symmetric pressure force

    v_i <- v_i - dt m sum_j (q_i + q_j) g_ij,        q_i = kappa_i / rho_i = p_i / rho_i^2

(an image has its source's q). The pair term is antisymmetric, so every velocity update
conserves momentum to round-off. The source terms of the two solves are

    density solve:     e_i = rho_i + dt D rho_i/Dt - rho0     (predicted compression, kg/m^3)
    divergence solve:  e_i = D rho_i/Dt                        (compression rate, kg/m^3/s)

and both are linear in q: e(q) = e0 - A q with A_ij = -de_i/dq_j symmetric positive semi-
definite (A = c m_rho m B B^T with B the pair gradients; c = dt, resp. 1). BK's DFSPH factor is
its diagonal in the diagonal approximation (BK17 eq. 8, with the two masses above):

    A_ii ~ c dt / beta_i,
    beta_i = alpha_i / rho_i = 1 / (m_rho m (|sum_j g_ij|^2 + sum_j |g_ij|^2)).

BK iterate q_i = e_i beta_i / (c dt) for all particles at once (Jacobi). Measured on a small
2-D tank (120 particles, Wendland C2 at h = 1.5 dx), the largest eigenvalue of diag(A)^-1 A is
3.2, so plain Jacobi diverges and needs relaxation 0.5, and then a smooth (column-long) error takes
O(rows^2) sweeps. The passes below instead run conjugate gradients with the DFSPH factor as
the (Jacobi) preconditioner: the same two pair loops per iteration (the velocity change of a
search direction, then its continuity change), O(rows) iterations for a smooth error.

Pressure only pushes (p >= 0, BK's clamped sources): CG runs on an active set, the particles
that are compressed or hold pressure that releasing would not turn into expansion. Pressure
held by the others, and pressure that CG has driven negative once it has converged, is
released (an exact extra velocity update; skipped, with the bookkeeping clamped to p >= 0, when
its effect on the density is below RELEASE_FRACTION of the tolerance: the caller decides).
The residual sums |e_i| over the active set, max(e_i, 0) over idle particles, and for an idle
particle that holds pressure the density change that pressure makes.
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw_r, kernel_w, specialise
from .numba_config import JIT


def _dfsph_factor(kid):
    """The factor pass for kernel `kid` (see kernels.specialise)."""
    @njit(parallel=True, **JIT)
    def dfsph_factor(pos, n, nbr, count, mass, m_rho, R, grad, beta, rho_c):
        """grad[i, k] = g_ij of the k-th neighbour (a table the solves reuse, so their iterations
        evaluate no kernel) and the DFSPH factor beta_i (0 for a particle without neighbours).
        With a non-empty rho_c, also the density sum of this same kernel, rho_c_i =
        m_rho (W(0) + sum_j W_ij): the density whose time derivative the continuity sums are
        (needed when the simulation's density kernel is another one, poly6 with spiky)."""
        dens = rho_c.shape[0] > 0
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            sx = 0.0
            sy = 0.0
            s2 = 0.0
            sw = kernel_w(kid, 0.0, R)
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r = math.sqrt(dx * dx + dy * dy)
                c = kernel_dw_r(kid, r, R)
                if dens:
                    sw += kernel_w(kid, r, R)
                gx = c * dx
                gy = c * dy
                grad[i, k, 0] = gx
                grad[i, k, 1] = gy
                sx += gx
                sy += gy
                s2 += gx * gx + gy * gy
            d = m_rho * mass * (sx * sx + sy * sy + s2)
            beta[i] = 1.0 / d if d > 1e-300 else 0.0
            if dens:
                rho_c[i] = m_rho * sw
    return dfsph_factor


dfsph_factor = specialise(_dfsph_factor)


@njit(**JIT)
def _image_velocity(vel, pos, n, src, j, vW, vH):
    """Velocity of image j >= n: its source's, with the normal component reflected about the
    wall (left/bottom fixed, right/top moving at vW/vH); the walls it is reflected across are
    read from its position relative to its source (a source exactly on a wall coincides with
    its image there, which then keeps the source's velocity)."""
    i = src[j - n]
    vx = vel[i, 0]
    vy = vel[i, 1]
    if pos[j, 0] < pos[i, 0]:
        vx = -vx
    elif pos[j, 0] > pos[i, 0]:
        vx = 2.0 * vW - vx
    if pos[j, 1] < pos[i, 1]:
        vy = -vy
    elif pos[j, 1] > pos[i, 1]:
        vy = 2.0 * vH - vy
    return vx, vy


@njit(**JIT)
def _continuity(i, vel, pos, n, src, vW, vH, nbr, count, grad):
    """sum_j (v_i - v_j) . g_ij over fluid and images (multiply by m_rho for D rho_i/Dt)."""
    vxi = vel[i, 0]
    vyi = vel[i, 1]
    s = 0.0
    for k in range(count[i]):
        j = nbr[i, k]
        if j < n:
            vxj = vel[j, 0]
            vyj = vel[j, 1]
        else:
            vxj, vyj = _image_velocity(vel, pos, n, src, j, vW, vH)
        s += (vxi - vxj) * grad[i, k, 0] + (vyi - vyj) * grad[i, k, 1]
    return s


@njit(parallel=True, **JIT)
def continuity_error(vel, pos, n, src, vW, vH, rho, nbr, count, grad, c, m_rho, rho0,
                     with_density, e):
    """e_i = (rho_i - rho0 if with_density) + c D rho_i/Dt: the predicted compression (c = dt)
    or the compression rate (c = 1) of the current velocities."""
    for i in prange(n):
        s = c * m_rho * _continuity(i, vel, pos, n, src, vW, vH, nbr, count, grad)
        e[i] = s + (rho[i] - rho0 if with_density else 0.0)


@njit(parallel=True, **JIT)
def cg_setup(e, beta, rho, P_base, P, count, min_neighbours, cdt, active, q_release, z):
    """The active set, the preconditioned residual z = beta e / (c dt) on it, and
    q_release_i = -held_i / rho_i^2 for particles that hold pressure (held = P_base + P) but
    are not active. A particle is active when it has beta_i > 0, at least min_neighbours
    neighbours, and is compressed, or holds pressure whose release would leave it compressed
    (e_i + u_i > 0 with u_i = held_i c dt / (beta_i rho_i^2), the change of e_i that releasing
    its pressure makes, in the diagonal approximation).
    Returns (r.z, active residual, held residual, compression): the residual of an inactive
    particle that holds pressure is u_i, the push it should not get."""
    rz = 0.0
    res = 0.0
    held_res = 0.0
    comp = 0.0
    base = P_base.shape[0] > 0
    for i in prange(count.shape[0]):
        held = (P_base[i] if base else 0.0) + P[i]
        ei = e[i]
        z[i] = 0.0
        q_release[i] = 0.0
        active[i] = 0
        if count[i] < min_neighbours or beta[i] <= 0.0:
            continue
        r2 = rho[i] * rho[i]
        u = held * cdt / (beta[i] * r2) if held > 0.0 else 0.0
        if ei > 0.0 or ei + u > 0.0:
            active[i] = 1
            zi = beta[i] * ei / cdt
            z[i] = zi
            rz += zi * ei
            res += abs(ei)
        elif held > 0.0:
            q_release[i] = -held / r2
            held_res += u
        comp += max(ei, 0.0)
    return rz, res, held_res, comp


@njit(parallel=True, **JIT)
def cg_direction_velocity(z, b, p_old, pos, n, src, nbr, count, grad, mass, dt, p, dv):
    """The new search direction p = z + b p_old (computed for neighbours on the fly, so no
    separate pass is needed) and its velocity change dv_i = -dt m sum_j (p_i + p_j) g_ij."""
    for i in prange(n):
        pi_ = z[i] + b * p_old[i]
        p[i] = pi_
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            jj = j if j < n else src[j - n]
            c = pi_ + z[jj] + b * p_old[jj]
            ax += c * grad[i, k, 0]
            ay += c * grad[i, k, 1]
        dv[i, 0] = -dt * mass * ax
        dv[i, 1] = -dt * mass * ay


@njit(parallel=True, **JIT)
def cg_apply(dv, pos, n, src, nbr, count, grad, cm, p, Ap):
    """Ap_i = -c m_rho sum_j (dv_i - dv_j) . g_ij (cm = c m_rho; an image's dv is its source's
    reflected, with the walls at rest: dv is a difference); returns p . Ap."""
    pap = 0.0
    for i in prange(n):
        s = -cm * _continuity(i, dv, pos, n, src, 0.0, 0.0, nbr, count, grad)
        Ap[i] = s
        pap += p[i] * s
    return pap


@njit(parallel=True, **JIT)
def cg_update(alpha, p, dv, Ap, e, vel, rho, P_base, P, active, beta, count, min_neighbours,
              cdt, z):
    """One CG step of length alpha along p: v += alpha dv, P += rho^2 alpha p (the pressure
    held), e -= alpha Ap, z = the preconditioned residual. Returns (r.z, active residual, idle
    compression, compression, number of active particles whose held pressure went negative)."""
    base = P_base.shape[0] > 0
    rz = 0.0
    res_a = 0.0
    res_i = 0.0
    comp = 0.0
    neg = 0
    for i in prange(count.shape[0]):
        vel[i, 0] += alpha * dv[i, 0]
        vel[i, 1] += alpha * dv[i, 1]
        ei = e[i] - alpha * Ap[i]
        e[i] = ei
        if active[i]:
            P[i] += rho[i] * rho[i] * alpha * p[i]
            zi = beta[i] * ei / cdt
            z[i] = zi
            rz += zi * ei
            res_a += abs(ei)
            if (P_base[i] if base else 0.0) + P[i] < 0.0:
                neg += 1
        elif count[i] >= min_neighbours:
            res_i += max(ei, 0.0)
        comp += max(ei, 0.0)
    return rz, res_a, res_i, comp, neg


@njit(parallel=True, **JIT)
def release_negative(rho, beta, P_base, P, active, cdt, q):
    """q_i = -held_i / rho_i^2 (> 0) for active particles whose held pressure went negative
    (applying it brings the pressure back to zero), else 0. Returns the sum of the changes of
    e that this makes, |held_i| c dt / (beta_i rho_i^2) (the tension left if not applied)."""
    base = P_base.shape[0] > 0
    u = 0.0
    for i in prange(active.shape[0]):
        held = (P_base[i] if base else 0.0) + P[i]
        if active[i] and held < 0.0:
            q[i] = -held / (rho[i] * rho[i])
            u += q[i] * cdt / beta[i]
        else:
            q[i] = 0.0
    return u


@njit(parallel=True, **JIT)
def release_pressure(vel, pos, n, src, rho, nbr, count, grad, mass, dt, q, P_base, P):
    """Apply a release q (from cg_setup or release_negative: q_i = -held_i / rho_i^2 where
    pressure is released, else 0): v_i -= dt m sum_j (q_i + q_j) g_ij, and the held pressure
    P_base + P of the released particles becomes exactly 0 (not round-off)."""
    for i in prange(n):
        qi = q[i]
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            jj = j if j < n else src[j - n]
            c = qi + q[jj]
            ax += c * grad[i, k, 0]
            ay += c * grad[i, k, 1]
        vel[i, 0] -= dt * mass * ax
        vel[i, 1] -= dt * mass * ay
    # after the loop: no write to P while other threads may still read q (P is not q, but
    # keeping the pair loop free of stores helps the compiler)
    if P_base.shape[0] > 0:
        for i in prange(n):
            if q[i] != 0.0:
                P[i] = -P_base[i]
    else:
        for i in prange(n):
            if q[i] != 0.0:
                P[i] = 0.0


@njit(parallel=True, **JIT)
def clamp_held(P_base, P):
    """P_base + P >= 0 in the bookkeeping only (the tension of this step stays in the velocity)."""
    base = P_base.shape[0] > 0
    for i in prange(P.shape[0]):
        b = P_base[i] if base else 0.0
        if b + P[i] < 0.0:
            P[i] = -b


@njit(parallel=True, **JIT)
def fill_image_velocities(vel, pos, n, src, vW, vH, all_vel):
    """all_vel = the fluid velocities and their images (for the shared viscosity passes)."""
    for i in prange(n):
        all_vel[i, 0] = vel[i, 0]
        all_vel[i, 1] = vel[i, 1]
    for g in prange(src.shape[0]):
        vx, vy = _image_velocity(vel, pos, n, src, n + g, vW, vH)
        all_vel[n + g, 0] = vx
        all_vel[n + g, 1] = vy


@njit(parallel=True, **JIT)
def speeds(vel):
    """(max |v|^2, sum |v|^2): the CFL speed and the finiteness check."""
    vmax2 = 0.0
    vsum2 = 0.0
    for i in prange(vel.shape[0]):
        v2 = vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1]
        vmax2 = max(vmax2, v2)
        vsum2 += v2
    return vmax2, vsum2
