"""Symmetric pressure accelerations (pair force f_ij = -f_ji to round-off).

    a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) grad W_ij

with Monaghan's (1992) artificial viscosity Pi_ij in the same pair term (for approaching pairs;
see viscosity.py). The pass is compiled with and without that term (kernels.specialise), so a
scene without artificial viscosity pays nothing for it.

This is the negative gradient of the internal energy sum_i m e(rho_i) (de/drho = p/rho^2) when
grad W is the gradient of the density kernel, and its pair term is symmetric in i and j, so
momentum is conserved. Wall images (walls.py) are ordinary neighbours here. The same pass,
called with the near-pressure and the sharp kernel, gives the near-pressure acceleration.
"""
from __future__ import annotations

import math

from numba import njit, prange

import numpy as np

from .kernels import kernel_dw_r, specialise
from .numba_config import JIT


def _pressure_acceleration(kid, with_av):
    """The pressure pair pass for gradient kernel `kid`, with or without the artificial
    viscosity (see kernels.specialise)."""
    @njit(parallel=True, **JIT)
    def pressure_acceleration(pos, vel, rho, p, n, nbr, count, mass, R, h, alpha, c0, acc):
        """acc[:n] += pressure (+ artificial viscosity) acceleration; the caller pre-fills acc."""
        eps = 0.01 * h * h
        k_av = 2.0 * alpha * c0 * h
        pr = np.empty(p.shape[0])      # p/rho^2 once per particle, not once per pair
        for j in range(p.shape[0]):
            pr[j] = p[j] / (rho[j] * rho[j])
        for i in prange(n):
            xi, yi = pos[i, 0], pos[i, 1]
            vxi, vyi, ri, pri = vel[i, 0], vel[i, 1], rho[i], pr[i]
            ax = 0.0
            ay = 0.0
            for k in range(count[i]):
                j = nbr[i, k]
                dx = xi - pos[j, 0]
                dy = yi - pos[j, 1]
                r2 = dx * dx + dy * dy
                # no r > 0 test: kernel_dw_r is finite at r = 0 and r_ij = 0 there
                term = pri + pr[j]
                if with_av:
                    # Pi_ij = -alpha c0 h vr / ((r^2 + eps) rho_avg) for approaching pairs:
                    # min(vr, 0) instead of a branch, and written out here because the loop
                    # did not vectorise with it in a helper (2.4 -> 1.2 ms at 20k particles)
                    vr = min((vxi - vel[j, 0]) * dx + (vyi - vel[j, 1]) * dy, 0.0)
                    term -= k_av * vr / ((r2 + eps) * (ri + rho[j]))
                c = -mass * term * kernel_dw_r(kid, math.sqrt(r2), R)
                ax += c * dx
                ay += c * dy
            acc[i, 0] += ax
            acc[i, 1] += ay
    return pressure_acceleration


pressure_acceleration = specialise(_pressure_acceleration)
