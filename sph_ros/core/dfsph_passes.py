"""numba passes of the divergence-free SPH solver (solvers/dfsph.py).

Bender & Koschier, "Divergence-free smoothed particle hydrodynamics", SCA 2015, and "Divergence-
free SPH for incompressible and highly viscous fluids", IEEE TVCG 23(3), 2017 (DFSPH).

Notation (as in the other passes: i < n fluid, j over the neighbour list, fluid and wall images):

    g_ij      = dW/dr(r_ij) (x_i - x_j) / r_ij       kernel gradient, g_ji = -g_ij bit for bit
    m         particle mass (forces);  m_rho = m / S  the density sum's mass (S: lattice sum,
              density.py), so the continuity sums below are the time derivative of that sum
    D rho_i/Dt = m_rho sum_j (v_i - v_j) . g_ij      (images carry the wall's reflected velocity)

A stiffness kappa (units m^2/s^2, kappa = p / rho) acts through the symmetric pressure force

    v_i <- v_i - dt m sum_j (kappa_i/rho_i + kappa_j/rho_j) g_ij,

written below with q_i = kappa_i / rho_i = p_i / rho_i^2 (an image has its source's q). The pair
term is antisymmetric, so every velocity update conserves momentum to round-off.

The DFSPH factor (BK17 eq. 8, with the two masses above) is the diagonal of the linear system:

    beta_i = alpha_i / rho_i = 1 / (m_rho m (|sum_j g_ij|^2 + sum_j |g_ij|^2)),

and one Jacobi iteration sets, for every particle at once,

    density solve:     q_i = (rho*_i - rho0) beta_i / dt^2,   rho*_i = rho_i + dt D rho_i/Dt
    divergence solve:  q_i = (D rho_i/Dt) beta_i / dt

then applies all of them in one velocity update. The accumulated stiffness of a solve is kept as
a pressure P_i = sum rho_i^2 q_i (density solve: the simulation's pressure) and is projected to
P_i >= 0 (q_i >= -P_i / rho_i^2): the liquid is only ever pushed apart, never pulled together,
as in BK's clamped source terms, but a warm-start pressure that has become too large can relax
(projected Jacobi; a plain clamp of the source term would let it only grow). The residual of a
particle is the density change its next update would make, in kg/m^3 (per second for the
divergence solve): max(e_i, 0) where it carries no pressure, and min(|e_i|, P_i dt^k /
(rho_i^2 beta_i)) where it is under pressure and expanding.
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw
from .numba_config import JIT
from .walls import BOTTOM, LEFT, RIGHT, TOP


@njit(parallel=True, **JIT)
def dfsph_factor(pos, n, nbr, count, mass, m_rho, kid, R, grad, beta):
    """grad[i, k] = g_ij of the k-th neighbour (a table the solves reuse, so their iterations
    evaluate no kernel) and the DFSPH factor beta_i (0 for a particle without neighbours)."""
    for i in prange(n):
        xi, yi = pos[i, 0], pos[i, 1]
        sx = 0.0
        sy = 0.0
        s2 = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            c = kernel_dw(kid, r, R) / r if r > 0.0 else 0.0
            gx = c * dx
            gy = c * dy
            grad[i, k, 0] = gx
            grad[i, k, 1] = gy
            sx += gx
            sy += gy
            s2 += gx * gx + gy * gy
        d = m_rho * mass * (sx * sx + sy * sy + s2)
        beta[i] = 1.0 / d if d > 1e-300 else 0.0


@njit(parallel=True, **JIT)
def ghost_velocities(vel, n, gsrc, gcode, vW, vH):
    """vel[n + g] = the wall image of its source's velocity: the normal component reflected about
    the wall's velocity (left and bottom walls are fixed; right and top move at vW, vH), the
    tangential one kept (free slip), as walls.mirror_fill builds them."""
    for g in prange(gsrc.shape[0]):
        i = gsrc[g]
        c = gcode[g]
        vx = vel[i, 0]
        vy = vel[i, 1]
        if c & LEFT:
            vx = -vx
        elif c & RIGHT:
            vx = 2.0 * vW - vx
        if c & BOTTOM:
            vy = -vy
        elif c & TOP:
            vy = 2.0 * vH - vy
        vel[n + g, 0] = vx
        vel[n + g, 1] = vy


@njit(**JIT)
def _continuity(i, vel, nbr, count, grad):
    """sum_j (v_i - v_j) . g_ij (multiply by m_rho for D rho_i / Dt)."""
    vxi = vel[i, 0]
    vyi = vel[i, 1]
    s = 0.0
    for k in range(count[i]):
        j = nbr[i, k]
        s += (vxi - vel[j, 0]) * grad[i, k, 0] + (vyi - vel[j, 1]) * grad[i, k, 1]
    return s


@njit(**JIT)
def _projected(e, beta_i, P_i, rho_i, scale):
    """(q_i, residual_i) of one projected Jacobi update for the source term e (kg/m^3 for the
    density solve with scale = dt^2, kg/m^3/s for the divergence solve with scale = dt)."""
    q = e * beta_i / scale
    floor = -P_i / (rho_i * rho_i)           # the update may at most remove the pressure held
    if q >= floor:
        return q, abs(e) if (e > 0.0 or beta_i > 0.0) else 0.0
    # clamped: the residual is the density change that removing all the pressure makes
    return floor, -floor * scale / beta_i


@njit(parallel=True, **JIT)
def density_residual(vel, rho, n, nbr, count, grad, m_rho, dt, rho0, beta, P, q):
    """Predicted density rho*_i = rho_i + dt D rho_i/Dt with the current velocities, the Jacobi
    update q_i of the constant-density solve, and the sums (residual, compression) over i,
    both in kg/m^3 (divide by n rho0 for the mean relative errors)."""
    res = 0.0
    comp = 0.0
    dt2 = dt * dt
    for i in prange(n):
        e = rho[i] + dt * m_rho * _continuity(i, vel, nbr, count, grad) - rho0
        qi, ri = _projected(e, beta[i], P[i], rho[i], dt2)
        if e <= 0.0 and P[i] <= 0.0:
            qi, ri = 0.0, 0.0        # expanding and free of pressure: nothing to correct
        q[i] = qi
        res += ri
        comp += max(e, 0.0)
    return res, comp


@njit(parallel=True, **JIT)
def divergence_residual(vel, rho, n, nbr, count, grad, m_rho, dt, beta, P, min_neighbours, q):
    """D rho_i/Dt with the current velocities, the Jacobi update q_i of the divergence solve and
    the sums (residual, compression rate) over i in kg/m^3/s. A particle with fewer than
    `min_neighbours` neighbours (spray, a thin sheet) is left alone: its divergence is not a
    compression of the liquid (BK17; SPlisHSPlasH does the same)."""
    res = 0.0
    comp = 0.0
    for i in prange(n):
        if count[i] < min_neighbours:
            q[i] = 0.0
            continue
        e = m_rho * _continuity(i, vel, nbr, count, grad)
        qi, ri = _projected(e, beta[i], P[i], rho[i], dt)
        if e <= 0.0 and P[i] <= 0.0:
            qi, ri = 0.0, 0.0
        q[i] = qi
        res += ri
        comp += max(e, 0.0)
    return res, comp


@njit(parallel=True, **JIT)
def stiffness_update(vel, rho, n, nbr, count, grad, mass, dt, q, P):
    """v_i -= dt m sum_j (q_i + q_j) g_ij over fluid and images (q of an image = its source's),
    and P_i += rho_i^2 q_i. Pass a zero-length P to apply a warm start without accumulating.
    Returns the sum of |v|^2 over the fluid (the finiteness check)."""
    acc_p = P.shape[0] > 0
    vsum2 = 0.0
    for i in prange(n):
        qi = q[i]
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            c = qi + q[nbr[i, k]]
            ax += c * grad[i, k, 0]
            ay += c * grad[i, k, 1]
        vx = vel[i, 0] - dt * mass * ax
        vy = vel[i, 1] - dt * mass * ay
        vel[i, 0] = vx
        vel[i, 1] = vy
        vsum2 += vx * vx + vy * vy
        if acc_p:
            P[i] += rho[i] * rho[i] * qi
    return vsum2


@njit(parallel=True, **JIT)
def over_rho2(P, rho, out):
    """out = P / rho^2 (a pressure as the stiffness coefficient q of the update)."""
    for i in prange(P.shape[0]):
        out[i] = P[i] / (rho[i] * rho[i])


@njit(parallel=True, **JIT)
def predict_velocities(vel_all, vel, acc, dt):
    """vel_all[i] = vel[i] + dt acc[i] for the fluid rows (the images are refreshed after)."""
    for i in prange(vel.shape[0]):
        vel_all[i, 0] = vel[i, 0] + dt * acc[i, 0]
        vel_all[i, 1] = vel[i, 1] + dt * acc[i, 1]


@njit(parallel=True, **JIT)
def copy_rows(src, dst):
    """dst[i] = src[i] for the rows of dst; returns (max |v|^2, sum |v|^2)."""
    vmax2 = 0.0
    vsum2 = 0.0
    for i in prange(dst.shape[0]):
        vx = src[i, 0]
        vy = src[i, 1]
        dst[i, 0] = vx
        dst[i, 1] = vy
        v2 = vx * vx + vy * vy
        vmax2 = max(vmax2, v2)
        vsum2 += v2
    return vmax2, vsum2
