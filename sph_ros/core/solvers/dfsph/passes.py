"""numba passes of the divergence-free SPH solver (solver.py, cg.py).

Bender & Koschier, "Divergence-free smoothed particle hydrodynamics", SCA 2015 (BK15), and
"Divergence-free SPH for incompressible and highly viscous fluids", IEEE TVCG 23(3), 2017 (BK17).

Notation (as in the other passes: i < n fluid, j over the neighbour list, fluid and wall images):

    g_ij      = dW/dr(r_ij) (x_i - x_j) / r_ij       kernel gradient, g_ji = -g_ij bit for bit
    m         particle mass (forces);  m_rho = m / S  the density sum's mass (S: lattice sum,
              density.py), so the continuity sums below are the time derivative of that sum
    D rho_i/Dt = m_rho sum_j (v_i - v_j) . g_ij      (an image moves as its source reflected
              about the wall, walls.make_ghosts; walls.image_velocities extends a velocity
              field to the images before the pair loops)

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

BK iterate q_i = e_i beta_i / (c dt) for all particles at once (Jacobi). On the 2-D lattice
the largest eigenvalue of diag(A)^-1 A exceeds 2, so plain Jacobi diverges; relaxed, a smooth
(column-long) error takes O(rows^2) sweeps. The passes below instead run conjugate gradients with the DFSPH factor as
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

import numpy as np
from numba import njit, prange

from ...kernels import kernel_dw_r, kernel_w, specialise
from ...numba_config import JIT, JIT_GATHER
from ...walls import image_velocities


def _density_and_factor(dk, gk, with_div):
    """The density and factor pass for density kernel `dk`, gradient kernel `gk`, and whether
    it also measures div v (see kernels.specialise)."""
    @njit(parallel=True, **JIT)
    def density_and_factor(pos, vel, n, nbr, count, mass, lattice, m_rho, R, rho, div, grad,
                           beta, rho_c, rate):
        """One pair loop for what a DFSPH step needs at new positions: rho_i and (with_div)
        div v_i as density.density_pass gives them (kernels dk, gk); the gradient table
        grad[i, k] = g_ij of kernel gk (the solves' iterations then evaluate no kernel); the
        factor beta_i (0 without neighbours); with a non-empty rho_c the density sum of kernel
        gk, rho_c_i = m_rho (W(0) + sum_j W_ij), whose time derivative the continuity sums are
        (poly6 density with spiky gradients); and rate_i = m_rho sum_j (v_i - v_j) . g_ij
        over the float32 table, continuity_error's compression rate for these velocities (the
        fluid's and images'), the divergence solve's starting error."""
        own = rho_c.shape[0] > 0
        scale = mass / lattice
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            sx = 0.0
            sy = 0.0
            s2 = 0.0
            sd = kernel_w(dk, 0.0, R)
            sg = kernel_w(gk, 0.0, R)
            d = 0.0
            se = 0.0
            vxi, vyi = vel[i, 0], vel[i, 1]
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r = math.sqrt(dx * dx + dy * dy)
                c = kernel_dw_r(gk, r, R)
                sd += kernel_w(dk, r, R)
                if own:
                    sg += kernel_w(gk, r, R)
                dvx = vxi - vel[j, 0]
                dvy = vyi - vel[j, 1]
                if with_div:
                    d -= (dvx * dx + dvy * dy) * c
                gx = c * dx
                gy = c * dy
                grad[i, k, 0] = gx
                grad[i, k, 1] = gy
                se += dvx * grad[i, k, 0] + dvy * grad[i, k, 1]
                sx += gx
                sy += gy
                s2 += gx * gx + gy * gy
            rate[i] = m_rho * se
            rho[i] = scale * sd
            if with_div:
                div[i] = mass * d / rho[i]
            q = m_rho * mass * (sx * sx + sy * sy + s2)
            beta[i] = 1.0 / q if q > 1e-300 else 0.0
            if own:
                rho_c[i] = m_rho * sg
    return density_and_factor


density_and_factor = specialise(_density_and_factor)


@njit(parallel=True, **JIT_GATHER)
def continuity_error(v, n, rho, nbr, count, grad, c, rho0, with_density, e):
    """e_i = (rho_i - rho0 if with_density) + c sum_j (v_i - v_j) . g_ij, with v the fluid and
    image velocities (walls.image_velocities): c = dt m_rho gives the predicted compression,
    c = m_rho the compression rate, c = -dt m_rho on a velocity change its effect A q.
    The pair loops here index fluid + image arrays directly, so they have no branch, which
    reflecting image velocities inside the loop would add. Compiled without 'reassoc', as
    push: a scalar sum beats gathered vectors (numba_config.JIT_GATHER)."""
    for i in prange(n):
        vxi = v[i, 0]
        vyi = v[i, 1]
        s = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            s += (vxi - v[j, 0]) * grad[i, k, 0] + (vyi - v[j, 1]) * grad[i, k, 1]
        e[i] = c * s + (rho[i] - rho0 if with_density else 0.0)


