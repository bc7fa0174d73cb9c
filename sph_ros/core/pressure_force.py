"""Symmetric pressure accelerations (pair force f_ij = -f_ji to round-off).

    a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij

This is the negative gradient of the internal energy sum_i m e(rho_i) (de/drho = p/rho^2) when
grad W is the gradient of the density kernel, and its pair term is symmetric in i and j, so
momentum is conserved. Wall images (walls.py) are ordinary neighbours here. The same pass,
called with the near-pressure and the sharp kernel, gives the near-pressure acceleration.
"""
from __future__ import annotations

import math

from numba import njit, prange

from .kernels import kernel_dw
from .numba_config import JIT


@njit(parallel=True, **JIT)
def pressure_acceleration(pos, rho, p, n, nbr, count, mass, kid, R, acc):
    """acc[:n] += pressure acceleration (adds; the caller zeroes or pre-fills acc)."""
    for i in prange(n):
        xi, yi = pos[i, 0], pos[i, 1]
        pi_ = p[i] / (rho[i] * rho[i])
        ax = 0.0
        ay = 0.0
        for k in range(count[i]):
            j = nbr[i, k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            if r > 0.0:
                c = -mass * (pi_ + p[j] / (rho[j] * rho[j])) * kernel_dw(kid, r, R) / r
                ax += c * dx
                ay += c * dy
        acc[i, 0] += ax
        acc[i, 1] += ay
