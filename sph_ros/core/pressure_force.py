"""The pair forces in one pass: symmetric pressure and the viscosities (f_ij = -f_ji to round-off).

    a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad W_ij               pressure + AV
          + sum_j (m / rho_avg) 8 nu (v_ij . r_ij) / (r^2 + 0.01 h^2) grad W_ij   laminar

- Monaghan's (1992) artificial viscosity, for approaching pairs (v_ij . r_ij < 0):
      Pi_ij = -alpha_ij c0 h (v_ij . r_ij) / ((r^2 + 0.01 h^2) rho_avg),
  alpha_ij = (alpha_i + alpha_j) / 2 from each particle's alpha (viscosity_switch.py), or one
  alpha for all (an array of length 1);
- laminar viscosity for a physical kinematic viscosity nu, in the Monaghan (2005) form of the
  Morris et al. (1997) operator, 2(d + 2) = 8 in 2-D, with rho_avg so that it is symmetric.

The pressure part is the negative gradient of the internal energy sum_i m e(rho_i)
(de/drho = p/rho^2) when grad W is the gradient of the density kernel; every pair term is
symmetric in i and j, so momentum is conserved. Wall images (walls.py) are ordinary neighbours
here and carry the wall's reflected velocity, so the viscosities see moving walls too.

The pass is compiled for each kernel with and without each viscosity (kernels.specialise): a
scene pays nothing for a term that is off, and a WCSPH scene with viscosity pays one traversal,
not two. Called with the
near-pressure, the sharp kernel and no viscosity it gives the near-pressure acceleration;
with zero pressure and the laminar term, DFSPH's viscous acceleration before its solves.
"""
from __future__ import annotations

import math

from numba import njit, prange

import numpy as np

from .kernels import kernel_dw_r, specialise
from .numba_config import JIT


def _pressure_acceleration(kid, with_av, with_nu):
    """The pair pass for gradient kernel `kid`, with or without each viscosity."""
    @njit(parallel=True, **JIT)
    def pressure_acceleration(pos, vel, rho, p, n, nbr, count, mass, R, h, alpha, c0, nu, acc):
        """acc[:n] += pressure + viscous accelerations; the caller pre-fills acc."""
        eps = 0.01 * h * h
        # m Pi_ij = -(alpha_i + alpha_j) k_av vr / ((r^2 + eps)(rho_i + rho_j))
        k_av = c0 * h * mass
        last = alpha.shape[0] - 1              # 0: one alpha for every pair
        k_nu = 16.0 * nu * mass               # m / rho_avg 8 nu = k_nu / (rho_i + rho_j)
        pr = np.empty(p.shape[0])             # p/rho^2 once per particle, not once per pair
        for j in range(p.shape[0]):
            pr[j] = p[j] / (rho[j] * rho[j])
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            vxi, vyi, ri, pri = vel[i, 0], vel[i, 1], rho[i], pr[i]
            ai = alpha[0] if last == 0 else alpha[i]
            ax = 0.0
            ay = 0.0
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r2 = dx * dx + dy * dy
                # no r > 0 test: kernel_dw_r is finite at r = 0 and r_ij = 0 there
                c = -mass * (pri + pr[j])
                if with_av or with_nu:
                    # written out here, one division per pair: with the AV in a helper the
                    # loop did not vectorise (2.4 -> 1.2 ms at 20k particles)
                    vr = (vxi - vel[j, 0]) * dx + (vyi - vel[j, 1]) * dy
                    inv = 1.0 / ((r2 + eps) * (ri + rho[j]))
                    if with_av:
                        a = ai + alpha[min(j, last)]
                        c += a * k_av * min(vr, 0.0) * inv      # approaching pairs only
                    if with_nu:
                        c += k_nu * vr * inv
                c *= kernel_dw_r(kid, math.sqrt(r2), R)
                ax += c * dx
                ay += c * dy
            acc[i, 0] += ax
            acc[i, 1] += ay
    return pressure_acceleration


pressure_acceleration = specialise(_pressure_acceleration)


@njit(inline="always", **JIT)
def pair_force(pos, vel, rho, p, alpha, i, j, pri, ai, last, mass, R, eps, k_av, k_nu, kid,
               with_av, with_nu):
    """(f_x, f_y): the pass's pair force on particle i from its neighbour j (pri = p_i /
    rho_i^2, ai its alpha), for the passes that book it on a wall or a body (wall_wrench.py,
    body_coupling.py). The pass above writes it out: with the artificial viscosity in a helper
    its loop did not vectorise."""
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    r2 = dx * dx + dy * dy
    c = -mass * (pri + p[j] / (rho[j] * rho[j]))
    if with_av or with_nu:
        vr = (vel[i, 0] - vel[j, 0]) * dx + (vel[i, 1] - vel[j, 1]) * dy
        inv = 1.0 / ((r2 + eps) * (rho[i] + rho[j]))
        if with_av:
            c += (ai + alpha[min(j, last)]) * k_av * min(vr, 0.0) * inv
        if with_nu:
            c += k_nu * vr * inv
    c *= mass * kernel_dw_r(kid, math.sqrt(r2), R)
    return c * dx, c * dy