@njit(parallel=True, **JIT_GATHER)
def push(q, n, nbr, count, grad, scale, out, accumulate):
    """out_i (+)= scale sum_j (q_i + q_j) g_ij, q over fluid and images (with_images): the
    velocity change -dt m sum_j (q_i + q_j) g_ij of a stiffness field (scale = -dt m)."""
    for i in prange(n):
        qi = q[i]
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            c = qi + q[nbr[i, k]]
            ax += c * grad[i, k, 0]
            ay += c * grad[i, k, 1]
        if accumulate:
            out[i, 0] += scale * ax
            out[i, 1] += scale * ay
        else:
            out[i, 0] = scale * ax
            out[i, 1] = scale * ay


@njit(**JIT)
def with_images(values, n, src, out):
    """out = the fluid's values, then each image's its source's (an image has its source's q)."""
    for i in range(n):
        out[i] = values[i]
    for g in range(src.shape[0]):
        out[n + g] = values[src[g]]


@njit(**JIT)
def dot(a, b):
    """a . b in one serial loop. numpy's dot goes to OpenBLAS, which runs vectors over 10 000
    entries on its own threads; they spin after the call and take the core the passes' threads
    need (measured: 15 us per 20 000-entry dot, 1.2 cores busy)."""
    s = 0.0
    for i in range(a.shape[0]):
        s += a[i] * b[i]
    return s


@njit(**JIT)
def direction(z, dz, b, p_old, dp_old, p, dp):
    """The CG search direction p = z + b p_old and, with a non-empty dz (the velocity change of
    z), its velocity change dp = dz + b dp_old. A restart (b = 0) reads no old direction, so
    the work arrays need no zeroing."""
    n = p.shape[0]
    with_dv = dz.shape[0] > 0
    if b == 0.0:
        for i in range(n):
            p[i] = z[i]
        if with_dv:
            for i in range(n):
                dp[i, 0] = dz[i, 0]
                dp[i, 1] = dz[i, 1]
        return
    for i in range(n):
        p[i] = z[i] + b * p_old[i]
    if with_dv:
        for i in range(n):
            dp[i, 0] = dz[i, 0] + b * dp_old[i, 0]
            dp[i, 1] = dz[i, 1] + b * dp_old[i, 1]


@njit(**JIT)
def apply_matrix(p, dv, with_push, n, src, code, nbr, count, grad, scale, c, rho, q_all, v_all,
                 Ap):
    """A p of a stiffness direction p in one call (a CG iteration's passes without the Python
    between them): dv = its velocity change, the push of p and its images (with_push False:
    dv holds it already), then Ap = -c sum_j (dv_i - dv_j) . g_ij with the images' dv
    reflected about fixed walls (a velocity difference). Returns p . Ap."""
    if with_push:
        with_images(p, n, src, q_all)
        push(q_all, n, nbr, count, grad, scale, dv, False)
    image_velocities(dv, n, src, code, 0.0, 0.0, v_all)
    continuity_error(v_all, n, rho, nbr, count, grad, -c, 0.0, False, Ap)
    return dot(p, Ap)


# The solves' sums over particles are taken in fixed chunks of CHUNK particles, summed in chunk
# order: the same rounding however a loop is split, so a DFSPH run is reproducible on any
# number of threads (an iterative solve amplifies a difference in the last bit of a sum into
# another path). The per-particle CG loops below run serial: memory-bound, they gained nothing
# from a second thread (5 000-64 000 particles), and in a solve, right after a pair pass, a
# parallel loop waits for the other core's caches (docs/dfsph_speed.md).
CHUNK = 256


