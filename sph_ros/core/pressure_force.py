"""Symmetric pressure accelerations (pair force f_ij = -f_ji to round-off).

With the density of density.py, rho_i = m sum_j W_ij c_i, c_i = 1/(S - w_i), the pressure force
is the exact negative gradient of the internal energy sum_i m e(rho_i) (de/drho = p/rho^2):

    a_i = -sum_j m (P_i + P_j) grad W_ij  -  P_i rho_i grad w_i,      P_i = c_i p_i / rho_i^2

The pair term is symmetric in i, j, so momentum is conserved; the wall term is the reaction of
the mirrored wall layers. Deriving both from one energy matters: the usual mirrored-pressure
wall force (2 p_i/rho_i^2 against rest-density walls) is not the gradient of anything, and in
a closed tank it pumps energy into the liquid until it boils. The same pass, called with the near-pressure and the sharp
kernel, gives the near-pressure acceleration (fluid only).
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw
from .numba_config import JIT
from .walls import wall_integral


@njit(parallel=True, **JIT)
def pressure_acceleration(pos, rho, p, coverage, nbr, count, mass, kid, R, W, H, I, L, Q, M,
                          with_walls, acc):
    """acc += pressure acceleration (adds; the caller zeroes or pre-fills acc)."""
    for i in prange(pos.shape[0]):
        xi, yi = pos[i, 0], pos[i, 1]
        pi_ = coverage[i] * p[i] / (rho[i] * rho[i])
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            if r > 0.0:
                pj = coverage[j] * p[j] / (rho[j] * rho[j])
                c = -mass * (pi_ + pj) * kernel_dw(kid, r, R) / r
                ax += c * dx
                ay += c * dy
        if with_walls:
            _, gx, gy = wall_integral(xi, yi, W, H, I, L, Q, M, R)
            pw = pi_ * rho[i]
            ax -= pw * gx
            ay -= pw * gy
        acc[i, 0] += ax
        acc[i, 1] += ay
