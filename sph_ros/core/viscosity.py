"""Viscosity passes, each a symmetric pair force called only when its coefficient is non-zero.
Arrays are the combined fluid + wall-image arrays; wall images carry the wall's velocity.

- Monaghan (1992) artificial viscosity, added as Pi_ij inside the pressure pair loop
  (pressure_force.py) by both solvers: for approaching pairs (v_ij . r_ij < 0)
      mu_ij = h v_ij.r_ij / (r^2 + 0.01 h^2),  Pi_ij = -alpha c0 mu_ij / rho_avg,
      a_i  -= sum_j m Pi_ij grad W_ij
- laminar viscosity for a physical kinematic viscosity nu, in the Monaghan (2005) form of the
  Morris et al. (1997) operator, with 2(d+2) = 8 in 2-D and rho_avg so that it is symmetric:
      a_i  += sum_j (m / rho_avg) 8 nu (v_ij . r_ij) / (r^2 + 0.01 h^2) grad W_ij
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw_r, specialise
from .numba_config import JIT


def _laminar_viscosity(kid):
    """The laminar viscosity pair pass for gradient kernel `kid` (see kernels.specialise)."""
    @njit(parallel=True, **JIT)
    def laminar_viscosity(pos, vel, rho, n, nbr, count, mass, R, h, nu, acc):
        eps = 0.01 * h * h
        k_nu = 16.0 * nu * mass      # m / rho_avg * 8 nu = 16 nu m / (rho_i + rho_j)
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            vxi, vyi, ri = vel[i, 0], vel[i, 1], rho[i]
            ax = 0.0
            ay = 0.0
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r2 = dx * dx + dy * dy
                vr = (vxi - vel[j, 0]) * dx + (vyi - vel[j, 1]) * dy
                # one division per pair (the loop vectorises; see pressure_force.py)
                c = (k_nu * vr / ((r2 + eps) * (ri + rho[j]))
                     * kernel_dw_r(kid, math.sqrt(r2), R))
                ax += c * dx
                ay += c * dy
            acc[i, 0] += ax
            acc[i, 1] += ay
    return laminar_viscosity


laminar_viscosity = specialise(_laminar_viscosity)