@njit(**JIT)
def _chunks(n):
    return max((n + CHUNK - 1) // CHUNK, 1)


@njit(**JIT)
def _column_sums(part):
    """Column sums of the per-chunk partial sums, in chunk order."""
    t = np.zeros(part.shape[1])
    for c in range(part.shape[0]):
        for k in range(part.shape[1]):
            t[k] += part[c, k]
    return t


@njit(**JIT)
def cg_setup(e, beta, rho, P_base, P, count, min_neighbours, cdt, release_scale, active,
             q_release, z):
    """The active set, the preconditioned residual z = beta e / (c dt) on it, and
    q_release_i = -held_i / rho_i^2 for particles that hold pressure (held = P_base + P) but
    are not active. A particle is active when it has beta_i > 0, at least min_neighbours
    neighbours, and is compressed, or holds pressure whose release would leave it compressed
    (e_i + s u_i > 0 with u_i = held_i c dt / (beta_i rho_i^2), the change of e_i that releasing
    its pressure makes, in the diagonal approximation, and s = release_scale: the test measured
    over a longer step than dt, see ConstraintSolve).
    Returns (r.z, active residual, held residual, compression, active count): the residual of
    an inactive particle that holds pressure is u_i, the push it should not get."""
    base = P_base.shape[0] > 0
    n = count.shape[0]
    part = np.zeros((_chunks(n), 5))
    for c in range(part.shape[0]):
        rz = 0.0
        res = 0.0
        held_res = 0.0
        comp = 0.0
        k = 0
        for i in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            held = (P_base[i] if base else 0.0) + P[i]
            ei = e[i]
            z[i] = 0.0
            q_release[i] = 0.0
            active[i] = 0
            if count[i] < min_neighbours or beta[i] <= 0.0:
                continue
            r2 = rho[i] * rho[i]
            u = held * cdt / (beta[i] * r2) if held > 0.0 else 0.0
            if ei > 0.0 or ei + release_scale * u > 0.0:
                active[i] = 1
                k += 1
                zi = beta[i] * ei / cdt
                z[i] = zi
                rz += zi * ei
                res += abs(ei)
            elif held > 0.0:
                q_release[i] = -held / r2
                held_res += u
            comp += max(ei, 0.0)
        part[c, 0] = rz
        part[c, 1] = res
        part[c, 2] = held_res
        part[c, 3] = comp
        part[c, 4] = k
    t = _column_sums(part)
    return t[0], t[1], t[2], t[3], int(t[4])


@njit(**JIT)
def cg_update(alpha, p, dv, Ap, e, vel, rho, P_base, P, active, beta, count, min_neighbours,
              cdt, z):
    """One CG step of length alpha along p: v += alpha dv, P += rho^2 alpha p (the pressure
    held), e -= alpha Ap, z = the preconditioned residual. Returns (r.z, active residual, idle
    compression, compression, number of active particles whose held pressure went negative,
    largest e)."""
    base = P_base.shape[0] > 0
    n = count.shape[0]
    part = np.zeros((_chunks(n), 6))
    for c in range(part.shape[0]):
        rz = 0.0
        res_a = 0.0
        res_i = 0.0
        comp = 0.0
        neg = 0
        emax = -math.inf
        for i in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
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
            emax = max(emax, ei)
        part[c, 0] = rz
        part[c, 1] = res_a
        part[c, 2] = res_i
        part[c, 3] = comp
        part[c, 4] = neg
        part[c, 5] = emax
    t = _column_sums(part)
    emax = -math.inf
    for c in range(part.shape[0]):
        emax = max(emax, part[c, 5])
    return t[0], t[1], t[2], t[3], int(t[4]), emax


@njit(**JIT)
def release_negative(rho, beta, P_base, P, active, cdt, q):
    """q_i = -held_i / rho_i^2 (> 0) for active particles whose held pressure went negative
    (applying it brings the pressure back to zero), else 0. Returns the sum of the changes of
    e that this makes, |held_i| c dt / (beta_i rho_i^2) (the tension left if not applied)."""
    base = P_base.shape[0] > 0
    n = active.shape[0]
    part = np.zeros((_chunks(n), 1))
    for c in range(part.shape[0]):
        u = 0.0
        for i in range(c * CHUNK, min(n, (c + 1) * CHUNK)):
            held = (P_base[i] if base else 0.0) + P[i]
            if active[i] and held < 0.0:
                q[i] = -held / (rho[i] * rho[i])
                u += q[i] * cdt / beta[i]
            else:
                q[i] = 0.0
        part[c, 0] = u
    return _column_sums(part)[0]


@njit(**JIT)
def release_held(q, P_base, P):
    """After a release q was pushed (q_i = -held_i / rho_i^2 where pressure is released, else
    0): the held pressure P_base + P of the released particles becomes exactly 0."""
    if P_base.shape[0] > 0:
        for i in range(P.shape[0]):
            if q[i] != 0.0:
                P[i] = -P_base[i]
    else:
        for i in range(P.shape[0]):
            if q[i] != 0.0:
                P[i] = 0.0


@njit(**JIT)
def clamp_held(P_base, P):
    """P_base + P >= 0 in the bookkeeping only (the tension of this step stays in the velocity)."""
    base = P_base.shape[0] > 0
    for i in range(P.shape[0]):
        b = P_base[i] if base else 0.0
        if b + P[i] < 0.0:
            P[i] = -b
